"""`ServoEmulator`: the rrr_servo protocol in pure Python on a pseudo-terminal, with faults.

For fast tests and demos without a board or simavr: it answers like the firmware
(docs/servo-protocol.md) but moves its outputs at once (no rate limit, no pulses), and it can
misbehave on purpose: stay silent while "booting", drop, duplicate or garble chosen replies,
or vanish (close the pty) when a chosen command arrives. POSIX only (os.openpty).

Example (opens a pseudo-terminal, so it is not a doctest)::

    with ServoEmulator(drop={3}) as board:
        link = ServoLink.open(board.port, boot_wait=0)
"""

from __future__ import annotations

import os
import select
import threading
import tty

from .protocol import COMMANDS, FIRMWARE_NAME, LINE_MAX, PULSE_RANGE_US

VERSION = "1.0.0-emulator"


class ServoEmulator:
    """A fake board on a pty; `port` is the path to open.

    Args:
        boot_lines: ignore this many first lines (a board still in its bootloader).
        drop: sequence numbers whose reply is never sent.
        duplicate: sequence numbers whose reply is sent twice.
        garble: sequence numbers answered with noise instead of the reply.
        vanish_at: close the pty when a command with this sequence number arrives.
        wrong_echo: sequence numbers of T commands whose echoed targets are off by 1 us.
        banner: send the firmware's boot banner first.

    Attributes:
        received: every line received, in order. targets_us, outputs_us: the present state.
    """

    def __init__(self, *, boot_lines: int = 0, drop=(), duplicate=(), garble=(),
                 vanish_at: int | None = None, banner: bool = True, wrong_echo=()):
        self.boot_lines = boot_lines
        self.drop, self.duplicate, self.garble = set(drop), set(duplicate), set(garble)
        self.vanish_at = vanish_at
        self.wrong_echo = set(wrong_echo)
        self.received: list[str] = []
        self.targets_us = [1500, 1500, 1500]
        self.outputs_us = [1500, 1500, 1500]
        self.attached = 0
        self.rates = [667, 667, 667]
        self.watchdog_ms = 1000
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        self.port = os.ttyname(self._slave)
        self._closed = threading.Event()
        self._thread = threading.Thread(target=self._serve, name="servo-emulator", daemon=True)
        if banner:
            self._send(f"# {FIRMWARE_NAME} {VERSION} ready")
        self._thread.start()

    def __enter__(self) -> ServoEmulator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Close the pty (the host then sees the port vanish)."""
        if self._closed.is_set():
            return
        self._closed.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=1.0)  # before closing: its fds must not be reused
        for fd in (self._master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass

    def _send(self, text: str) -> None:
        try:
            os.write(self._master, (text + "\n").encode("ascii"))
        except OSError:
            pass

    def _serve(self) -> None:
        pending = b""
        while not self._closed.is_set():
            try:
                if not select.select([self._master], [], [], 0.05)[0]:
                    continue
                chunk = os.read(self._master, 256)
            except OSError:
                return
            if not chunk:
                return
            pending += chunk
            while b"\n" in pending:
                raw, pending = pending.split(b"\n", 1)
                line = raw.decode("ascii", "replace").rstrip("\r")
                self.received.append(line)
                if self.boot_lines > 0:
                    self.boot_lines -= 1
                    continue
                self._answer(line)

    def _answer(self, line: str) -> None:
        fields = line.split()
        if not fields:
            return
        if len(line) > LINE_MAX:
            return self._send("ERR - TOOLONG lines are at most 47 characters")
        if len(fields) < 2 or not _is_number(fields[1]):
            return self._send("ERR - SYNTAX expected <command> <seq 0..65535> [values]")
        seq = int(fields[1])
        if seq == self.vanish_at:
            return self.close()
        reply = self._execute(fields[0], seq, fields[2:])
        if seq in self.drop:
            return
        if seq in self.garble:
            reply = "\x7fOK\x15 3 ~~"
        self._send(reply)
        if seq in self.duplicate:
            self._send(reply)

    def _execute(self, letter: str, seq: int, args: list[str]) -> str:
        if letter not in COMMANDS:
            return f"ERR {seq} UNKNOWN commands are H T R W Q S D"
        if len(args) != COMMANDS[letter]:
            return f"ERR {seq} SYNTAX expected {COMMANDS[letter]} values, got {len(args)}"
        if not all(_is_number(arg) for arg in args):
            return f"ERR {seq} SYNTAX values are integers 0..65535"
        values = [int(arg) for arg in args]
        low, high = {"T": PULSE_RANGE_US, "R": (1, 65535), "W": (0, 60000)}.get(letter, (0, 0))
        for index, value in enumerate(values, 1):
            if not low <= value <= high:
                return f"ERR {seq} RANGE value {index} is {value}, allowed {low}..{high}"
        ok = f"OK {seq} {letter}"
        if letter == "H":
            return f"{ok} {FIRMWARE_NAME} {VERSION} 3 {PULSE_RANGE_US[0]} {PULSE_RANGE_US[1]} 20000"
        if letter == "T":
            self.targets_us = values
            self.outputs_us = list(values)
            self.attached = 7
            echoed = [v + 1 for v in values] if seq in self.wrong_echo else values
            return f"{ok} {_join(echoed)} {_join(self.outputs_us)}"
        if letter == "R":
            self.rates = values
            return f"{ok} {_join(values)}"
        if letter == "W":
            self.watchdog_ms = values[0]
            return f"{ok} {values[0]}"
        if letter == "Q":
            return f"{ok} {_join(self.targets_us)} {_join(self.outputs_us)} {self.attached} 0"
        if letter == "S":
            self.targets_us = list(self.outputs_us)
            return f"{ok} {_join(self.outputs_us)}"
        self.attached = 0  # D
        return ok


def _join(values) -> str:
    return " ".join(str(v) for v in values)


def _is_number(field: str) -> bool:
    """True for what the firmware reads as a number: ASCII digits, 0..65535."""
    return field.isascii() and field.isdigit() and int(field) <= 65535
