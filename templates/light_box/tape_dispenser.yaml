kind: example_object
name: tape_dispenser
category: light_box
mesh: examples/tape_dispenser.obj
mass: 0.35
source: procedural stand-in, scripts/make_objects.py
description: desk tape dispenser 150 x 60 x 70 mm, roll housing at the back
