mass: 0.35
category: light_box
units: m
description: desk tape dispenser 150 x 60 x 70 mm. Procedurally generated stand-in (scripts/make_objects.py)
  with the real object's dimensions.
source: scripts/make_objects.py
