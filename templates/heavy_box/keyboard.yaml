kind: example_object
name: keyboard
category: heavy_box
mesh: examples/keyboard.obj
mass: 1.0
source: procedural stand-in, scripts/make_objects.py
description: computer keyboard 440 x 130 x 30 mm, wedge section
