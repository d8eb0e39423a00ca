mass: 0.06
category: light_box
units: m
description: audio cassette in its case, 110 x 70 x 17 mm. Procedurally generated stand-in (scripts/make_objects.py)
  with the real object's dimensions.
source: scripts/make_objects.py
