kind: preshape
name: canister_lid_press
category: cylinder
hand: five-finger
joints:
  names: [rh_WRJ2, rh_WRJ1, rh_FFJ4, rh_FFJ3, rh_FFJ2, rh_FFJ1, rh_MFJ4, rh_MFJ3, rh_MFJ2, rh_MFJ1, rh_RFJ4,
    rh_RFJ3, rh_RFJ2, rh_RFJ1, rh_LFJ5, rh_LFJ4, rh_LFJ3, rh_LFJ2, rh_LFJ1, rh_THJ5, rh_THJ4, rh_THJ3,
    rh_THJ2, rh_THJ1]
  positions: [0.0, 0.0, -0.2, 0.7, 0.6, 0.6, 0.0, 0.7, 0.6, 0.6, -0.2, 0.7, 0.6, 0.6, 0.0, -0.25, 0.7,
    0.6, 0.6, 0.3, 1.1, 0.0, 0.2, 0.3]
start_poses:
- surface_point: [0.0, 0.0, 0.08]
  offset: [0.0, 0.0, 0.04]
  example_dims: [0.1104, 0.1104, 0.16]
  roll_axis: [0.0, 0.0, -1.0]
  yaw_axis: [-1.0, 0.0, 0.0]
constraints:
  min_finger_contacts: 4
  collision_free_arm: true
  max_contact_force: 10.0
grasp_types: [precision_sphere, power_sphere, medium_wrap]
manipulations: [cylinder_slide_to_reach, cylinder_slide_to_edge]
example_object: sugar_canister
source: hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data
description: 'Fingertips spread around the knob on the flat lid: pressing down drags the canister in any
  direction with no sideways force high up.'
