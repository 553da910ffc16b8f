# The demo survey: the thesis's qualitative study (section 3.5) on the DeepMimic clips that ship with pybullet.
#   jitterlab build survey_configs/demo.yaml --out build/demo
#
# Design (thesis 3.5.1): two sections ranked by different criteria, the same four sets in each, six versions of
# the motion per set. A clip shown with MPJPE-priority filter parameters in one section is shown with AAE-priority
# ones in the other (priority_rule: swap), so each clip is seen with both.
#
# Clips (thesis 3.5.2): two sets where the final noise model visibly distorts a limb, two where the character
# moves around like in sport. The noise seeds of the distortion sets were picked among seeds 0-29 as the ones
# whose noise moves one joint furthest from the ground truth, averaged over 10 frames (dance_a seed 29: the right
# wrist about 1 m off; spinkick seed 23: the right foot about 1.4 m off at the worst moment).
# Every set is a whole number of loops of its clip, so the pose loops seamlessly.
survey_id: demo
title: "How do these motions look to you?"
seed: 20240611

texts:
  welcome: >-
    Welcome! In this study you will watch short animations of a character and put them in order.
    It takes about 10 minutes.
  consent: >-
    Taking part is voluntary and you may stop at any time. We record your rankings, the time you spend on each
    page and your Prolific ID; nothing else. The data is used for research on motion capture and is stored
    without your name. By continuing you agree to take part.
  instructions: >-
    Each page shows six characters, A to F, performing the same movement in slightly different ways. Watch them
    play (at least one full loop), then order them from best to worst for the question shown at the top. You can
    drag the labels or use the keyboard. First comes a practice page.
  completion: >-
    Thank you! Your answers are saved. Use the completion code below to get paid on Prolific.

feedback:
  - id: difficulty
    text: "How hard was it to rank the characters? (1 = very easy, 5 = very hard)"
    kind: scale
    min: 1
    max: 5
  - id: strategy
    text: "What did you look at when you ranked the characters?"
    kind: text
  - id: comments
    text: "Anything else you would like to tell us?"
    kind: text

completion:
  code: JLDEMO24
  redirect_url: "https://app.prolific.com/submissions/complete?cc=JLDEMO24"

counterbalance:
  sections: latin_square   # half the participants see naturalness first: jitter in one section biases the next
  sets: random

priority_rule: swap

# The thesis's six versions. Filter parameters come from the tune result that `jitterlab tune` wrote
# (tune.json, shipped with jitterlab: its mean-error search on the training clips): weight w = 0.75 on MPJPE for the MPJPE-priority
# sets, w = 0.25 for the AAE-priority ones (the error tuned is w MPJPE + (1 - w) AAE, each relative to the noise).
# survey_configs/thesis.yaml shows the thesis's own parameters written out instead.
variants:
  - ground_truth
  - noisy
  - name: bspline
    tune: {file: tune.json, weight: {mpjpe: 0.75, aae: 0.25}}
  - name: savgol
    tune: {file: tune.json, weight: {mpjpe: 0.75, aae: 0.25}}
  - name: des
    tune: {file: tune.json, weight: {mpjpe: 0.75, aae: 0.25}}
  # the learned smoother jitterlab ships (it runs the model's .onnx export)
  - name: lstm
    params: {checkpoint: deepmimic_lstm.pt}

sections:
  - id: jitter
    title: Jitter
    criterion: "Rank the characters from least jitter (smoothest, no shaking) to most jitter."
    sets:
      - clip: deepmimic/dance_a
        cycles: 3
        noise: {model: final, seed: 29}
        priority: mpjpe
      - clip: deepmimic/spinkick
        cycles: 4
        noise: {model: final, seed: 23}
        priority: aae
      - clip: deepmimic/run
        cycles: 6
        noise: {model: final, seed: 3}
        priority: mpjpe
      - clip: deepmimic/cartwheel
        cycles: 2
        noise: {model: final, seed: 4}
        priority: aae
  - id: naturalness
    title: Naturalness
    criterion: "Rank the characters from the most natural movement to the least natural movement."
    sets_from: jitter   # the same four sets, each with the other priority

training:
  clip: deepmimic/walk
  cycles: 3
  noise: {model: final, seed: 1}
  priority: mpjpe

# An attention check in the jitter section: one version shakes violently; attentive participants rank it last.
attention_check:
  section: jitter
  clip: deepmimic/walk
  cycles: 4
  noise: {model: final, seed: 2}
  priority: aae
  broken: {replaces: noisy, sd_deg: 25, seed: 7}

# How the server runs it (docs/running-a-study.md). The demo is opened without Prolific ids (make demo prints a
# plain link), and its browser tests play the animations faster with ?jl_speed=; a real study leaves both off.
study:
  require_prolific: false
  allow_speed: true
