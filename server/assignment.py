"""Per-participant randomisation: section order, set order and screen positions.

Every random choice comes from one integer seed recorded with the participant, derived from the survey's seed
and the participant's sequence number, so an assignment can be recomputed and audited from the database alone.
Draw order (fixed, so that the same seed always gives the same assignment): the section order, then each
section's set order in manifest order, then each set's screen positions in survey order.
"""

from __future__ import annotations

import hashlib
import math
import random
from collections.abc import Sequence
from typing import TypeVar

T = TypeVar("T")


def participant_seed(survey_seed: int, survey_id: str, sequence: int) -> int:
    """A 31-bit seed for participant number ``sequence`` (0-based) of a survey; fits any SQL integer."""
    digest = hashlib.sha256(f"jitterlab-assignment:{survey_id}:{survey_seed}:{sequence}".encode()).digest()
    return int.from_bytes(digest[:4], "big") & 0x7FFFFFFF


def fisher_yates(items: Sequence[T], rng: random.Random) -> list[T]:
    """A uniformly random permutation of ``items`` (Durstenfeld's Fisher-Yates, drawing ``randrange(i + 1)``)."""
    out = list(items)
    for i in range(len(out) - 1, 0, -1):
        j = rng.randrange(i + 1)
        out[i], out[j] = out[j], out[i]
    return out


def balanced_latin_square_row(n: int, row: int) -> list[int]:
    """Row ``row`` of a Williams design for ``n`` conditions.

    Each condition appears equally often at each position, and (for even ``n``) follows each other condition
    equally often, over ``n`` consecutive rows; an odd ``n`` needs ``2 n`` rows (each row and its mirror).
    """
    if n < 1:
        raise ValueError(f"n must be at least 1, got {n}")
    first = [0]
    lo, hi = 1, n - 1
    for k in range(1, n):
        if k % 2:
            first.append(lo)
            lo += 1
        else:
            first.append(hi)
            hi -= 1
    period = n if n % 2 == 0 else 2 * n
    r = row % period
    out = [(c + r) % n for c in first]
    return out if r < n else out[::-1]


def order(items: Sequence[T], mode: str, sequence: int, rng: random.Random) -> list[T]:
    """``items`` in the order ``mode`` gives participant ``sequence``: "fixed", "random" or "latin_square"."""
    if mode == "fixed":
        return list(items)
    if mode == "random":
        return fisher_yates(items, rng)
    if mode == "latin_square":
        return [items[i] for i in balanced_latin_square_row(len(items), sequence)]
    raise ValueError(f"counterbalance mode must be fixed, random or latin_square, got {mode!r}")


def latin_period(manifest: dict) -> int:
    """How many rows the manifest's Latin squares repeat after (1 when no part is counterbalanced that way).

    A Williams design for ``n`` conditions balances over ``n`` rows (``2 n`` for odd ``n``); sections and each
    section's sets may use different ``n``, so the period is their least common multiple.
    """
    cb = manifest.get("counterbalance") or {}
    sizes = []
    if cb.get("sections") == "latin_square":
        sizes.append(len(manifest["sections"]))
    if cb.get("sets") == "latin_square":
        sizes += [len(sec["sets"]) for sec in manifest["sections"]]
    return math.lcm(1, *[n if n % 2 == 0 else 2 * n for n in sizes])


def stimulus_url(stimulus_id: str) -> str:
    return f"/api/v1/stimuli/{stimulus_id}.glb"


def build_assignment(manifest: dict, sequence: int, seed: int) -> dict:
    """The assignment document for participant ``sequence`` with ``seed``.

    Returns ``{"sections": [{"section_id", "title", "criterion", "sets": [{"set_id", "stimuli": [{"label",
    "url", "stimulus_id"}]}]}]}``; ``stimulus_id`` is stored for the analysis and stripped before a participant
    sees it (the url carries the same opaque id).
    """
    rng = random.Random(seed)
    cb = manifest.get("counterbalance") or {}
    labels = manifest["labels"]
    sections = order(manifest["sections"], cb.get("sections", "fixed"), sequence, rng)
    set_orders = [order(sec["sets"], cb.get("sets", "fixed"), sequence, rng) for sec in sections]
    out = []
    for sec, sets in zip(sections, set_orders, strict=True):
        out_sets = []
        for st in sets:
            shown = fisher_yates(st["stimuli"], rng)
            out_sets.append({"set_id": st["set_id"], "stimuli": [
                {"label": label, "url": stimulus_url(s["stimulus_id"]), "stimulus_id": s["stimulus_id"]}
                for label, s in zip(labels, shown, strict=True)]})
        out.append({"section_id": sec["section_id"], "title": sec.get("title", sec["section_id"]),
                    "criterion": sec.get("criterion", ""), "sets": out_sets})
    return {"sections": out}


def public_assignment(assignment: dict, participant_id: str | None = None) -> dict:
    """The assignment as the participant sees it: labels and urls, no stimulus ids.

    With ``participant_id`` each url carries ``?p=<participant_id>``, so the server can note when this participant
    first fetched a set's files (a quality signal: a ranking sent before one loop could have played).
    """
    query = f"?p={participant_id}" if participant_id else ""
    return {"sections": [
        {**{k: v for k, v in sec.items() if k != "sets"},
         "sets": [{"set_id": st["set_id"], "stimuli": [{"label": s["label"], "url": s["url"] + query}
                                                         for s in st["stimuli"]]} for st in sec["sets"]]}
        for sec in assignment["sections"]]}


def set_ids_in_order(assignment: dict) -> list[str]:
    return [st["set_id"] for sec in assignment["sections"] for st in sec["sets"]]
