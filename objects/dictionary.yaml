mass: 1.5
category: heavy_box
units: m
description: book 240 x 170 x 60 mm with a rounded spine. Procedurally generated stand-in (scripts/make_objects.py)
  with the real object's dimensions.
source: scripts/make_objects.py
