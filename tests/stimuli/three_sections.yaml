# Any design: three sections with their own criteria, four variants a set, sets of different clips and lengths,
# no priorities (priority_rule: none). The report's panels follow criterion_id; builds in a few seconds.
#   jitterlab build tests/stimuli/three_sections.yaml --out build/three
survey_id: three-sections
title: "Three questions"
seed: 31337
texts:
  welcome: "Welcome."
  consent: "You agree."
  instructions: "Rank the four characters."
  completion: "Thanks."
completion: {code: THREE123}
counterbalance: {sections: latin_square, sets: random}
priority_rule: none
variants:
  - ground_truth
  - noisy
  - name: savgol
    params: {window_length: "0.5s", polyorder: 3}
  - name: butterworth
    params: {cutoff: 4.0, order: 2}
sections:
  - id: smooth
    title: Smoothness
    criterion: "Rank from the smoothest to the shakiest movement."
    criterion_id: jitter
    sets:
      - {clip: deepmimic/walk, cycles: 1, noise: {model: final, seed: 1}}
      - {clip: deepmimic/run, duration_s: 1.0, noise: {model: initial, seed: 2}}
  - id: natural
    title: Naturalness
    criterion: "Rank from the most natural to the least natural movement."
    criterion_id: naturalness
    sets:
      - {clip: deepmimic/jump, frames: [0, 40], noise: {model: final, seed: 3}}
  - id: weight
    title: Weight
    criterion: "Rank from the character that seems heaviest to the one that seems lightest."
    criterion_id: weight
    sets:
      - {clip: deepmimic/walk, frames: [5, 30], noise: {model: dropout, seed: 4}}
      - {clip: ../data/bvh/walk.bvh, duration_s: 1.0, noise: {model: final, seed: 5}}
