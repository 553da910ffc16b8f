"""Smoothing-method plugins: the example package installed from examples/ with pip, used by evaluate, tune, build.

The example is installed into a fresh virtual environment made for this test module, which sees jitterlab's
environment through a ``.pth`` file: installing it into the shared ``.venv`` itself would add ``median`` to
``processing.smoothing.names()`` for every other test running at the same time.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import sysconfig
import textwrap
from pathlib import Path

import numpy as np
import pytest

import processing
from processing.smoothing import get, names, resolve
from processing.smoothing.plugins import provenance
from processing.stimuli import load_config
from processing.stimuli.config import ConfigError

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "jitterlab-median"


def _run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    out = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=600, **kw)
    assert out.returncode == 0, f"{' '.join(map(str, cmd))}\n{out.stdout[-2000:]}\n{out.stderr[-3000:]}"
    return out


@pytest.fixture(scope="module")
def plugin_python(tmp_path_factory) -> Path:
    """A venv's python with the example plugin pip-installed from examples/ (a real wheel build and install)."""
    venv = tmp_path_factory.mktemp("plugin") / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)])
    python = venv / "bin" / "python"
    site = Path(_run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"]).stdout.strip())
    # addsitedir also runs the .pth files there (jitterlab's own editable install among them)
    (site / "jitterlab-parent.pth").write_text(f"import site; site.addsitedir({sysconfig.get_paths()['purelib']!r})\n")
    # pip builds in the source folder: a copy keeps build/ and *.egg-info out of examples/
    source = shutil.copytree(EXAMPLE, venv.parent / "source", ignore=shutil.ignore_patterns("build", "*.egg-info"))
    _run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "--no-build-isolation",
          "--no-index", "--quiet", str(source)])
    return python


def test_the_installed_plugin_is_listed_and_loaded_through_its_entry_point(plugin_python):
    code = ("import processing.smoothing as s, json; from processing.smoothing.plugins import provenance; "
            "m = s.get('median'); "
            "print(json.dumps([s.names(), m.name, [p.name for p in m.params], provenance('median')]))")
    listed, name, params, prov = json.loads(_run([str(plugin_python), "-c", code]).stdout)
    assert "median" in listed and "savgol" in listed
    assert name == "median" and params == ["window_length"]
    assert prov["distribution"] == "jitterlab-median" and prov["version"] == "0.1.0"
    assert prov["entry_point"] == "median" and prov["target"] == "jitterlab_median:MEDIAN"
    # the example's own tests pass against the installed package
    _run([str(plugin_python), "-m", "pytest", "-q", "-p", "no:cacheprovider", str(EXAMPLE / "tests")])


def test_evaluate_and_tune_take_the_plugin(plugin_python, tmp_path):
    _run([str(plugin_python), "-m", "jitterlab", "evaluate", "--clips", "deepmimic/walk", "--seeds", "0",
          "--methods", "median:window_length=5", "jitterlab_median:MEDIAN:window_length=9", "--no-tune",
          "--no-progress", "--out", str(tmp_path / "ev")])
    rows = json.loads((tmp_path / "ev" / "evaluate.json").read_text())["tables"]["methods"]
    by_label = {r["label"]: r for r in rows}
    assert {"median:window_length=5", "jitterlab_median:MEDIAN:window_length=9"} <= set(by_label)
    noisy = by_label["Noise"]
    for label in ("median:window_length=5", "jitterlab_median:MEDIAN:window_length=9"):
        assert by_label[label]["mpjpe_mm"] < noisy["mpjpe_mm"]
    _run([str(plugin_python), "-m", "jitterlab", "tune", "--clips", "deepmimic/walk", "--validation-clips",
          "deepmimic/run", "--methods", "median", "--weights", "0.5", "--no-thesis-strategies", "--no-progress",
          "--out", str(tmp_path / "tune.json")])
    entry = json.loads((tmp_path / "tune.json").read_text())["results"]["median"]["0.5"]["mean_error"]
    assert entry["params"]["window_length"] in (3, 5, 7, 9, 13)  # the plugin's own grid


