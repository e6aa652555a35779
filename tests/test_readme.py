"""Every code block of README.md runs: the Python blocks in order in one namespace, the bash
blocks that are not the install/setup lines in a shell with `rrr-pin` on PATH."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCKS = re.findall(r"```(\w+)\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)
SETUP_MARK = "python3 -m venv"
"""The install block: CI runs its commands itself (.ci/run), so it is not repeated here."""


def test_readme_python_blocks_run_in_order(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace = {"tmp_dir": tmp_path}
    blocks = [code for kind, code in BLOCKS if kind == "python"]
    assert len(blocks) >= 4
    for code in blocks:
        exec(compile(code, "README.md", "exec"), namespace)
    assert (tmp_path / "run.npz").is_file() and (tmp_path / "circle.html").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["circle.html", "run.npz"]


@pytest.mark.requires("avr-toolchain")
def test_readme_bash_blocks_run(tmp_path):
    blocks = [code for kind, code in BLOCKS if kind == "bash" and SETUP_MARK not in code]
    assert blocks
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    shim = bin_dir / "rrr-pin"
    shim.write_text(f"#!/bin/sh\nexec {sys.executable} -m rrr_pin.cli \"$@\"\n")
    shim.chmod(0o755)
    env = {**os.environ, "PATH": f"{bin_dir}:{os.environ['PATH']}",
           "PYTHONPATH": str(ROOT / "src")}
    for code in blocks:
        done = subprocess.run(["bash", "-euo", "pipefail", "-c", code], cwd=tmp_path, env=env,
                              capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stderr[-2000:]
    assert (tmp_path / "fw" / "build" / "rrr_servo.ino.hex").is_file()
