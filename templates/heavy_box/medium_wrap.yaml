kind: grasp_type
name: medium_wrap
category: heavy_box
taxonomy: 'Feix et al. 2016, The GRASP Taxonomy of Human Grasp Types (IEEE THMS 46(1)): Medium Wrap; Cutkosky
  1989 (IEEE TRA 5(3)): medium wrap'
grasp_kind: power
hand: five-finger
joints_open:
  names: [rh_WRJ2, rh_WRJ1, rh_FFJ4, rh_FFJ3, rh_FFJ2, rh_FFJ1, rh_MFJ4, rh_MFJ3, rh_MFJ2, rh_MFJ1, rh_RFJ4,
    rh_RFJ3, rh_RFJ2, rh_RFJ1, rh_LFJ5, rh_LFJ4, rh_LFJ3, rh_LFJ2, rh_LFJ1, rh_THJ5, rh_THJ4, rh_THJ3,
    rh_THJ2, rh_THJ1]
  positions: [0.0, 0.0, 0.0, 0.2, 0.2, 0.2, 0.0, 0.2, 0.2, 0.2, 0.0, 0.2, 0.2, 0.2, 0.2, 0.0, 0.2, 0.2,
    0.2, 0.0, 1.2, 0.0, 0.0, 0.0]
joints_closed:
  names: [rh_WRJ2, rh_WRJ1, rh_FFJ4, rh_FFJ3, rh_FFJ2, rh_FFJ1, rh_MFJ4, rh_MFJ3, rh_MFJ2, rh_MFJ1, rh_RFJ4,
    rh_RFJ3, rh_RFJ2, rh_RFJ1, rh_LFJ5, rh_LFJ4, rh_LFJ3, rh_LFJ2, rh_LFJ1, rh_THJ5, rh_THJ4, rh_THJ3,
    rh_THJ2, rh_THJ1]
  positions: [0.0, 0.0, 0.0, 1.1, 1.0, 1.0, 0.0, 1.1, 1.0, 1.0, 0.0, 1.1, 1.0, 1.0, 0.3, 0.0, 1.1, 1.0,
    1.0, 0.6, 1.2, 0.0, 0.4, 0.6]
approach: [-1.0, 0.0, 0.0]
bimanual: false
final_regions: [heavy_box_slide_to_body, heavy_box_slide_to_edge, light_box_slide_to_reach, cylinder_slide_to_reach,
  cylinder_slide_to_edge]
source: hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data
description: 'Fingers over the top and thumb on the far face of a box or around a cylinder, palm in contact;
  at the table edge the thumb goes under the overhang. Only the thumb squeezes: the fingers hold where
  they touched. Lifts: light_box, heavy_box, cylinder.'
hand_approach: palm
squeeze: [th]
