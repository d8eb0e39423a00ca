kind: example_object
name: house_key
category: flat
mesh: examples/house_key.obj
mass: 0.008
source: procedural stand-in, scripts/make_objects.py
description: house key 60 x 24 x 2.5 mm with a round bow
