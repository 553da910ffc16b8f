# A small survey for the tests: the demo's shape (two sections, swapped priorities, training set, attention
# check, six variants) on short clips, so that a build takes a second or two.
survey_id: small
title: "Test survey"
seed: 12345
texts:
  welcome: "Welcome."
  consent: "You agree."
  instructions: "Rank them."
  completion: "Thanks."
feedback:
  - {id: difficulty, text: "How hard?", kind: scale, min: 1, max: 5}
  - {id: comments, text: "Anything else?"}
completion: {code: TEST1234, redirect_url: "https://app.prolific.com/submissions/complete?cc=TEST1234"}
counterbalance: {sections: latin_square, sets: random}
priority_rule: swap
variants:
  - ground_truth
  - noisy
  - name: bspline
    by_priority: {mpjpe: {s: 0.0041}, aae: {s: 0.0068}}
  - name: savgol
    by_priority:
      mpjpe: {window_length: 21, polyorder: 4}
      aae: {window_length: 21, polyorder: 3}
  - name: des
    params: {alpha: 0.6, beta: 0.07}
  - name: smooth_more
    method: gaussian
sections:
  - id: jitter
    title: Jitter
    criterion: "Least to most jitter."
    sets:
      - {clip: deepmimic/walk, cycles: 2, noise: {model: final, seed: 3}, priority: mpjpe}
      - {clip: deepmimic/run, duration_s: 1.5, noise: {model: final, seed: 4}, priority: aae}
  - id: naturalness
    title: Naturalness
    criterion: "Most to least natural."
    sets_from: jitter
training: {clip: deepmimic/walk, frames: [0, 30], noise: {model: initial, seed: 1}}
attention_check:
  section: naturalness
  clip: deepmimic/jump
  frames: [10, 70]
  noise: {seed: 5}
  broken: {replaces: noisy, sd_deg: 25, seed: 9}
