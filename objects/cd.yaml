mass: 0.016
category: flat
units: m
description: 120 mm disc, 15 mm centre hole, 1.2 mm thick. Procedurally generated stand-in (scripts/make_objects.py)
  with the real object's dimensions.
source: scripts/make_objects.py
