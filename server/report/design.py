"""The study's design as the report reads it: criteria, panels and the planned analysis, from the bundle.

A *panel* is one criterion (a section's ``criterion_id``; sections sharing one are pooled) crossed with the
sets' filter priority when the sets carry one, and split further when sets of the same criterion show
different variant lists (mean ranks out of 4 and out of 6 cannot be pooled). The thesis's design gives its
four panels: jitter / naturalness x MPJPE / AAE priority. Nothing here looks at the words of an id.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

# Display order of the priorities the survey schema knows; any other value comes after them alphabetically,
# sets without a priority ("") last.
_PRIORITY_ORDER = ("mpjpe", "aae")


@dataclass(frozen=True)
class PanelSpec:
    """One panel: the criterion, the priority ("" when the sets have none) and the variants its sets show."""

    criterion_id: str
    priority: str
    variants: tuple[str, ...]          # sorted variant names of the panel's sets
    title: str                         # the section's title (the criterion id when there is none)
    criterion: str                     # the instruction text participants read
    split: bool = False                # True when the criterion's sets show more than one variant list

    @property
    def key(self) -> tuple[str, str, tuple[str, ...]]:
        return (self.criterion_id, self.priority, self.variants)

    @property
    def label(self) -> str:
        """A short unique name for tables: ``jitter/mpjpe``, ``motion`` or ``motion/4 variants``."""
        parts = [self.criterion_id] + ([self.priority] if self.priority else [])
        if self.split:
            parts.append(f"{len(self.variants)} variants: {'+'.join(self.variants)}")
        return "/".join(parts)


@dataclass(frozen=True)
class Analysis:
    """The manifest's ``analysis`` block (defaults when the bundle has none)."""

    alpha: float = 0.05
    power: float = 0.8
    effect: float = 0.5
    min_fps: float = 0.0               # sets played below this frame rate are left out; 0: keep every set
    exclude_flagged: bool = False      # leave out participants with a quality flag

    @classmethod
    def from_manifest(cls, manifest: Mapping[str, Any]) -> Analysis:
        block = manifest.get("analysis") or {}
        known = {k: block[k] for k in ("alpha", "power", "effect", "min_fps", "exclude_flagged") if k in block}
        if known.get("min_fps") is None:
            known["min_fps"] = 0.0
        return cls(**known)


@dataclass(frozen=True)
class Design:
    panels: tuple[PanelSpec, ...]
    analysis: Analysis = field(default_factory=Analysis)
    source: str = "manifest"           # "manifest" or "responses" (a CSV without its bundle)
    no_truth: tuple[str, ...] = ()     # sets with real noise and no ground truth: no metrics
    record: Mapping[str, Any] | None = field(default=None, compare=False)  # the bundle's study record

    @property
    def criteria(self) -> list[str]:
        return list(dict.fromkeys(p.criterion_id for p in self.panels))


def criterion_id_of(section: Mapping[str, Any]) -> str:
    """The section's ``criterion_id``; bundles built before it existed fall back to the section id."""
    return str(section.get("criterion_id") or section["section_id"])


def _priority_rank(p: str) -> tuple[int, str]:
    if p in _PRIORITY_ORDER:
        return (_PRIORITY_ORDER.index(p), p)
    return (len(_PRIORITY_ORDER) + (1 if p == "" else 0), p)


def _panels(entries: Sequence[tuple[str, str, tuple[str, ...], str, str]]) -> tuple[PanelSpec, ...]:
    """Panels from ``(criterion_id, priority, variants, title, criterion)`` per set, criteria in first-seen order."""
    criteria = list(dict.fromkeys(e[0] for e in entries))
    first: dict[tuple[str, str, tuple[str, ...]], tuple[str, str]] = {}
    variant_lists: dict[str, set[tuple[str, ...]]] = {}
    for cid, prio, variants, title, text in entries:
        first.setdefault((cid, prio, variants), (title, text))
        variant_lists.setdefault(cid, set()).add(variants)
    keys = sorted(first, key=lambda k: (criteria.index(k[0]), _priority_rank(k[1]), len(k[2]), k[2]))
    return tuple(PanelSpec(cid, prio, variants, *first[(cid, prio, variants)],
                           split=len(variant_lists[cid]) > 1) for cid, prio, variants in keys)


def from_bundle(manifest: Mapping[str, Any], key: Mapping[str, Any]) -> Design:
    """The design of a published bundle: sections in the manifest's order, attention-check sets left out.

    Parameters
    ----------
    manifest, key : mapping
        ``manifest.json`` and ``key.json`` as documented in docs/contracts.md section 3.
    """
    variants_of: dict[str, set[str]] = {}
    for stim in key["stimuli"].values():
        variants_of.setdefault(stim["set_id"], set()).add(stim["variant"])
    entries = []
    no_truth = tuple(sorted(sid for sid, kset in key["sets"].items() if kset.get("ground_truth") is False))
    for sec in manifest["sections"]:
        cid = criterion_id_of(sec)
        for st in sec["sets"]:
            kset = key["sets"].get(st["set_id"], {})
            if kset.get("attention_check"):
                continue
            entries.append((cid, kset.get("priority") or "", tuple(sorted(variants_of.get(st["set_id"], ()))),
                            str(sec.get("title") or cid), str(sec.get("criterion", ""))))
    return Design(_panels(entries), Analysis.from_manifest(manifest), no_truth=no_truth, record=key.get("record"))


def from_rows(rows: Sequence[Mapping[str, Any]], analysis: Analysis | None = None) -> Design:
    """The design seen in tidy rows alone (a CSV without its bundle): criteria in alphabetical order."""
    per_set: dict[tuple[str, str], dict[str, Any]] = {}
    for r in rows:
        if r["attention_check"]:
            continue
        entry = per_set.setdefault((r["participant_id"], r["set_id"]), {
            "cid": r["criterion_id"], "prio": r["priority"] or "", "title": r["criterion_id"],
            "text": r["criterion"], "variants": set()})
        entry["variants"].add(r["variant"])
    entries = sorted({(e["cid"], e["prio"], tuple(sorted(e["variants"])), e["title"], e["text"])
                      for e in per_set.values()})
    return Design(_panels(entries), analysis or Analysis(), source="responses")
