mass: 1.0
category: heavy_box
units: m
description: computer keyboard 440 x 130 x 30 mm, wedge. Procedurally generated stand-in (scripts/make_objects.py)
  with the real object's dimensions.
source: scripts/make_objects.py
