"""Shared fixtures: SMPL-X files in BEDLAM's layout, generated here (and the real BEDLAM file when present)."""

from __future__ import annotations

import hashlib
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from flask.testing import FlaskClient

# A WSGI server reads every response to the end and closes it; Werkzeug's test client leaves a streamed response
# (send_file: the web app, stimuli) open unless asked to buffer, and the open file would fail the test as a
# ResourceWarning (warnings are errors here). Buffer by default, as a server would consume the body.
_flask_open = FlaskClient.open


def _buffered_open(self: FlaskClient, *args: object, buffered: bool = True, **kwargs: object) -> object:
    return _flask_open(self, *args, buffered=buffered, **kwargs)


FlaskClient.open = _buffered_open

REPO = Path(__file__).resolve().parents[1]
SMALL_CONFIG = REPO / "tests" / "stimuli" / "small.yaml"
# Optional extra check: the licensed BEDLAM file is kept outside the repository and used only where it exists.
BEDLAM_FIXTURE = REPO.parent / "shared" / "fixtures" / "bedlam_smplx_animation.npz"

SMPLX_FRAMES, SMPLX_FPS = 126, 30


def write_smplx_animation(path: Path, *, n_frames: int = SMPLX_FRAMES, fps: int = SMPLX_FPS, seed: int = 0) -> Path:
    """An SMPL-X animation ``.npz`` with BEDLAM's keys, shapes and dtypes (y-up, root not grounded).

    ``poses`` (T, 165) float64 axis-angle for 55 joints (root 0:3, 21 body joints 3:66, jaw, eyes, hands), a copy
    of the root in ``global_ori`` (T, 3), ``trans`` (T, 3) metres with the pelvis about 1.44 m up,
    ``mocap_frame_rate`` () int64, ``betas`` (10,) float32, ``gender`` and ``motion_info`` strings. The motion is
    smooth: each joint angle a sum of two seeded low-frequency sines under 0.6 rad, the body walking along +x.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(n_frames)[:, None] / fps
    freq = rng.uniform(0.2, 1.5, size=(2, 165))
    phase = rng.uniform(0.0, 2.0 * np.pi, size=(2, 165))
    amp = rng.uniform(0.0, 0.3, size=(2, 165))
    poses = (amp[0] * np.sin(2 * np.pi * freq[0] * t + phase[0]) + amp[1] * np.sin(2 * np.pi * freq[1] * t + phase[1]))
    trans = np.stack([0.8 * t[:, 0], 1.44 + 0.02 * np.sin(2 * np.pi * 1.8 * t[:, 0]), 0.05 * t[:, 0]], axis=1)
    np.savez(path, poses=poses, global_ori=poses[:, :3].copy(), trans=trans,
             mocap_frame_rate=np.array(fps, dtype=np.int64), betas=np.zeros(10, np.float32),
             gender=np.array("male"), motion_info=np.array(["generated", "0", "tests/conftest.py", f"{fps}.0", "0",
                                                            str(n_frames)]))
    return path


@pytest.fixture(scope="session")
def generated_smplx(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_smplx_animation(tmp_path_factory.mktemp("smplx") / "smplx_animation.npz")


# The generated file always; the real BEDLAM file as a second case only where it is present, so that a fresh
# clone runs every SMPL test (none skipped) and a machine with the fixture runs each on real data too.
_SMPL_SOURCES = ["generated"] + (["bedlam"] if BEDLAM_FIXTURE.is_file() else [])


@pytest.fixture(params=_SMPL_SOURCES)
def bedlam_path(request: pytest.FixtureRequest, generated_smplx: Path) -> Path:
    """An SMPL-X animation file in BEDLAM's layout (126 frames at 30 fps, pelvis about 1.44 m up)."""
    return BEDLAM_FIXTURE if request.param == "bedlam" else generated_smplx


def _tree_digest(root: Path) -> dict[str, str]:
    return {p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.fixture(scope="session")
def small_bundle(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Path, object]]:
    """tests/stimuli/small.yaml built once for the session (no cache): ``(folder, build_bundle's result)``.

    Shared read-only by the bundle, .glb, record, bounds and report-plan tests (each made its own identical build
    before); a test that needs to change a bundle copies it first. The folder's files are hashed here and again
    at the end of the session, so a test that writes into the shared build fails the run instead of another test.
    """
    from processing.stimuli import build_bundle, load_config

    out = tmp_path_factory.mktemp("small-bundle") / "small"
    result = build_bundle(load_config(SMALL_CONFIG), out, cache=False)
    before = _tree_digest(out)
    yield out, result
    assert _tree_digest(out) == before, f"a test changed the shared small bundle in {out}"


# Session artefacts that several modules share: under pytest-xdist (make test-python runs `-n 2 --dist loadgroup`)
# every module that uses one runs on the same worker, so the artefact is built once per run, not once per worker.
_SHARED_ARTEFACTS = ("small_bundle",)

# The longest groups (seconds of a whole run, from `pytest --durations=0`, 24 Dec 18:46 UTC, the report's statistics
# on SQLite alone) are sent to the workers first, so that none of them starts last while the other worker has
# nothing left; the rest follow in collection order (the heaviest server modules would otherwise come last).
_LONGEST_FIRST = (
    "small_bundle",                                   # the small bundle and the modules that read it
    "tests/reliability/test_load.py",                 # 58 s
    "tests/server/test_server_report.py",             # 58 s
    "tests/server/test_server_backup.py",             # 54 s
    "tests/processing/test_noise_presets.py",         # 50 s
    "tests/server/test_server_publish.py",            # 41 s
    "tests/test_mocap_folder_cli.py",                 # 37 s
    "tests/server/test_server_report_exclusions.py",  # 37 s
    "tests/reliability/test_production_recipe.py",    # 36 s
    "tests/reliability/test_nginx_recipe.py",         # 35 s
    "tests/test_architecture.py",                     # 30 s
    "tests/processing/test_plugins.py",               # 26 s
    "tests/server/test_power.py",                     # 22 s
    "tests/server/test_server_report_design.py",      # 21 s
)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Give each test an ``xdist_group``: its module's, or the shared artefact's that a test of its module uses.

    A module's tests stay on one worker (its module-scoped fixtures, trained models and built bundles among them,
    are made once); the modules are spread over the workers, the longest groups first (``_LONGEST_FIRST``).
    """
    groups: dict[str, str] = {}
    for item in items:
        module = item.nodeid.split("::", 1)[0]
        shared = next((name for name in _SHARED_ARTEFACTS if name in getattr(item, "fixturenames", ())), None)
        if shared is not None or module not in groups:
            groups[module] = shared or groups.get(module, module)
    for item in items:
        item.add_marker(pytest.mark.xdist_group(groups[item.nodeid.split("::", 1)[0]]))
    first = {name: i for i, name in enumerate(_LONGEST_FIRST)}
    order = {id(item): (first.get(groups[item.nodeid.split("::", 1)[0]], len(first)), i)
             for i, item in enumerate(items)}
    items.sort(key=lambda item: order[id(item)])
