kind: grasp_type
name: lateral_pinch
category: flat
taxonomy: 'Feix et al. 2016, The GRASP Taxonomy of Human Grasp Types (IEEE THMS 46(1)): Lateral; Cutkosky
  1989 (IEEE TRA 5(3)): lateral pinch'
grasp_kind: intermediate
hand: five-finger
joints_open:
  names: [rh_WRJ2, rh_WRJ1, rh_FFJ4, rh_FFJ3, rh_FFJ2, rh_FFJ1, rh_MFJ4, rh_MFJ3, rh_MFJ2, rh_MFJ1, rh_RFJ4,
    rh_RFJ3, rh_RFJ2, rh_RFJ1, rh_LFJ5, rh_LFJ4, rh_LFJ3, rh_LFJ2, rh_LFJ1, rh_THJ5, rh_THJ4, rh_THJ3,
    rh_THJ2, rh_THJ1]
  positions: [0.0, 0.0, 0.0, 1.0, 1.2, 1.2, 0.0, 1.3, 1.3, 1.3, 0.0, 1.3, 1.3, 1.3, 0.0, 0.0, 1.3, 1.3,
    1.3, 0.0, 0.3, 0.0, 0.0, 0.0]
joints_closed:
  names: [rh_WRJ2, rh_WRJ1, rh_FFJ4, rh_FFJ3, rh_FFJ2, rh_FFJ1, rh_MFJ4, rh_MFJ3, rh_MFJ2, rh_MFJ1, rh_RFJ4,
    rh_RFJ3, rh_RFJ2, rh_RFJ1, rh_LFJ5, rh_LFJ4, rh_LFJ3, rh_LFJ2, rh_LFJ1, rh_THJ5, rh_THJ4, rh_THJ3,
    rh_THJ2, rh_THJ1]
  positions: [0.0, 0.0, 0.0, 1.0, 1.2, 1.2, 0.0, 1.3, 1.3, 1.3, 0.0, 1.3, 1.3, 1.3, 0.0, 0.0, 1.3, 1.3,
    1.3, 0.2, 0.5, 0.0, 0.3, 0.5]
approach: [-1.0, 0.0, 0.0]
bimanual: false
final_regions: [flat_slide_to_edge]
source: hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data
description: 'Key grip: the thumb pad presses the overhanging object against the side of the flexed index.
  Lifts: flat.'
hand_approach: palm
squeeze: []
