"""Loaders fed truncated, corrupt and adversarial files: a MotionError / ValueError naming the file, nothing else.

Each test runs under pytest-timeout's wall-clock limit as well as hypothesis's per-example deadline, so a hang
fails the test instead of stalling the suite. ``np.load`` must never unpickle: a pickle that would write a marker
file is planted in several places and the marker must never appear.
"""

from __future__ import annotations

import io
import json
import math
import os
import pickle
import tempfile
import zipfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import processing
from processing.datasets import embedded, npz
from processing.datasets.native import save_native
from processing.motion import Motion

# A hang in a loader fails the test (pytest-timeout, SIGALRM): 60 examples within the 3 s deadline take < 180 s.
pytestmark = pytest.mark.timeout(300)
FUZZ = settings(
    max_examples=60,
    deadline=3000,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    derandomize=True,  # the same examples on every run: a failure here reproduces
)


def load_outcome(path: Path) -> Motion | ValueError:
    """Load ``path``; a ValueError is returned (and must name the file), any other exception fails the test."""
    try:
        return processing.load(path)
    except ValueError as exc:  # MotionError is a ValueError
        assert str(path) in str(exc), f"error does not name the file: {exc}"
        assert "Traceback" not in str(exc)
        return exc


def must_fail(path: Path) -> ValueError:
    outcome = load_outcome(path)
    assert isinstance(outcome, ValueError), f"{path.name} loaded although it is invalid"
    return outcome


@pytest.fixture(scope="module")
def workdir() -> Iterator[Path]:
    with tempfile.TemporaryDirectory(prefix="jl-fuzz-") as d:
        yield Path(d)


@pytest.fixture(scope="module")
def valid_files(workdir: Path) -> dict[str, bytes]:
    """Valid files of each format: native, SMPL-X (BEDLAM-like keys), DeepMimic."""
    native = save_native(processing.load("deepmimic/walk").slice(0, 10), workdir / "native.npz")
    rng = np.random.default_rng(0)
    smpl = workdir / "smplx.npz"
    np.savez_compressed(
        smpl,
        poses=rng.normal(scale=0.2, size=(12, 165)),
        trans=rng.normal(size=(12, 3)),
        mocap_frame_rate=np.array(30.0),
        global_ori=np.zeros((12, 3)),
    )
    deepmimic = embedded.embedded_path("deepmimic/jump")
    out = {"native": native.read_bytes(), "smplx": smpl.read_bytes(), "deepmimic": deepmimic.read_bytes()}
    for name, raw in out.items():  # the seeds themselves load
        p = workdir / f"seed-{name}"
        p.write_bytes(raw)
        assert isinstance(load_outcome(p), Motion)
    return out


def _write(workdir: Path, name: str, raw: bytes) -> Path:
    path = workdir / name
    path.write_bytes(raw)
    return path


# -- truncated and corrupted real files ----------------------------------------------------------------------


@FUZZ
@given(kind=st.sampled_from(["native", "smplx", "deepmimic"]), cut=st.floats(0.0, 0.999))
def test_truncated_file_is_a_clear_error(valid_files, workdir, kind, cut):
    raw = valid_files[kind]
    must_fail(_write(workdir, "truncated", raw[: int(len(raw) * cut)]))


@FUZZ
@given(
    kind=st.sampled_from(["native", "smplx", "deepmimic"]),
    edits=st.lists(st.tuples(st.floats(0.0, 0.999), st.integers(0, 255)), min_size=1, max_size=8),
)
def test_corrupted_bytes_load_or_give_a_clear_error(valid_files, workdir, kind, edits):
    raw = bytearray(valid_files[kind])
    for where, value in edits:
        raw[int(where * len(raw))] = value
    load_outcome(_write(workdir, "corrupt", bytes(raw)))


@FUZZ
@given(raw=st.binary(max_size=4096), zip_magic=st.booleans())
def test_random_bytes_are_a_clear_error(workdir, raw, zip_magic):
    must_fail(_write(workdir, "random.bin", (b"PK\x03\x04" if zip_magic else b"") + raw))


# -- adversarial .npz contents ------------------------------------------------------------------------------

_DTYPES = ["float64", "float32", "float16", "int64", "uint8", "bool", "complex128", "U3", "S2", "V8", "struct"]
_KEYS = ["poses", "trans", "mocap_frame_rate", "mocap_framerate", "global_ori", "root_orient", "format",
         "rotations", "translation", "fps", "skeleton", "joint_names", "parents", "offsets", "fixed"]  # fmt: skip