def test_build_records_the_plugin_and_its_version_in_the_key(plugin_python, tmp_path):
    out = tmp_path / "bundle"
    _run([str(plugin_python), "-m", "jitterlab", "build", str(EXAMPLE / "median_study.yaml"), "--out", str(out),
          "--quiet"])
    key = json.loads((out / "key.json").read_text())
    medians = [s for s in key["stimuli"].values() if s["variant"] == "median"]
    assert len(medians) == 2
    for s in medians:
        assert s["params"] == {"window_length": 7}  # "0.2s" at 30 fps
        assert s["plugin"]["distribution"] == "jitterlab-median" and s["plugin"]["version"] == "0.1.0"
        assert len(s["plugin"]["sha256"]) == 64
        assert s["metrics"]["mpjpe_mm"] > 0
    others = [s for s in key["stimuli"].values() if s["variant"] != "median"]
    assert all("plugin" not in s for s in others)


# -- import paths, in this process (a module written to tmp_path) ----------------------------------------------


@pytest.fixture()
def local_module(tmp_path, monkeypatch):
    (tmp_path / "my_filters.py").write_text(textwrap.dedent('''
        """Filters a researcher keeps next to their study."""
        import numpy as np
        __version__ = "2.1"

        def mean3(x, fps, *, passes: int = 1, scale=1.0):
            """Three-frame moving mean."""
            for _ in range(passes):
                x = np.concatenate([x[:1], (x[:-2] + x[1:-1] + x[2:]) / 3.0, x[-1:]])
            return x * scale

        def wrong(x):
            return x

        NOT_A_METHOD = 3
    '''))
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def test_a_plain_function_by_import_path_gets_specs_from_its_signature(local_module):
    m = get("my_filters:mean3")
    assert [(p.name, p.type, p.default) for p in m.params] == [("passes", int, 1), ("scale", float, 1.0)]
    assert "my_filters:mean3" in names()
    with pytest.raises(ValueError, match=r"my_filters:mean3: parameter 'passes' must be a whole number"):
        resolve("my_filters:mean3", {"passes": 1.5}, n_frames=10, fps=30.0)
    clean = processing.load("deepmimic/walk")
    noisy = processing.noise.apply(clean, "initial", seed=0)
    out = processing.smooth(noisy, "my_filters:mean3", passes=2)
    assert np.allclose(np.linalg.norm(out.rotations, axis=-1), 1.0)
    prov = provenance("my_filters:mean3")
    assert prov["distribution"] is None and prov["version"] == "2.1" and len(prov["sha256"]) == 64


@pytest.mark.parametrize(("target", "message"), [
    ("no_such_module_xyz:f", r"cannot import module 'no_such_module_xyz'"),
    ("my_filters:missing", r"module 'my_filters' has no attribute 'missing'"),
    ("my_filters:wrong", r"a channel filter takes \(x, fps, \*, params\.\.\.\)"),
    ("my_filters:NOT_A_METHOD", r"is neither a processing.smoothing.Method nor a function"),
])
def test_a_bad_import_path_is_one_clear_error(local_module, target, message):
    with pytest.raises(ValueError, match=message):
        get(target)


def test_a_config_names_a_method_by_import_path_and_a_bad_one_by_key_path(local_module, tmp_path):
    text = (EXAMPLE / "median_study.yaml").read_text()
    good = text.replace("  - name: median\n    params: {window_length: \"0.2s\"}",
                        "  - name: mean\n    method: \"my_filters:mean3\"\n    params: {passes: 2}")
    assert good != text
    (tmp_path / "good.yaml").write_text(good)
    plan = load_config(tmp_path / "good.yaml")
    assert [v.method for v in plan.all_sets()[0].variants][-1] == "my_filters:mean3"
    (tmp_path / "bad.yaml").write_text(good.replace("my_filters:mean3", "my_filters:missing"))
    with pytest.raises(ConfigError, match=r"bad\.yaml: variants\[3\]\.method: method 'my_filters:missing': module "
                                          r"'my_filters' has no attribute 'missing'"):
        load_config(tmp_path / "bad.yaml")
