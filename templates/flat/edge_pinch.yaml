kind: grasp_type
name: edge_pinch
category: flat
taxonomy: 'Feix et al. 2016, The GRASP Taxonomy of Human Grasp Types (IEEE THMS 46(1)): Parallel Extension,
  taken at the table edge (pre-grasp sliding, Kappler et al.)'
grasp_kind: precision
hand: five-finger
joints_open:
  names: [rh_WRJ2, rh_WRJ1, rh_FFJ4, rh_FFJ3, rh_FFJ2, rh_FFJ1, rh_MFJ4, rh_MFJ3, rh_MFJ2, rh_MFJ1, rh_RFJ4,
    rh_RFJ3, rh_RFJ2, rh_RFJ1, rh_LFJ5, rh_LFJ4, rh_LFJ3, rh_LFJ2, rh_LFJ1, rh_THJ5, rh_THJ4, rh_THJ3,
    rh_THJ2, rh_THJ1]
  positions: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, -0.754, 0.263, -0.209, 0.605, 0.334]
joints_closed:
  names: [rh_WRJ2, rh_WRJ1, rh_FFJ4, rh_FFJ3, rh_FFJ2, rh_FFJ1, rh_MFJ4, rh_MFJ3, rh_MFJ2, rh_MFJ1, rh_RFJ4,
    rh_RFJ3, rh_RFJ2, rh_RFJ1, rh_LFJ5, rh_LFJ4, rh_LFJ3, rh_LFJ2, rh_LFJ1, rh_THJ5, rh_THJ4, rh_THJ3,
    rh_THJ2, rh_THJ1]
  positions: [0.0, 0.0, 0.0, 0.3, 0.2, 0.2, 0.0, 0.3, 0.2, 0.2, 0.0, 0.3, 0.2, 0.2, 0.0, 0.0, 0.3, 0.2,
    0.2, 0.484, 0.734, -0.103, 0.698, 1.254]
approach: [-1.0, 0.0, 0.0]
bimanual: false
final_regions: [flat_slide_to_edge]
source: hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data
description: 'Flat hand on top of the overhang, the thumb swinging in under it below the knuckles; only
  the thumb squeezes, the palm and the fingers hold the object against it: the only lift for objects too
  thin to pinch on the table. Lifts: flat.'
hand_approach: fingers
squeeze: [th]
