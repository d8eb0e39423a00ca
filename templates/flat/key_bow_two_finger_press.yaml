kind: preshape
name: key_bow_two_finger_press
category: flat
hand: five-finger
joints:
  names: [rh_WRJ2, rh_WRJ1, rh_FFJ4, rh_FFJ3, rh_FFJ2, rh_FFJ1, rh_MFJ4, rh_MFJ3, rh_MFJ2, rh_MFJ1, rh_RFJ4,
    rh_RFJ3, rh_RFJ2, rh_RFJ1, rh_LFJ5, rh_LFJ4, rh_LFJ3, rh_LFJ2, rh_LFJ1, rh_THJ5, rh_THJ4, rh_THJ3,
    rh_THJ2, rh_THJ1]
  positions: [0.0, 0.0, 0.0, 0.45, 0.4, 0.4, 0.0, 0.45, 0.4, 0.4, 0.0, 1.3, 1.3, 1.3, 0.0, -0.2, 1.3,
    1.3, 1.3, 0.0, 0.25, 0.0, 0.0, 0.1]
start_poses:
- surface_point: [-0.018, 0.0, 0.00125]
  offset: [0.0, 0.0, 0.04]
  example_dims: [0.06, 0.024, 0.0025]
  roll_axis: [0.0, 0.0, -1.0]
  yaw_axis: [-1.0, 0.0, 0.0]
constraints:
  min_finger_contacts: 2
  collision_free_arm: true
  max_contact_force: 3.0
grasp_types: [lateral_pinch, edge_pinch]
manipulations: [flat_slide_to_edge]
example_object: house_key
source: hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data
description: 'Index and middle fingertips on the round bow, the key''s largest flat pad: pressing there
  cannot flip the light key over its blade.'
