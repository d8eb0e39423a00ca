kind: preshape
name: pot_rim_hook
category: cylinder
hand: five-finger
joints:
  names: [rh_WRJ2, rh_WRJ1, rh_FFJ4, rh_FFJ3, rh_FFJ2, rh_FFJ1, rh_MFJ4, rh_MFJ3, rh_MFJ2, rh_MFJ1, rh_RFJ4,
    rh_RFJ3, rh_RFJ2, rh_RFJ1, rh_LFJ5, rh_LFJ4, rh_LFJ3, rh_LFJ2, rh_LFJ1, rh_THJ5, rh_THJ4, rh_THJ3,
    rh_THJ2, rh_THJ1]
  positions: [0.0, 0.0, 0.0, 0.9, 1.0, 1.0, 0.0, 0.9, 1.0, 1.0, 0.0, 0.9, 1.0, 1.0, 0.0, -0.2, 1.2, 1.2,
    1.2, 0.2, 0.9, 0.0, 0.2, 0.3]
start_poses:
- surface_point: [0.04949747468305833, 0.04949747468305833, 0.065]
  offset: [0.0, 0.0, 0.05]
  example_dims: [0.14, 0.14, 0.13]
  roll_axis: [0.0, 0.0, -1.0]
  yaw_axis: [-0.7071067811865476, -0.7071067811865476, 0.0]
constraints:
  min_finger_contacts: 2
  collision_free_arm: true
  max_contact_force: 20.0
grasp_types: [power_sphere, precision_sphere, large_diameter_wrap, medium_wrap]
manipulations: [cylinder_slide_to_reach, cylinder_slide_to_edge]
example_object: plant_pot
source: hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data
description: 'Fingertips hooked over the rolled rim on the near side, thumb outside: the rim transmits
  a pull towards the robot that friction alone could not.'
