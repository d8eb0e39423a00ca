kind: preshape
name: tape_side_palm_push
category: light_box
hand: five-finger
joints:
  names: [rh_WRJ2, rh_WRJ1, rh_FFJ4, rh_FFJ3, rh_FFJ2, rh_FFJ1, rh_MFJ4, rh_MFJ3, rh_MFJ2, rh_MFJ1, rh_RFJ4,
    rh_RFJ3, rh_RFJ2, rh_RFJ1, rh_LFJ5, rh_LFJ4, rh_LFJ3, rh_LFJ2, rh_LFJ1, rh_THJ5, rh_THJ4, rh_THJ3,
    rh_THJ2, rh_THJ1]
  positions: [0.0, 0.0, 0.0, 0.2, 0.2, 0.2, 0.0, 0.2, 0.2, 0.2, 0.0, 0.2, 0.2, 0.2, 0.1, 0.0, 0.2, 0.2,
    0.2, 0.0, 0.2, 0.0, 0.0, 0.0]
start_poses:
- surface_point: [0.0, 0.03, -0.015]
  offset: [-0.0, 0.04, -0.0]
  example_dims: [0.15, 0.06, 0.07]
  roll_axis: [0.0, -1.0, 0.0]
  yaw_axis: [0.0, 0.0, -1.0]
constraints:
  min_finger_contacts: 3
  collision_free_arm: true
  max_contact_force: 10.0
grasp_types: [medium_wrap, prismatic_3_finger_pinch, small_diameter_wrap]
manipulations: [light_box_slide_to_reach]
example_object: tape_dispenser
source: hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data
description: 'Flat fingers against the broad +y side below the centre of mass: a sideways push that cannot
  tip the 70 mm high dispenser.'
