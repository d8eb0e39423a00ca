kind: manipulation
name: light_box_slide_to_reach
category: light_box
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
  - [0.65, 0.15]
  - [0.4, 0.15]
  frame_id: robot
  overhang: null
grasp_types: [tripod, prismatic_2_finger_pinch, prismatic_3_finger_pinch, medium_wrap, small_diameter_wrap]
source: hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data
description: Slide the box into the comfortable part of the workspace, 15-40 cm in from the near edge
  and right of the robot, where top-down pinches and wraps are reachable with a wide range of wrist angles.
