# Eight characters on the spin kick (the widest motion of the DeepMimic clips): the browser suite's framing test.
survey_id: framing-8
title: "Framing, eight characters"
seed: 8
texts: {welcome: "Welcome.", consent: "You agree.", instructions: "Rank them.", completion: "Thanks."}
completion: {code: FRAME8, redirect_url: null}
counterbalance: {sections: fixed, sets: fixed}
variants:
  - ground_truth
  - noisy
  - name: bspline
    params: {s: 0.0041}
  - name: savgol
    params: {window_length: 21, polyorder: 4}
  - name: des
    params: {alpha: 0.6, beta: 0.07}
  - name: light
    method: gaussian
  - name: butter
    method: butterworth
  - name: ema
    method: one_euro
sections:
  - id: jitter
    title: Jitter
    criterion: "Least to most jitter."
    sets:
      - {clip: deepmimic/spinkick, cycles: 1, noise: {model: final, seed: 23}, priority: mpjpe}
