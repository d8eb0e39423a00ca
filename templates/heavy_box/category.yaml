kind: category
name: heavy_box
description: 'O2 heavy boxes (books, keyboards, filled boxes): too heavy for a precision grasp; pushed
  with broad contacts into place for a power or two-handed lift. Final regions are polygons in the robot
  base frame (metres), written for the default scene scenes/table.yaml: arm base above the world origin
  facing +x, on a pedestal 0.18 m above the table top, the table''s near edge at x = 0.25 m; the slide
  phase clips them to the actual table.'
preshapes: [keyboard_flat_hand_press, keyboard_end_push, keyboard_side_palm_push, vga_top_spread_press,
  vga_corner_push]
manipulations: [heavy_box_slide_to_edge, heavy_box_slide_to_body]
