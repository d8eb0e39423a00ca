mass: 1.2
category: cylinder
units: m
description: jug 280 mm high, 130 mm rounded-square lower half blending into a round top with a spout;
  the handle is a separate closed tube whose ends are sunk into the body (the mesh volume counts the sunk
  ends twice, about 0.4% of the total). Procedurally generated stand-in (scripts/make_objects.py) with
  the real object's dimensions.
source: scripts/make_objects.py
