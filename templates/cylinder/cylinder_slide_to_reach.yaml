kind: manipulation
name: cylinder_slide_to_reach
category: cylinder
action: slide
constraints:
  min_contact_fraction: 0.95
  max_joint_step: 0.1
  step_length: 0.01
  step_angle: 0.0872664626
  max_targets: 50
final_region:
  polygon:
  - [0.4, -0.45]
  - [0.65, -0.45]
  - [0.65, 0.1]
  - [0.4, 0.1]
  frame_id: robot
  overhang: null
grasp_types: [large_diameter_wrap, medium_wrap, small_diameter_wrap, power_sphere, precision_sphere]
source: hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data
description: Slide the upright cylinder into the comfortable workspace where the hand can wrap it from
  the side facing the robot or take it from above.
