kind: category
name: flat
description: 'O0 flat shapes (cards, keys, CDs, rulers): too thin to grasp on the table; slid to the table
  edge first. Final regions are polygons in the robot base frame (metres), written for the default scene
  scenes/table.yaml: arm base above the world origin facing +x, on a pedestal 0.18 m above the table top,
  the table''s near edge at x = 0.25 m; the slide phase clips them to the actual table.'
preshapes: [card_three_finger_press, card_two_finger_corner_drag, card_thumb_finger_press, key_bow_two_finger_press,
  key_index_press]
manipulations: [flat_slide_to_edge]
