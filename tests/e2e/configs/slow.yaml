# Asks for more frames per second than software GL draws: the browser suite's screen-out test.
survey_id: slow
title: "A study that needs fast playback"
seed: 2
texts: {welcome: "Welcome.", consent: "You agree.", instructions: "Rank them.", completion: "Thanks."}
completion: {code: SLOW01, redirect_url: null}
counterbalance: {sections: fixed, sets: fixed}
variants:
  - ground_truth
  - noisy
sections:
  - id: jitter
    title: Jitter
    criterion: "Least to most jitter."
    sets:
      - {clip: deepmimic/spinkick, cycles: 1, noise: {model: final, seed: 23}, priority: mpjpe}
analysis: {min_fps: 500}
