kind: manipulation
name: flat_slide_to_edge
category: flat
action: slide
constraints:
  min_contact_fraction: 0.95
  max_joint_step: 0.1
  step_length: 0.01
  step_angle: 0.0872664626
  max_targets: 50
final_region:
  polygon:
  - [0.18, -0.62]
  - [0.34, -0.62]
  - [0.34, -0.13]
  - [0.18, -0.13]
  frame_id: robot
  overhang: [0.3, 0.48]
grasp_types: [edge_pinch, prismatic_2_finger_pinch, lateral_pinch]
source: hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data
description: 'Slide the flat object to the table''s near edge until 30-48% of its extent across the edge
  sticks out: enough to pinch the overhang, little enough that its centre of mass stays over the table.
  The polygon straddles the near edge (x = 0.25 m in the default scene) on the robot''s right, from 0.13
  to 0.62 m, where the edge pinch is within the arm''s reach; the slide phase clips it to the table and
  the arm''s reach.'
