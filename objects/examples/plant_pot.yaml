mass: 1.0
category: cylinder
units: m
description: tapered plant pot, 110 mm base, 140 mm rim, 130 mm high, filled with soil. Procedurally generated
  stand-in (scripts/make_objects.py) with the real object's dimensions.
source: scripts/make_objects.py
