mass: 0.5
category: cylinder
units: m
description: round tin 200 mm diameter, 90 mm high, lid rim. Procedurally generated stand-in (scripts/make_objects.py)
  with the real object's dimensions.
source: scripts/make_objects.py
