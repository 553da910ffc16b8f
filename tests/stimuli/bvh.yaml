# A survey on a BVH clip (tests/data/bvh/walk.bvh: its own 21-joint skeleton, centimetres, ZYX channels), small
# enough to build in a few seconds: the viewer's end-to-end tests play it, the processing tests check it.
#   jitterlab build tests/stimuli/bvh.yaml --out build/bvh
survey_id: bvh-walk
title: "BVH test survey"
seed: 424242
texts:
  welcome: "Welcome."
  consent: "You agree."
  instructions: "Rank them."
  completion: "Thanks."
completion: {code: BVHWALK1}
counterbalance: {sections: fixed, sets: fixed}
priority_rule: none
variants:
  - ground_truth
  - noisy
  - name: savgol
    params: {window_length: "0.5s", polyorder: 3}
  - name: gaussian
    params: {sigma: "0.05s"}
sections:
  - id: jitter
    title: Jitter
    criterion: "Least to most jitter."
    criterion_id: jitter
    sets:
      - {clip: ../data/bvh/walk.bvh, duration_s: 2, noise: {model: final, seed: 3}, priority: mpjpe}
      - {clip: ../data/bvh/walk.bvh, frames: [10, 50], noise: {model: initial, seed: 4}, priority: mpjpe}
