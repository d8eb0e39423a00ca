kind: category
name: light_box
description: 'O1 light boxes (staplers, dispensers, bats): graspable once in a comfortable place; pushed
  from the side or dragged from the top. Final regions are polygons in the robot base frame (metres),
  written for the default scene scenes/table.yaml: arm base above the world origin facing +x, on a pedestal
  0.18 m above the table top, the table''s near edge at x = 0.25 m; the slide phase clips them to the
  actual table.'
preshapes: [tape_top_hook_drag, tape_side_palm_push, tape_nose_fingertip_push, cassette_four_finger_press,
  cassette_thumb_side_finger_top]
manipulations: [light_box_slide_to_reach]
