kind: preshape
name: keyboard_end_push
category: heavy_box
hand: five-finger
joints:
  names: [rh_WRJ2, rh_WRJ1, rh_FFJ4, rh_FFJ3, rh_FFJ2, rh_FFJ1, rh_MFJ4, rh_MFJ3, rh_MFJ2, rh_MFJ1, rh_RFJ4,
    rh_RFJ3, rh_RFJ2, rh_RFJ1, rh_LFJ5, rh_LFJ4, rh_LFJ3, rh_LFJ2, rh_LFJ1, rh_THJ5, rh_THJ4, rh_THJ3,
    rh_THJ2, rh_THJ1]
  positions: [0.0, 0.0, 0.0, 0.3, 0.3, 0.3, 0.0, 0.3, 0.3, 0.3, 0.0, 0.3, 0.3, 0.3, 0.1, 0.0, 0.3, 0.3,
    0.3, 0.3, 0.5, 0.0, 0.3, 0.5]
start_poses:
- surface_point: [0.22, 0.0, 0.005]
  offset: [0.04, -0.0, -0.0]
  example_dims: [0.44, 0.13, 0.03]
  roll_axis: [-1.0, 0.0, 0.0]
  yaw_axis: [0.0, 0.0, -1.0]
constraints:
  min_finger_contacts: 3
  collision_free_arm: true
  max_contact_force: 25.0
grasp_types: [bimanual_side_squeeze]
manipulations: [heavy_box_slide_to_body]
example_object: keyboard
source: hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data
description: Fingertips against the short +x end, pushing along the long axis through the centre line,
  so the 44 cm board slides without turning.
