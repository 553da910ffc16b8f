"""Which answers go into the statistics, and how many were left out and why (the report states every count).

In order: attention-check sets (they test the participant, not the methods); participants with a quality flag
when the manifest's ``analysis.exclude_flagged`` is true; sets played below ``analysis.min_fps`` frames per
second (sets without a playback record are kept and counted).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import pandas as pd

from server.report.design import Analysis


@dataclass(frozen=True)
class Exclusions:
    attention_answers: int = 0            # participant x attention-check set answers left out
    flagged: tuple[str, ...] = ()         # participants with a quality flag
    flagged_excluded: bool = False        # whether they were left out (analysis.exclude_flagged)
    low_fps: tuple[tuple[str, str, float], ...] = ()   # (participant_id, set_id, fps) below min_fps, left out
    min_fps: float = 0.0
    no_playback: int = 0                  # answers (participant x set) without a playback record: kept
    tab_hidden: int = 0                   # answers whose tab was hidden at some point during the set: kept
    flag_counts: dict[str, int] = field(default_factory=dict)   # flag -> participants carrying it

    def notes(self) -> list[str]:
        out = []
        if self.attention_answers:
            out.append(f"{self.attention_answers} answers to attention-check sets are left out of the statistics "
                       "(see the attention-check table).")
        if self.flagged:
            kinds = ", ".join(f"{k} ({n})" for k, n in sorted(self.flag_counts.items()))
            what = "left out" if self.flagged_excluded else "kept (analysis.exclude_flagged is false)"
            out.append(f"{len(self.flagged)} participants carry a quality flag and are {what}: {kinds}.")
        if self.low_fps:
            out.append(f"{len(self.low_fps)} answers played below {self.min_fps:g} frames per second "
                       "(analysis.min_fps) are left out.")
        if self.no_playback and self.min_fps > 0:
            out.append(f"{self.no_playback} answers carry no frame-rate record and are kept.")
        if self.tab_hidden:
            out.append(f"{self.tab_hidden} answers had the browser tab hidden during the set (kept).")
        return out

    def table(self) -> list[dict]:
        rows = [{"reason": "attention_check_set", "participant_id": "", "set_id": "", "value": "",
                 "excluded": True}] if self.attention_answers else []
        rows += [{"reason": "quality_flag", "participant_id": pid, "set_id": "", "value": "",
                  "excluded": self.flagged_excluded} for pid in self.flagged]
        rows += [{"reason": "below_min_fps", "participant_id": pid, "set_id": sid, "value": f"{fps:.6g}",
                  "excluded": True} for pid, sid, fps in self.low_fps]
        return rows


def _answers(df: pd.DataFrame) -> pd.DataFrame:
    """One row per participant x set."""
    return df.drop_duplicates(["participant_id", "set_id"])


def apply(rows: Sequence[dict], analysis: Analysis) -> tuple[pd.DataFrame, Exclusions]:
    """The rows that go into the statistics, as a DataFrame, and what was left out."""
    df = pd.DataFrame(list(rows))
    if df.empty:
        return df, Exclusions(min_fps=analysis.min_fps)
    check = df["attention_check"].astype(bool)
    attention = int(_answers(df[check]).shape[0])
    df = df[~check]
    flags = df.get("quality_flags", pd.Series("", index=df.index)).fillna("").astype(str)
    per_participant = flags.groupby(df["participant_id"]).first()
    flagged = tuple(sorted(per_participant[per_participant != ""].index))
    counts: dict[str, int] = {}
    for text in per_participant[per_participant != ""]:
        for flag in text.split(";"):
            counts[flag] = counts.get(flag, 0) + 1
    if analysis.exclude_flagged and flagged:
        df = df[~df["participant_id"].isin(flagged)]
    answers = _answers(df)
    fps = pd.to_numeric(answers.get("playback_fps"), errors="coerce") if "playback_fps" in answers else None
    low: tuple[tuple[str, str, float], ...] = ()
    no_playback = 0
    if fps is not None:
        no_playback = int(fps.isna().sum())
        if analysis.min_fps > 0:
            slow = answers[fps < analysis.min_fps]
            low = tuple((str(r.participant_id), str(r.set_id), float(r.playback_fps))
                        for r in slow.itertuples(index=False))
            drop = pd.MultiIndex.from_frame(slow[["participant_id", "set_id"]])
            keys = pd.MultiIndex.from_frame(df[["participant_id", "set_id"]])
            df = df[~keys.isin(drop)]
    else:
        no_playback = int(answers.shape[0])
    hidden = int(answers["tab_hidden"].eq(True).sum()) if "tab_hidden" in answers else 0
    return df, Exclusions(attention, flagged, bool(analysis.exclude_flagged), low, analysis.min_fps,
                          no_playback, hidden, counts)
