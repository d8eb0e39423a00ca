mass: 0.6
category: light_box
units: m
description: youth aluminium bat, 0.71 m, 63 mm barrel, 25 mm handle with knob, lying on the table. Procedurally
  generated stand-in (scripts/make_objects.py) with the real object's dimensions.
source: scripts/make_objects.py
