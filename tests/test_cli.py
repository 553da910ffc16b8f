"""The `jitterlab` command: every subcommand's help, thin imports, one-line errors."""

from __future__ import annotations

import subprocess
import sys

import pytest

from jitterlab.cli import _command_modules

COMMANDS = [name for name, _ in _command_modules()]


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "jitterlab.cli", *args], capture_output=True, text=True, timeout=120)


def test_expected_commands_present():
    assert {"datasets", "evaluate", "tune", "train-lstm", "build", "publish", "serve", "admin", "report"} <= set(
        COMMANDS
    )


@pytest.mark.parametrize("command", COMMANDS)
def test_subcommand_help(command):
    out = _run(command, "--help")
    assert out.returncode == 0, out.stderr
    assert "usage: jitterlab" in out.stdout
    assert "Traceback" not in out.stderr


def test_building_the_parser_loads_no_heavy_library():
    code = (
        "import sys\n"
        "from jitterlab.cli import build_parser\n"
        "build_parser()\n"
        "print(sorted(m for m in ('torch', 'numpy', 'scipy', 'flask', 'matplotlib') if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr


def test_bad_input_is_one_line_exit_2(tmp_path):
    out = _run("build", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "out"))
    assert out.returncode == 2
    assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1
