kind: grasp_type
name: power_sphere
category: cylinder
taxonomy: 'Feix et al. 2016, The GRASP Taxonomy of Human Grasp Types (IEEE THMS 46(1)): Power Sphere;
  Cutkosky 1989 (IEEE TRA 5(3)): power sphere'
grasp_kind: power
hand: five-finger
joints_open:
  names: [rh_WRJ2, rh_WRJ1, rh_FFJ4, rh_FFJ3, rh_FFJ2, rh_FFJ1, rh_MFJ4, rh_MFJ3, rh_MFJ2, rh_MFJ1, rh_RFJ4,
    rh_RFJ3, rh_RFJ2, rh_RFJ1, rh_LFJ5, rh_LFJ4, rh_LFJ3, rh_LFJ2, rh_LFJ1, rh_THJ5, rh_THJ4, rh_THJ3,
    rh_THJ2, rh_THJ1]
  positions: [0.0, 0.0, -0.25, 0.3, 0.3, 0.3, 0.0, 0.3, 0.3, 0.3, -0.25, 0.3, 0.3, 0.3, 0.0, -0.349, 0.3,
    0.3, 0.3, 0.0, 1.2, 0.0, 0.0, 0.0]
joints_closed:
  names: [rh_WRJ2, rh_WRJ1, rh_FFJ4, rh_FFJ3, rh_FFJ2, rh_FFJ1, rh_MFJ4, rh_MFJ3, rh_MFJ2, rh_MFJ1, rh_RFJ4,
    rh_RFJ3, rh_RFJ2, rh_RFJ1, rh_LFJ5, rh_LFJ4, rh_LFJ3, rh_LFJ2, rh_LFJ1, rh_THJ5, rh_THJ4, rh_THJ3,
    rh_THJ2, rh_THJ1]
  positions: [0.0, 0.0, -0.25, 0.9, 0.9, 0.9, 0.0, 0.9, 0.9, 0.9, -0.25, 0.9, 0.9, 0.9, 0.0, -0.349, 0.9,
    0.9, 0.9, 0.6, 1.2, 0.0, 0.4, 0.6]
approach: [0.0, 0.0, -1.0]
bimanual: false
final_regions: [cylinder_slide_to_reach]
source: hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data
description: 'Spread fingers and palm over the top of a squat cylinder (pot, tin). Lifts: cylinder.'
hand_approach: palm
squeeze: []
