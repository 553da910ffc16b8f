# The survey the browser suite's whole-survey tests (survey.spec.ts) complete, by mouse and by keyboard: every kind
# of page and set the demo survey has (consent, instructions, a practice set, two sections with the page between
# them, an attention check, the feedback questions, the completion code with its Prolific link) and the demo's six
# versions, with one set a section instead of four. The demo's own nine sets are the same set page nine times over:
# under software GL each costs a browser about 13 s, so a whole demo survey took both tests 4 minutes.
survey_id: whole
title: "The whole survey, one set a section"
seed: 20241224

texts:
  welcome: "Welcome! You will watch short animations and put them in order."
  consent: "Taking part is voluntary and you may stop at any time. By continuing you agree to take part."
  instructions: >-
    Each page shows six characters, A to F. Watch them play (at least one full loop), then order them from best to
    worst for the question at the top. First comes a practice page.
  completion: "Thank you! Use the completion code below to get paid on Prolific."

feedback:
  - {id: difficulty, text: "How hard was it to rank the characters? (1 = very easy, 5 = very hard)", kind: scale, min: 1, max: 5}
  - {id: strategy, text: "What did you look at when you ranked the characters?", kind: text}

completion:
  code: JLWHOLE
  redirect_url: "https://app.prolific.com/submissions/complete?cc=JLWHOLE"

counterbalance:
  sections: latin_square
  sets: random

priority_rule: swap

variants:
  - ground_truth
  - noisy
  - name: bspline
    tune: {file: tune.json, weight: {mpjpe: 0.75, aae: 0.25}}
  - name: savgol
    tune: {file: tune.json, weight: {mpjpe: 0.75, aae: 0.25}}
  - name: des
    tune: {file: tune.json, weight: {mpjpe: 0.75, aae: 0.25}}
  - name: lstm
    params: {checkpoint: deepmimic_lstm.pt}

sections:
  - id: jitter
    title: Jitter
    criterion: "Rank the characters from least jitter (smoothest, no shaking) to most jitter."
    sets:
      - {clip: deepmimic/run, cycles: 6, noise: {model: final, seed: 3}, priority: mpjpe}
  - id: naturalness
    title: Naturalness
    criterion: "Rank the characters from the most natural movement to the least natural movement."
    sets_from: jitter

training:
  clip: deepmimic/walk
  cycles: 3
  noise: {model: final, seed: 1}
  priority: mpjpe

attention_check:
  section: jitter
  clip: deepmimic/walk
  cycles: 4
  noise: {model: final, seed: 2}
  priority: aae
  broken: {replaces: noisy, sd_deg: 25, seed: 7}

study:
  require_prolific: false
  allow_speed: true
