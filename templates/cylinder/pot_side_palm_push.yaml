kind: preshape
name: pot_side_palm_push
category: cylinder
hand: five-finger
joints:
  names: [rh_WRJ2, rh_WRJ1, rh_FFJ4, rh_FFJ3, rh_FFJ2, rh_FFJ1, rh_MFJ4, rh_MFJ3, rh_MFJ2, rh_MFJ1, rh_RFJ4,
    rh_RFJ3, rh_RFJ2, rh_RFJ1, rh_LFJ5, rh_LFJ4, rh_LFJ3, rh_LFJ2, rh_LFJ1, rh_THJ5, rh_THJ4, rh_THJ3,
    rh_THJ2, rh_THJ1]
  positions: [0.0, 0.0, 0.0, 0.4, 0.5, 0.5, 0.0, 0.4, 0.5, 0.5, 0.0, 0.4, 0.5, 0.5, 0.1, 0.0, 0.4, 0.5,
    0.5, 0.3, 0.9, 0.0, 0.2, 0.2]
start_poses:
- surface_point: [0.06, 0.0, -0.02]
  offset: [0.04, -0.0, -0.0]
  example_dims: [0.14, 0.14, 0.13]
  roll_axis: [-1.0, 0.0, 0.0]
  yaw_axis: [0.0, 0.0, -1.0]
constraints:
  min_finger_contacts: 3
  collision_free_arm: true
  max_contact_force: 20.0
grasp_types: [large_diameter_wrap, power_sphere, medium_wrap]
manipulations: [cylinder_slide_to_reach]
example_object: plant_pot
source: hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data
description: 'Palm and curved fingers on the +x side below the rim: a broad contact for the 1 kg pot of
  soil, pushed below its centre of mass.'
