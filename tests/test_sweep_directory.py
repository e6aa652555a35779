"""The sweep output directory under hostile conditions: a second run into it, a holder killed
with SIGKILL, damaged journal parts and manifest on --resume, temporaries left by a kill."""

import os
import signal
import socket
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest

from rrr_pin.cli import main
from rrr_pin.errors import RrrPinError
from rrr_pin.sweep.config import SweepConfig
from rrr_pin.sweep.run import ROWS_DIR, SweepError, load_results, read_rows, run_sweep

SMALL = {"sweep": {"name": "directory", "controllers": ["ctc", "smc"], "seeds": 3,
                   "chunk": 1, "flush_rows": 1},
         "scenario": {"duration": 0.02}}
"""Six rollouts, one part file each."""


def _holder_config(path):
    """A serial sweep of a few seconds: 400 rollouts of 5 s simulated at 1 kHz."""
    path.write_text('[sweep]\nname = "held"\ncontrollers = ["ctc"]\nseeds = 400\n'
                    'chunk = 1\nflush_rows = 1\n[scenario]\nduration = 5.0\n')
    return path


def _wait_for(path, proc, seconds=60.0):
    deadline = time.monotonic() + seconds
    while not path.exists():
        assert proc.poll() is None, proc.stderr.read().decode()
        assert time.monotonic() < deadline, f"{path} did not appear in {seconds} s"
        time.sleep(0.01)


def test_a_second_run_refuses_while_the_first_holds_the_directory(tmp_path, capsys):
    config_path = _holder_config(tmp_path / "held.toml")
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "rrr_pin.cli", "sweep", "--config", str(config_path),
         "--out", str(out), "--workers", "0", "--no-report", "--no-progress"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    try:
        _wait_for(out / ROWS_DIR, proc)
        _wait_for(out / "sweep.json", proc)
        config = SweepConfig.load(config_path)
        with pytest.raises(RrrPinError, match=rf"in use by pid {proc.pid} on "
                                              rf"{socket.gethostname()}") as refused:
            run_sweep(config, out, workers=0, resume=True, progress=False)
        assert type(refused.value).__name__ == "SweepLocked"
        assert isinstance(refused.value, SweepError) and refused.value.pid == proc.pid
        assert main(["sweep", "--config", str(config_path), "--out", str(out), "--resume",
                     "--workers", "0", "--no-report", "--no-progress"]) == 2
        assert f"in use by pid {proc.pid}" in capsys.readouterr().err
        assert proc.poll() is None, "the holder ended before the refusals were checked"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # no chance to release anything by itself
        proc.wait(timeout=30)
        proc.stderr.close()
    outcome = run_sweep(config, out, workers=0, resume=True, progress=False)
    assert outcome.total == 400 and outcome.ran + outcome.skipped == 400


def _interrupted_sweep(out):
    """A finished six-part sweep whose results file is gone, as if killed before compaction."""
    config = SweepConfig.from_dict(SMALL)
    run_sweep(config, out, workers=0, progress=False)
    (out / "results.parquet").unlink()
    return config, sorted((out / ROWS_DIR).glob("part-*.parquet"))


@pytest.mark.parametrize("damage", ["truncated", "garbage"])
def test_resume_quarantines_a_damaged_part_and_reruns_its_rows(tmp_path, damage):
    out = tmp_path / "out"
    config, parts = _interrupted_sweep(out)
    victim = parts[2]
    data = victim.read_bytes()
    victim.write_bytes(data[: len(data) // 2] if damage == "truncated"
                       else b"\x00garbage\xff" * 50)
    with pytest.warns(RuntimeWarning, match=rf"{victim.name}.*moved to .*quarantine"):
        outcome = run_sweep(config, out, workers=0, resume=True, progress=False)
    assert (outcome.ran, outcome.skipped, outcome.total) == (1, 5, 6)
    assert sorted(load_results(out).column("key").to_pylist()) == sorted(
        r.key for r in config.plan)
    assert (out / "quarantine" / victim.name).read_bytes() != data
    assert not victim.exists()


@pytest.mark.parametrize("damage", [b"", b'{"name": "dir', b"\xff\xfe not json"])
def test_resume_quarantines_a_damaged_manifest_and_keeps_the_rows(tmp_path, damage):
    out = tmp_path / "out"
    config, _ = _interrupted_sweep(out)
    (out / "sweep.json").write_bytes(damage)
    with pytest.warns(RuntimeWarning, match=r"sweep.json.*moved to .*quarantine"):
        outcome = run_sweep(config, out, workers=0, resume=True, progress=False)
    assert (outcome.ran, outcome.skipped, outcome.total) == (0, 6, 6)
    assert (out / "quarantine" / "sweep.json").read_bytes() == damage
    assert (out / "sweep.json").read_text().startswith("{")


def test_a_readable_manifest_of_another_sweep_still_refuses(tmp_path):
    out = tmp_path / "out"
    _interrupted_sweep(out)
    other = SweepConfig.from_dict({**SMALL, "scenario": {"duration": 0.03}})
    with pytest.raises(SweepError, match=r"holds another sweep \('directory', 6 rollouts\)"):
        run_sweep(other, out, workers=0, resume=True, progress=False)
    assert not (out / "quarantine").exists()


def test_rows_of_another_sweep_refuse_even_without_a_manifest(tmp_path):
    out = tmp_path / "out"
    _interrupted_sweep(out)
    (out / "sweep.json").write_text("not json")
    other = SweepConfig.from_dict({**SMALL, "scenario": {"duration": 0.03}})
    with pytest.warns(RuntimeWarning, match="sweep.json"), pytest.raises(
            SweepError, match=r"6 rows of another sweep"):
        run_sweep(other, out, workers=0, resume=True, progress=False)


def test_resume_removes_the_temporaries_a_killed_write_left(tmp_path):
    out = tmp_path / "out"
    config, parts = _interrupted_sweep(out)
    planted = [out / ".sweep.json.k2j4x8.tmp", out / ".results.parquet.a81kq0.tmp",
               out / ROWS_DIR / f".{parts[0].name}.zz91ab.tmp"]
    for path in planted:
        path.write_bytes(b"half a file")
    keep = out / "notes.tmp"  # not a name write_atomic makes
    keep.write_text("mine")
    run_sweep(config, out, workers=0, resume=True, progress=False)
    assert [p for p in planted if p.exists()] == []
    assert keep.read_text() == "mine"
    assert len(read_rows(out)) == 6 + 6  # the six parts and the new results file
    assert pq.read_table(out / "results.parquet").num_rows == 6
