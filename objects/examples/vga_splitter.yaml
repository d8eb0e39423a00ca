mass: 0.8
category: heavy_box
units: m
description: VGA splitter, metal box 150 x 100 x 35 mm. Procedurally generated stand-in (scripts/make_objects.py)
  with the real object's dimensions.
source: scripts/make_objects.py
