"""Synthetic bundles for the reliability tests (the server's own generator, docs/contracts.md section 3)."""

from __future__ import annotations

from pathlib import Path


def make_bundle(directory: Path, survey_id: str = "reliability", sets_per_panel: int = 2) -> Path:
    """A synthetic bundle (4 x ``sets_per_panel`` sets of 6 stimuli) written in ``directory``."""
    from server import synthetic

    manifest, key, blobs = synthetic.make_bundle(survey_id=survey_id, sets_per_panel=sets_per_panel)
    return synthetic.write_bundle(directory, manifest, key, blobs)
