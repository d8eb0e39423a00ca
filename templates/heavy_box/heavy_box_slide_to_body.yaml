kind: manipulation
name: heavy_box_slide_to_body
category: heavy_box
action: slide
constraints:
  min_contact_fraction: 0.95
  max_joint_step: 0.1
  step_length: 0.01
  step_angle: 0.0872664626
  max_targets: 50
final_region:
  polygon:
  - [0.35, -0.35]
  - [0.55, -0.35]
  - [0.55, 0.15]
  - [0.35, 0.15]
  frame_id: robot
  overhang: null
grasp_types: [medium_wrap, bimanual_side_squeeze]
source: hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data
description: Slide the heavy box close to the robot and in front of its centre, where a power or two-handed
  lift has the shortest lever arm.
