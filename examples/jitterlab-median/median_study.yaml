# A survey that uses the example plugin's method `median` (pip install ./examples/jitterlab-median first).
#   jitterlab build examples/jitterlab-median/median_study.yaml --out build/median_study
survey_id: median-study
title: "Which motion looks smoothest?"
seed: 918273645
texts:
  welcome: "Welcome! You will put short animations of a character in order. It takes about 3 minutes."
  consent: "Taking part is voluntary; we store your rankings and your Prolific ID. By continuing you agree."
  instructions: "Each page shows four characters doing the same movement. Order them from best to worst."
  completion: "Thank you! Use the completion code below on Prolific."
completion: {code: MEDIAN01}
counterbalance: {sections: fixed, sets: random}
priority_rule: none
variants:
  - ground_truth
  - noisy
  - name: savgol
    params: {window_length: "0.5s", polyorder: 3}
  - name: median
    params: {window_length: "0.2s"}
sections:
  - id: jitter
    title: Jitter
    criterion: "Rank the characters from least jitter to most jitter."
    criterion_id: jitter
    sets:
      - {clip: deepmimic/walk, cycles: 2, noise: {model: initial, seed: 1}, priority: mpjpe}
      - {clip: deepmimic/run, duration_s: 2, noise: {model: final, seed: 2}, priority: mpjpe}
