mass: 0.8
category: heavy_box
units: m
description: food-storage container 200 x 150 x 90 mm, tapered walls, lid lip. Procedurally generated
  stand-in (scripts/make_objects.py) with the real object's dimensions.
source: scripts/make_objects.py
