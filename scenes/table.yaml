# Default scene: the experiment of method.md A10 (Part C item 11), rebuilt for pybullet.
# World frame (conventions.md): z up, origin on the floor under the robot base; the robot faces +x,
# so the robot's right is -y. All lengths in metres, angles in radians.
name: table
description: >-
  One table in front of a single KUKA iiwa arm standing in for the humanoid's right arm
  (method.md A10); 18 seeded poses per object in a 1.2 m x 0.6 m region shifted 0.4 m to the
  robot's right, out-of-reach poses redrawn; hand-object friction 1.0, object-table 0.3.

table:
  # 1.6 m wide (y) and 1.0 m deep (x), 5 cm thick top: large enough to hold the whole placement
  # region with 0.2 m to spare on each side (objects are slid towards the edges).
  size: [1.0, 1.6, 0.05]
  # Top at 0.72 m, an ordinary table height.
  height: 0.72
  # The front edge is at x = 0.25 m from the arm's base axis. The hand is mounted with the back of
  # the palm on the flange, so a palm-down or palm-forward hand needs the wrist above or behind it:
  # measured by arm IK (hand 6 cm above the top, 8 seeds), palm-down poses are reachable between
  # about 0.3 and 0.75 m from the base axis, and at the near edge along y from -0.7 to +0.4 m only
  # with the edge at 0.25 m or more (at 0.15 m, only beyond |y| = 0.4 m). Centred laterally on the
  # placement region (y = -0.2).
  center: [0.75, -0.2]

robot:
  # The 7-DoF arm from pybullet_data (Part C item 1); "pybullet_data:" is resolved by the loader.
  arm: pybullet_data:kuka_iiwa/model.urdf
  # The Shadow-like hand (brief: hands five-finger and three-digit).
  hand: five-finger
  # The base stands on a pedestal 0.18 m above the table top (z = 0.90 m), at the world origin: the
  # shoulder is then 0.54 m above the top, as a standing humanoid's, and the hand reaches down to the
  # near edge (with the base level with the top, palm-down poses within 0.35 m of the base axis were
  # out of reach). The kuka plays the humanoid's right arm: its shoulder is taken to be 0.2 m to the
  # right of the (absent) robot centre at y = +0.2 m, so "0.4 m right of the robot centre" puts the
  # region centre at y = -0.2 m relative to this base. The identity rotation faces the arm along +x.
  base_pose:
    frame_id: world
    position: [0.0, 0.0, 0.90]
    quat_xyzw: [0.0, 0.0, 0.0, 1.0]
  shoulder_link: lbr_iiwa_link_2
  flange_link: lbr_iiwa_link_7

placement:
  # 0.6 m deep (x from 0.3 to 0.9 m, starting 5 cm behind the near edge) and 1.2 m wide (y from -0.8
  # to +0.4 m) in front of the robot. Poses the arm cannot reach (the planner's IK test) are redrawn,
  # as in the paper's setting; the far part of the region is mostly beyond the iiwa R800's reach.
  center: [0.6, -0.2]
  size: [0.6, 1.2]
  # 18 poses per object (the tables' "out of 36" per category and "out of 144" in total; A10).
  count: 18
  # Fixed seed (Part C item 11); each object's stream also hashes its name (sha256), so an object
  # gets the same poses whichever batch it is in.
  seed: 2012
  # Any in-plane orientation.
  yaw_range: [-3.141592653589793, 3.141592653589793]
  # A pose out of the arm's reach (the planner's IK test) is drawn again (A10).
  reachability: redraw
  # Give up (an error naming placement.max_draws) when this many draws cannot fill the poses asked for
  # (a trial's --pose-index K needs the first K+1).
  max_draws: 1000

friction:
  # Lateral friction used in validation (Part C item 7): hand-object must exceed object-table or
  # a pressing hand cannot drag the object (pybullet-notes.md, "Contact and friction").
  hand_object: 1.0
  object_table: 0.3

gravity: [0.0, 0.0, -9.81]
