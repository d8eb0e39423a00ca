kind: category
name: cylinder
description: 'O3 cylinders (tins, jugs, pots, canisters): pushed with side contacts below the centre of
  mass or dragged from the top. Final regions are polygons in the robot base frame (metres), written for
  the default scene scenes/table.yaml: arm base above the world origin facing +x, on a pedestal 0.18 m
  above the table top, the table''s near edge at x = 0.25 m; the slide phase clips them to the actual
  table.'
preshapes: [canister_side_cup, canister_low_fingertip_push, canister_lid_press, pot_side_palm_push, pot_rim_hook]
manipulations: [cylinder_slide_to_reach, cylinder_slide_to_edge]
