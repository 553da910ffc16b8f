# Not the thesis's design: three sections with their own criteria, four variants, sets of different clips and
# lengths; the shaking section has both filter priorities, the others one each. The report tests take it through the API with synthetic participants.
survey_id: three_by_four
title: "Three criteria, four variants"
seed: 7
texts:
  welcome: "Welcome."
  consent: "You agree."
  instructions: "Rank them."
  completion: "Thanks."
completion: {code: TEST3X4A}
counterbalance: {sections: latin_square, sets: random}
priority_rule: none
variants:
  - ground_truth
  - noisy
  - name: savgol
    params: {window_length: 21, polyorder: 3}
  - name: smooth_more
    method: gaussian
sections:
  - id: shaking
    title: Shaking
    criterion: "Least to most shaking."
    sets:
      - {clip: deepmimic/walk, cycles: 1, noise: {model: final, seed: 3}, priority: mpjpe}
      - {clip: deepmimic/run, duration_s: 1.5, noise: {model: final, seed: 4}, priority: aae}
  - id: weight
    title: Sense of weight
    criterion: "Most to least believable weight."
    sets:
      - {clip: deepmimic/jump, frames: [10, 60], noise: {model: final, seed: 5}, priority: aae}
  - id: liking
    title: Liking
    criterion: "The one you like best first."
    sets:
      - {clip: deepmimic/walk, duration_s: 1.0, noise: {model: final, seed: 6}, priority: mpjpe}
      - {clip: deepmimic/jump, frames: [0, 40], noise: {model: final, seed: 7}, priority: mpjpe}