@st.composite
def arrays(draw: st.DrawFn) -> np.ndarray:
    dtype = draw(st.sampled_from(_DTYPES))
    shape = tuple(draw(st.lists(st.sampled_from([0, 1, 2, 3, 4, 15, 22, 72, 156, 165]), max_size=3)))
    n = math.prod(shape)
    if dtype == "struct":
        return np.zeros(shape, dtype=[("x", "f8"), ("y", "i4")])
    if dtype in ("U3", "S2", "V8"):
        return np.zeros(shape, dtype=dtype)
    special = st.sampled_from([np.nan, np.inf, -np.inf, 1e308, -0.0, 0.0, 1.0, 30.0])
    # a short drawn pattern tiled over the array: real-sized arrays without drawing every element
    pattern = draw(st.lists(st.one_of(special, st.floats(-10, 10)), min_size=1, max_size=8))
    with np.errstate(all="ignore"):
        data = np.resize(np.array(pattern, dtype=np.float64), n).reshape(shape)
        if dtype == "complex128":
            return data + 1j
        if dtype in ("int64", "uint8", "bool"):
            return np.nan_to_num(data, posinf=1, neginf=0).astype(dtype)
        return data.astype(dtype)


@settings(FUZZ, max_examples=150)
@given(
    contents=st.dictionaries(st.sampled_from(_KEYS), arrays(), max_size=6),
    native_tag=st.booleans(),
    compressed=st.booleans(),
)
def test_adversarial_npz_is_a_motion_or_a_clear_error(workdir, contents, native_tag, compressed):
    if native_tag:
        contents["format"] = np.array("jitterlab-motion/1")
    path = workdir / "adversarial.npz"
    (np.savez_compressed if compressed else np.savez)(path, **contents)
    outcome = load_outcome(path)
    if isinstance(outcome, Motion):  # whatever was accepted is a valid motion
        assert np.all(np.isfinite(outcome.rotations)) and np.all(np.isfinite(outcome.translation))
        assert outcome.fps > 0


class _Planted:
    """Unpickling this writes a marker file: proof that pickled code ran."""

    marker = Path(tempfile.gettempdir()) / f"jl-pickle-ran-{os.getpid()}"

    def __reduce__(self) -> tuple:
        return (Path.write_text, (self.marker, "ran"))


@pytest.mark.parametrize("key", ["poses", "trans", "mocap_frame_rate", "format", "rotations", "skeleton"])
def test_np_load_never_runs_pickled_code(workdir, key):
    _Planted.marker.unlink(missing_ok=True)
    contents = {
        "poses": np.zeros((3, 165)),
        "trans": np.zeros((3, 3)),
        "mocap_frame_rate": np.array(30.0),
        "global_ori": np.zeros((3, 3)),
    }
    if key in ("rotations", "skeleton"):
        contents["format"] = np.array("jitterlab-motion/1")
    contents[key] = np.array([_Planted(), 1], dtype=object)
    path = workdir / "pickled.npz"
    np.savez(path, **contents)
    outcome = load_outcome(path)
    if key != "format":  # an SMPL file's unreadable 'format' is ignored; every other key is needed
        assert isinstance(outcome, ValueError)
    # the same pickle as a raw zip member without a .npy header, and as a whole file
    raw_zip = workdir / "raw-pickle.npz"
    with zipfile.ZipFile(raw_zip, "w") as zf:
        zf.writestr(f"{key}.npy", pickle.dumps(_Planted()))
    must_fail(raw_zip)
    must_fail(_write(workdir, "pickle.pkl", pickle.dumps(_Planted())))
    assert not _Planted.marker.exists(), "np.load ran pickled code"


def _npy_with_header(shape_text: str, dtype: str = "<f8", body: bytes = b"\0" * 64) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.zeros(8, dtype=dtype))
    header = buf.getvalue()[: buf.getvalue().index(b"\n") + 1]
    patched = header.replace(b"(8,)", shape_text.encode())
    # keep the header length a multiple of 64 as numpy writes it, and its declared length right
    text = patched[10:].rstrip(b"\n").rstrip(b" ")
    pad = (-(10 + len(text) + 1)) % 64
    text = text + b" " * pad + b"\n"
    return b"\x93NUMPY\x01\x00" + len(text).to_bytes(2, "little") + text + body


