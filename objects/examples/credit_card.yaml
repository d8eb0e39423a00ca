mass: 0.005
category: flat
units: m
description: ISO/IEC 7810 ID-1 card, 85.60 x 53.98 x 0.76 mm. Procedurally generated stand-in (scripts/make_objects.py)
  with the real object's dimensions.
source: scripts/make_objects.py
