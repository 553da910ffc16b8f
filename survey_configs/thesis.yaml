# The thesis's qualitative study (Bergöö & Lundgren 2024, section 3.5) on BEDLAM animation files.
#   jitterlab build survey_configs/thesis.yaml --out build/thesis
#
# Getting the data: BEDLAM is licensed for non-commercial research only, so its files are not in this repository.
# Register on the BEDLAM website (Max Planck Institute for Intelligent Systems), accept the licence, and download
# the SMPL-X animation files (one .npz per sequence, keys poses (T, 165), trans, mocap_frame_rate = 30; see
# docs/formats.md section 1). Put the four sequences below under data/bedlam/ at the repository
# root (paths here are relative to this file), renamed as listed, or edit the paths.
#
# Choosing the four (thesis 3.5.2): two sequences whose ground truth itself shows estimation artefacts (does
# filtering help with real noise?), and two clean ones; of the four, two with a limb that the final noise model
# clearly distorts, two where the character moves around like in sport. The thesis does not name its files:
# preview a candidate with the noise first (jitterlab build, then the researcher preview) and keep those that fit.
#
# The LSTM checkpoints: the thesis kept its best model per metric (4.2.1: sequence length 5, acceleration weight
# 0.25 for MPJPE, 0.75 for AAE). Train them on BEDLAM/AMASS files (SMPL skeleton) with
#   jitterlab train-lstm --train-clips data/bedlam/train/*.npz --validation-clips data/bedlam/val/*.npz \
#       --seq-len 5 --acc-weight 0.25 --out survey_configs/bedlam_lstm_mpjpe.pt   (and 0.75 -> _aae.pt)
# (a checkpoint's path in this file is taken relative to this file's folder)
survey_id: thesis
title: "Smoothing noisy 3D pose data: which motion looks best?"
# A large seed: stimulus ids are derived from it, so it must not be guessable.
seed: 7301982465

texts:
  welcome: >-
    Welcome, and thank you for helping us. You will rank short animations of a character. It takes about
    10 minutes.
  consent: >-
    Taking part is voluntary and you may stop at any time. We store your rankings, the time spent on each page and
    your Prolific ID, without your name, for research on motion capture. By continuing you agree to take part.
  instructions: >-
    Each page shows six characters doing the same movement, processed in different ways. Watch at least one full
    loop, then order them from best to worst for the question at the top of the page.
  completion: "Thank you! Your answers are saved; use the completion code below on Prolific."

feedback:
  - {id: difficulty, text: "How hard was it to rank the characters? (1 = very easy, 5 = very hard)", kind: scale,
     min: 1, max: 5}
  - {id: strategy, text: "What did you look at when ranking?"}

completion:
  code: THESIS24
  redirect_url: "https://app.prolific.com/submissions/complete?cc=THESIS24"

# The thesis showed its sections in a fixed order; a Latin square removes the order effect it reports (5.2.4).
counterbalance: {sections: latin_square, sets: random}
priority_rule: swap

# Thesis tables 4.7 (MPJPE priority) and 4.9 (AAE priority).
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
    by_priority:
      mpjpe: {alpha: 0.70, beta: 0.05}
      aae: {alpha: 0.51, beta: 0.09}
  - name: lstm
    by_priority:
      mpjpe: {checkpoint: ./bedlam_lstm_mpjpe.pt}
      aae: {checkpoint: ./bedlam_lstm_aae.pt}

sections:
  - id: jitter
    title: Jitter
    criterion: "Rank the characters from least jitter and noise to most."
    sets:
      - {clip: ../data/bedlam/real_noise_1.npz, duration_s: 4, noise: {model: final, seed: 1}, priority: mpjpe}
      - {clip: ../data/bedlam/real_noise_2.npz, duration_s: 4, noise: {model: final, seed: 2}, priority: aae}
      - {clip: ../data/bedlam/moving_1.npz, duration_s: 4, noise: {model: final, seed: 3}, priority: mpjpe}
      - {clip: ../data/bedlam/moving_2.npz, duration_s: 4, noise: {model: final, seed: 4}, priority: aae}
  - id: naturalness
    title: Naturalness
    criterion: "Rank the characters from the most natural movement to the least natural."
    sets_from: jitter
