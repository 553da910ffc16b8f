"""Shared fixtures: where the licensed BEDLAM fixture lives (outside the repository)."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
BEDLAM_FIXTURE = SHARED / "fixtures" / "bedlam_smplx_animation.npz"


@pytest.fixture
def bedlam_path() -> Path:
    if not BEDLAM_FIXTURE.is_file():
        pytest.skip(f"BEDLAM fixture not present at {BEDLAM_FIXTURE} (licensed data, kept outside the repo)")
    return BEDLAM_FIXTURE
