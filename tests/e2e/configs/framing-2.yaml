# Two characters on the spin kick (the widest motion of the DeepMimic clips): the browser suite's framing test.
survey_id: framing-2
title: "Framing, two characters"
seed: 2
texts: {welcome: "Welcome.", consent: "You agree.", instructions: "Rank them.", completion: "Thanks."}
completion: {code: FRAME2, redirect_url: null}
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
