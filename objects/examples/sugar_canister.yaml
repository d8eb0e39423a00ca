mass: 0.6
category: cylinder
units: m
description: sugar canister 110 mm diameter, 160 mm high with lid and knob. Procedurally generated stand-in
  (scripts/make_objects.py) with the real object's dimensions.
source: scripts/make_objects.py
