kind: example_object
name: plant_pot
category: cylinder
mesh: examples/plant_pot.obj
mass: 1.0
source: procedural stand-in, scripts/make_objects.py
description: tapered plant pot, 110-140 mm diameter, 130 mm high, filled with soil
