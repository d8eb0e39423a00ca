mass: 0.008
category: flat
units: m
description: house key 60 x 24 x 2.5 mm, round bow with hole. Procedurally generated stand-in (scripts/make_objects.py)
  with the real object's dimensions.
source: scripts/make_objects.py
