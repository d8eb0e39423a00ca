kind: example_object
name: cassette_tape
category: light_box
mesh: examples/cassette_tape.obj
mass: 0.06
source: procedural stand-in, scripts/make_objects.py
description: audio cassette in its case, 110 x 70 x 17 mm
