"""A SIGKILL in the middle of `rrr-pin servo --log` loses no acknowledged sample: the CSV holds
a complete row for every acknowledgement the board sent, except at most the one in flight."""

import csv
import os
import signal
import subprocess
import sys
import time

from rrr_pin.servo.emulator import ServoEmulator
from rrr_pin.servo.mirror import LOG_COLUMNS

KILL_AFTER = 60
"""Streamed samples acknowledged by the board before the host is killed."""


def _streamed(board) -> list[list[int]]:
    """The targets of every T command the board answered, the move to the start excluded."""
    targets = [line.split()[2:5] for line in board.received if line.startswith("T ")]
    return [[int(v) for v in t] for t in targets[1:]]


def test_sigkill_mid_run_leaves_a_row_for_every_acknowledged_sample(tmp_path):
    log_path = tmp_path / "log.csv"
    with ServoEmulator() as board:
        proc = subprocess.Popen(
            [sys.executable, "-m", "rrr_pin.cli", "servo", "--port", board.port,
             "--log", str(log_path), "--boot-wait", "0", "--settle", "0"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
        try:
            deadline = time.monotonic() + 60
            while len(_streamed(board)) < KILL_AFTER:
                assert proc.poll() is None, proc.stderr.read().decode()
                assert time.monotonic() < deadline, "fewer than 60 samples in 60 s"
                time.sleep(0.001)
        finally:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
            proc.stderr.close()
        time.sleep(0.2)  # the board answers what was already on the wire
        acked = _streamed(board)
    with open(log_path, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == LOG_COLUMNS
    rows = rows[1:]
    assert len(acked) - 1 <= len(rows) <= len(acked), (len(rows), len(acked))
    assert len(rows) >= KILL_AFTER - 1
    ack_columns = [LOG_COLUMNS.index(f"pulse_ack_us_{i}") for i in (1, 2, 3)]
    for k, row in enumerate(rows):
        assert len(row) == len(LOG_COLUMNS) and all(row), f"row {k} is incomplete: {row}"
        assert int(row[0]) == k
        assert [int(row[c]) for c in ack_columns] == acked[k]
