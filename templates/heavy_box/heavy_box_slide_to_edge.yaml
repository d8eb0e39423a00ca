kind: manipulation
name: heavy_box_slide_to_edge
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
  - [0.18, -0.58]
  - [0.38, -0.58]
  - [0.38, -0.4]
  - [0.18, -0.4]
  frame_id: robot
  overhang: [0.3, 0.4]
grasp_types: [bimanual_underside_lift, medium_wrap]
source: hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data
description: Slide the heavy box to the near edge until 30-40% of it overhangs, so that fingers and thumb
  get under it for an underside lift or a wrap over the edge, to the robot's right where the arm reaches
  the edge.
