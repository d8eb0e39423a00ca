kind: preshape
name: vga_top_spread_press
category: heavy_box
hand: five-finger
joints:
  names: [rh_WRJ2, rh_WRJ1, rh_FFJ4, rh_FFJ3, rh_FFJ2, rh_FFJ1, rh_MFJ4, rh_MFJ3, rh_MFJ2, rh_MFJ1, rh_RFJ4,
    rh_RFJ3, rh_RFJ2, rh_RFJ1, rh_LFJ5, rh_LFJ4, rh_LFJ3, rh_LFJ2, rh_LFJ1, rh_THJ5, rh_THJ4, rh_THJ3,
    rh_THJ2, rh_THJ1]
  positions: [0.0, 0.0, -0.25, 0.5, 0.4, 0.4, 0.0, 0.5, 0.4, 0.4, -0.25, 0.5, 0.4, 0.4, 0.0, -0.3, 0.5,
    0.4, 0.4, 0.3, 0.9, 0.0, 0.2, 0.3]
start_poses:
- surface_point: [0.0, 0.0, 0.0175]
  offset: [0.0, 0.0, 0.04]
  example_dims: [0.15, 0.1, 0.035]
  roll_axis: [0.0, 0.0, -1.0]
  yaw_axis: [-0.7071067811865476, -0.7071067811865476, 0.0]
constraints:
  min_finger_contacts: 4
  collision_free_arm: true
  max_contact_force: 25.0
grasp_types: [medium_wrap, bimanual_side_squeeze]
manipulations: [heavy_box_slide_to_edge, heavy_box_slide_to_body]
example_object: vga_splitter
source: hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data
description: 'Five spread fingertips on the metal lid: the dense 0.8 kg box needs the normal force of
  all five, and the spread resists yaw while dragging.'
