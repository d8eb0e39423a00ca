mass: 0.3
category: light_box
units: m
description: desk stapler, 160 x 40 x 55 mm, base plate and top arm. Procedurally generated stand-in (scripts/make_objects.py)
  with the real object's dimensions.
source: scripts/make_objects.py
