"""`jitterlab init DIR`: a new study folder with a commented starter config, a README and the folders it uses."""

from __future__ import annotations

import argparse
import re
import secrets
from pathlib import Path

HELP = "start a new study in DIR: a commented survey.yaml that builds as it is, a README and data/ outputs/ folders"

_ID = re.compile(r"[^a-z0-9_-]+")

CONFIG = """\
# {title}: a perceptual ranking study made with `jitterlab init`. It builds as it is, on clips that ship with
# jitterlab; replace them with your own. Check it (every problem at once, each with its key path), then build:
#   jitterlab build survey.yaml --check
#   jitterlab build survey.yaml --out build/bundle
# Paths in this file are relative to it. The whole flow: docs/own-study.md in the jitterlab repository.
survey_id: {survey_id}
title: "{title}"
# Stimulus ids are derived from the seed: keep it secret and never change it once participants have started.
seed: {seed}

texts:
  welcome: "Welcome! You will watch short animations of a character and put them in order. It takes about 5 minutes."
  consent: >-
    Taking part is voluntary and you may stop at any time. We store your rankings, the time you spend on each
    page and your Prolific ID, without your name, for research on human motion. By continuing you agree.
  instructions: >-
    Each page shows four characters doing the same movement in slightly different ways. Watch at least one full
    loop, then order them from best to worst for the question at the top of the page.
  completion: "Thank you! Your answers are saved. Use the completion code below on Prolific."

feedback:
  - {{id: difficulty, text: "How hard was it to rank the characters? (1 = very easy, 5 = very hard)", kind: scale,
     min: 1, max: 5}}
  - {{id: comments, text: "Anything else you would like to tell us?"}}

# Prolific: the study's completion code; participants are sent to redirect_url when they finish.
completion:
  code: "{code}"   # quoted: a code of digits only must stay text
  redirect_url: "https://app.prolific.com/submissions/complete?cc={code}"

# How the server runs the study (docs/running-a-study.md); every key is optional:
# study:
#   max_participants: 60              # no new starts once 60 have started (completed plus in progress)
#   closes_at: 2027-01-31T18:00:00Z   # no new starts from then on
#   require_prolific: true            # default with a completion code: starts without PROLIFIC_PID are refused
#   lab_mode: false                   # true: many participants behind one address (a lab, a campus NAT)
#   limits: {{starts: "30 per minute;300 per hour", screenouts: "30 per minute;300 per hour"}}

counterbalance: {{sections: latin_square, sets: random}}
# "swap": a clip shown with MPJPE-priority parameters in one section gets AAE-priority ones in the next.
# "none": no priorities at all (every variant takes plain params).
priority_rule: none

# 2 to 8 versions of the motion on every page. Each is one of:
#   ground_truth, noisy                       the clip itself, and the noisy input every method smooths
#   - name: savgol                            a built-in method (jitterlab evaluate --help lists them) with params
#     params: {{window_length: "0.5s", polyorder: 3}}     (time in frames, or seconds as "0.5s")
#   - name: mine                              your own method: an installed plugin's name, or an import path
#     method: "my_package.filters:smooth"     (a Method, or a function f(x, fps, *, param=default))
#   - name: smoothnet                         a method's output computed elsewhere, on the clip's skeleton and fps:
#     source: outputs/smoothnet_walk.npz      the whole clip, the set's frames, or frames: [start, stop) of it
variants:
  - ground_truth
  - noisy
  - name: savgol
    params: {{window_length: "0.5s", polyorder: 3}}
  - name: gaussian
    params: {{sigma: "0.05s"}}

# Any number of sections, each asking its own question; criterion_id names the question for the report.
sections:
  - id: jitter
    title: Jitter
    criterion: "Rank the characters from least jitter (smoothest, no shaking) to most jitter."
    criterion_id: jitter
    # A set: a clip (embedded deepmimic/..., or a file of yours in data/: .bvh, .npz from BEDLAM/AMASS or
    # Motion.save, DeepMimic .txt), exactly one of duration_s / cycles / frames: [start, stop), and its noise:
    #   noise: {{model: final, seed: 3}}          a noise model (initial, final, dropout; params to change it), or
    #   noisy: {{source: data/estimate.npz, offset: 0}}   a real estimator's output (offset: its frame that is the
    #                                            clip's frame 0; another fps is resampled by slerp). Without clip:
    #                                            real noise with no ground truth (no metrics).
    sets:
      - {{clip: deepmimic/walk, cycles: 2, noise: {{model: final, seed: 3}}}}
      - {{clip: deepmimic/run, duration_s: 3, noise: {{model: initial, seed: 4}}}}
  - id: naturalness
    title: Naturalness
    criterion: "Rank the characters from the most natural movement to the least natural movement."
    criterion_id: naturalness
    sets_from: jitter   # the same clips, under this section's question

# A practice page before the real ones (not analysed).
training: {{clip: deepmimic/walk, frames: [0, 30], noise: {{model: initial, seed: 1}}}}
"""

