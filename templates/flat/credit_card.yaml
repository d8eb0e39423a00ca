kind: example_object
name: credit_card
category: flat
mesh: examples/credit_card.obj
mass: 0.005
source: procedural stand-in, scripts/make_objects.py
description: ISO/IEC 7810 ID-1 card, 85.60 x 53.98 x 0.76 mm