@FUZZ
@given(
    dims=st.lists(st.integers(0, 10**30), min_size=1, max_size=3).filter(lambda d: math.prod(d) * 8 > 64),
    key=st.sampled_from(["poses", "trans", "rotations"]),
)
def test_huge_declared_shape_is_refused_before_allocation(workdir, dims, key):
    shape = "(" + ", ".join(str(d) for d in dims) + ("," if len(dims) == 1 else "") + ")"
    path = workdir / "huge.npz"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr(f"{key}.npy", _npy_with_header(shape))
        zf.writestr("trans.npy" if key != "trans" else "poses.npy", _npy_with_header("(8,)"))
    error = must_fail(path)
    assert "declares shape" in str(error)


@pytest.mark.parametrize("header", ["(-5, 3)", "('a',)", "(1.5,)", "__import__('os')", "{}", "(" * 500 + ")" * 500])
def test_malformed_npy_header_is_a_clear_error(workdir, header):
    path = workdir / "header.npz"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("poses.npy", _npy_with_header(header))
    must_fail(path)


def test_zip_bomb_over_the_limit_is_refused(workdir, monkeypatch):
    # 40 MB of zeros deflates to about 40 kB; the limit is lowered so the test stays fast.
    path = workdir / "bomb.npz"
    np.savez_compressed(path, poses=np.zeros((40_000_000 // (165 * 8), 165)), trans=np.zeros((1, 3)))
    assert path.stat().st_size < 200_000
    monkeypatch.setattr(npz, "MAX_UNCOMPRESSED_BYTES", 10_000_000)
    assert "over the limit" in str(must_fail(path))


def test_modest_zip_bomb_under_the_limit_finishes(workdir):
    # Under the limit it is read (and rejected for its mismatched 'trans') within the no-hang guard.
    path = workdir / "bomb.npz"
    np.savez_compressed(path, poses=np.zeros((40_000_000 // (165 * 8), 165)), trans=np.zeros((1, 3)))
    assert "'trans' must have shape" in str(must_fail(path))


# -- DeepMimic JSON -----------------------------------------------------------------------------------------

json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=True) | st.text(max_size=5),
    lambda children: st.lists(children, max_size=5) | st.dictionaries(st.text(max_size=5), children, max_size=5),
    max_leaves=30,
)


@FUZZ
@given(doc=json_values)
def test_any_json_document_is_a_clear_error(workdir, doc):
    must_fail(_write(workdir, "doc.txt", json.dumps(doc).encode()))


_NUMBERS = st.one_of(
    st.floats(-4, 4),
    st.sampled_from([float("nan"), float("inf"), -float("inf"), 1e308, -1e308, 0.0]),
    st.integers(-(10**400), 10**400),
    st.text(max_size=3),
    st.none(),
    st.lists(st.floats(-1, 1), max_size=3),
)


@settings(FUZZ, max_examples=150)
@given(
    frames=st.lists(st.lists(_NUMBERS, min_size=40, max_size=48), min_size=1, max_size=4),
    loop=st.one_of(st.sampled_from(["wrap", "none"]), json_values),
)
def test_deepmimic_frames_of_any_width_and_content(workdir, frames, loop):
    path = _write(workdir, "frames.txt", json.dumps({"Loop": loop, "Frames": frames}).encode())
    outcome = load_outcome(path)
    if isinstance(outcome, Motion):
        assert all(len(f) == 44 for f in frames) and loop in ("wrap", "none")
        assert np.all(np.isfinite(outcome.rotations)) and np.all(np.isfinite(outcome.translation))


# duration, root position; root, chest, neck, right hip; knee; ankle, shoulder; elbow; left hip; knee; ...
_IDENTITY_FRAME = [1 / 30, 0, 0.9, 0] + [1, 0, 0, 0] * 4 + [0] + [1, 0, 0, 0] * 2 + [0] + [1, 0, 0, 0] + [0] + [
    1, 0, 0, 0] * 2 + [0]  # fmt: skip


@pytest.mark.parametrize(
    ("column", "value", "expected"),
    [
        (0, 1e-320, "frame rate"),  # a duration so small the frame rate overflows
        (0, -1.0, "positive duration"),
        (4, 0.0, "zero quaternion"),
        (5, 1e308, "unit quaternions"),  # its norm overflows
        (20, 1e308, None),  # a huge knee angle: sin/cos stay finite, so it loads
        (1, 10**400, "numbers only"),
        (1, "9" * 5000, "4300 digits"),
        (1, True, None),  # JSON true is read as 1.0 by numpy
    ],
    ids=[
        "tiny-duration",
        "negative-duration",
        "zero-quaternion",
        "huge-quaternion",
        "huge-angle",
        "int-1e400",
        "int-5000-digits",
        "bool",
    ],
)
def test_deepmimic_edge_values(workdir, column, value, expected):
    assert len(_IDENTITY_FRAME) == 44
    frame = list(_IDENTITY_FRAME)
    frame[4:8] = [0, 0, 0, 0] if expected == "zero quaternion" else frame[4:8]
    frame[column] = value
    text = json.dumps({"Frames": [frame, frame]})
    if isinstance(value, str):  # an integer literal beyond Python's 4300-digit limit
        text = text.replace(f'"{value}"', value)
    path = _write(workdir, "edge.txt", text.encode())
    outcome = load_outcome(path)
    if expected is None:
        assert isinstance(outcome, Motion)
    else:
        assert isinstance(outcome, ValueError) and expected in str(outcome)


def test_deeply_nested_json_is_a_clear_error(workdir):
    for doc in ("[" * 200_000 + "]" * 200_000, '{"Frames": ' + "[" * 200_000 + "]" * 200_000 + "}"):
        assert "not DeepMimic JSON" in str(must_fail(_write(workdir, "deep.txt", doc.encode())))


def test_oversized_text_file_is_refused_without_parsing(workdir):
    path = workdir / "big.txt"
    with path.open("wb") as fh:  # sparse: 65 MB declared, nothing written
        fh.truncate(65 * 1024 * 1024)
    assert "too large" in str(must_fail(path))


# -- Acclaim ASF/AMC ----------------------------------------------------------------------------------------

_AMC_DIR = Path(__file__).resolve().parents[1] / "data" / "amc"


@FUZZ
@given(which=st.sampled_from(["07.asf", "07_01.amc"]), cut=st.floats(0.0, 0.999),
       edits=st.lists(st.tuples(st.floats(0.0, 0.999), st.integers(0, 255)), max_size=8))
def test_truncated_or_corrupted_asf_amc_load_or_give_a_clear_error(workdir, which, cut, edits):
    folder = workdir / "acclaim"
    folder.mkdir(exist_ok=True)
    for name in ("07.asf", "07_01.amc"):
        raw = bytearray((_AMC_DIR / name).read_bytes())
        if name == which:
            for where, value in edits:
                raw[int(where * len(raw))] = value
            raw = raw[: max(1, int(len(raw) * (1 - cut / 2)))]  # keep at least half: a cut in the frames too
        (folder / name).write_bytes(bytes(raw))
    outcome = load_outcome(folder / "07_01.amc")
    if isinstance(outcome, Motion):
        assert np.all(np.isfinite(outcome.positions())) and outcome.fps == 120.0


_AMC_LINES = st.lists(st.one_of(
    st.sampled_from(["1", "2", "-3", "99999999999999999999", ":DEGREES", ":RADIANS", "root", "lfemur 1 2",
                     "lfemur 1 2 3", "root 0 1 2 3 4 5", "ltibia 1e308", "ltibia nan", "head 1 2 3", "x", ""]),
    st.text(alphabet="0123456789 .-eE:abc", max_size=20)), max_size=40)


@FUZZ
@given(lines=_AMC_LINES)
def test_any_amc_text_is_a_motion_or_a_clear_error(workdir, lines):
    folder = workdir / "acclaim-lines"
    folder.mkdir(exist_ok=True)
    (folder / "07.asf").write_bytes((_AMC_DIR / "07.asf").read_bytes())
    path = folder / "07_09.amc"
    path.write_text("\n".join(lines) + "\n")
    outcome = load_outcome(path)
    if isinstance(outcome, Motion):
        assert np.all(np.isfinite(outcome.positions()))


@FUZZ
@given(cut=st.floats(0.0, 0.999),
       edits=st.lists(st.tuples(st.floats(0.0, 0.999), st.sampled_from(list(b"0123456789-.{} \nJOINTEnd"))),
                      max_size=6))
def test_a_corrupted_reference_root_bvh_loads_or_gives_a_clear_error(workdir, cut, edits):
    from tests.processing.test_bvh_reference_root import bandai_layout

    raw = bytearray(bandai_layout().encode())
    for where, value in edits:
        raw[int(where * len(raw))] = value
    path = _write(workdir, "bandai.bvh", bytes(raw[: max(1, int(len(raw) * (1 - cut / 3)))]))
    outcome = load_outcome(path)
    if isinstance(outcome, Motion):
        assert np.all(np.isfinite(outcome.positions()))
