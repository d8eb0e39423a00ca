kind: manipulation
name: cylinder_slide_to_edge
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
  - [0.15, -0.58]
  - [0.4, -0.58]
  - [0.4, -0.28]
  - [0.15, -0.28]
  frame_id: robot
  overhang: [0.25, 0.38]
grasp_types: [medium_wrap]
source: hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data
description: 'Drag a low, wide cylinder (a tin too wide for the hand to wrap) to the near edge until a
  quarter to a third of it overhangs, for a wrap over the edge: fingers under the overhang, thumb on the
  lid.'
