kind: example_object
name: sugar_canister
category: cylinder
mesh: examples/sugar_canister.obj
mass: 0.6
source: procedural stand-in, scripts/make_objects.py
description: sugar canister 110 mm diameter, 160 mm high with lid and knob