README = """\
# {title}

A perceptual ranking study made with `jitterlab init`. Participants see a few versions of the same motion side
by side and rank them; the report says which version they prefer and how sure we can be.

| Path | What |
|---|---|
| `survey.yaml` | the study: texts, versions (variants), sections (questions) and sets (clips) |
| `data/` | your clips (BVH, BEDLAM/AMASS `.npz`, DeepMimic `.txt`, native `.npz`) and real estimator outputs |
| `outputs/` | methods' outputs computed elsewhere, used as `source:` variants |
| `build/` | what `jitterlab build` writes (not to be edited; safe to delete) |

```sh
jitterlab build survey.yaml --check                 # every problem at once, each with its key path
jitterlab build survey.yaml --out build/bundle      # the characters, manifest.json (public), key.json (private)
jitterlab preview build/bundle jitter-1 build/jitter-1.png   # a still of one set
jitterlab publish build/bundle                      # into the survey database (DATABASE_URL)
jitterlab serve                                     # participants: /s/{survey_id}; researchers: /admin
jitterlab report {survey_id} --out build/report     # figures, tables and the tidy CSV, once answers are in
```

On Prolific, set the study URL to
`https://YOUR-SERVER/s/{survey_id}?PROLIFIC_PID={{{{%PROLIFIC_PID%}}}}&STUDY_ID={{{{%STUDY_ID%}}}}&SESSION_ID={{{{%SESSION_ID%}}}}`
and the completion code to the one in `survey.yaml` (`completion.code`).
"""

FOLDER_NOTES = {
    "data": "Your clips and real estimator outputs go here; survey.yaml names them as data/FILE.\n",
    "outputs": "Outputs of methods run elsewhere (same skeleton and fps as the clip) go here; survey.yaml names them "
               "as source: outputs/FILE.\n",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dir", metavar="DIR", help="the study's folder (created; must be empty if it exists)")
    parser.add_argument("--title", default=None, help="the study's title (default: from the folder's name)")


def run(args: argparse.Namespace) -> int:
    root = Path(args.dir)
    if root.exists() and (not root.is_dir() or any(root.iterdir())):
        raise ValueError(f"{root}: exists and is not an empty folder; choose a new DIR")
    survey_id = _ID.sub("-", root.resolve().name.lower()).strip("-_")[:64] or "study"
    if not survey_id[0].isalnum():
        survey_id = f"s{survey_id}"[:64]
    title = args.title or root.resolve().name.replace("-", " ").replace("_", " ").strip().capitalize() or "Study"
    if '"' in title or "\\" in title:
        raise ValueError(f"--title {title!r}: leave out double quotes and backslashes")
    fields = {"survey_id": survey_id, "title": title,
              # a random seed and completion code: neither may be guessable by participants
              "seed": secrets.randbelow(9 * 10**9) + 10**9, "code": secrets.token_hex(4).upper()}
    root.mkdir(parents=True, exist_ok=True)
    (root / "survey.yaml").write_text(CONFIG.format(**fields), encoding="utf-8")
    (root / "README.md").write_text(README.format(**fields), encoding="utf-8")
    for name, note in FOLDER_NOTES.items():
        (root / name).mkdir()
        (root / name / "README.txt").write_text(note, encoding="utf-8")
    (root / "build").mkdir()
    print(f"wrote {root}/survey.yaml, README.md, data/, outputs/, build/\n"
          f"next: cd {root} && jitterlab build survey.yaml --check && jitterlab build survey.yaml --out build/bundle")
    return 0
