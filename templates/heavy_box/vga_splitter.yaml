kind: example_object
name: vga_splitter
category: heavy_box
mesh: examples/vga_splitter.obj
mass: 0.8
source: procedural stand-in, scripts/make_objects.py
description: VGA splitter, metal box 150 x 100 x 35 mm
