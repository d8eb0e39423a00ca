mass: 0.02
category: flat
units: m
description: 30 cm ruler, 300 x 30 x 3 mm, one bevelled edge. Procedurally generated stand-in (scripts/make_objects.py)
  with the real object's dimensions.
source: scripts/make_objects.py
