"""`ServoLink`: the host side of the rrr_servo serial link (pyserial).

One command in flight: every command waits for its own reply (matched by sequence number)
before the next is sent, so the UNO's 64-byte receive buffer never overflows. Replies to
earlier commands (duplicates, late replies) are recognised and skipped; anything else, a
timeout or a vanished port raises a `ServoError` that names the last acknowledged command.

Example (needs a board on the port, so it is not a doctest)::

    from rrr_pin.servo.link import ServoLink
    with ServoLink.open("/dev/ttyACM0") as link:
        link.set_rate((667, 667, 667))
        link.send_pulses((1500, 1500, 1500))
"""

from __future__ import annotations

import math
import numbers
import time
from collections import deque
from dataclasses import dataclass

from ..errors import InvalidInput, InvalidType, as_scalar
from .protocol import (
    BAUD_RATE,
    SEQ_MODULUS,
    ErrorReply,
    Notice,
    Reply,
    ServoDisconnected,
    ServoError,
    ServoProtocolError,
    ServoRefused,
    ServoTimeout,
    format_command,
    parse_line,
)

try:
    import termios

    _PORT_ERRORS: tuple[type[BaseException], ...] = (OSError, termios.error)
except ImportError:  # not POSIX
    _PORT_ERRORS = (OSError,)

BOOT_WAIT = 2.0
"""Wait after opening a port [s]: opening resets a real UNO, whose bootloader needs ~1.6 s."""


@dataclass(frozen=True)
class BoardState:
    """The board's answer to Q: targets and present outputs [us], attached channels, watchdog."""

    targets_us: tuple[int, int, int]
    outputs_us: tuple[int, int, int]
    attached_mask: int
    watchdog_tripped: bool

    @property
    def settled(self) -> bool:
        """True when every output has reached its target."""
        return self.targets_us == self.outputs_us


class ServoLink:
    """A handshaken connection to the rrr_servo firmware.

    Args:
        port: an open pyserial `Serial` (or anything with write, readline, timeout,
            reset_input_buffer, close).
        name: the port's name, for messages.
        timeout: how long to wait for each reply [s].

    Attributes:
        firmware: the H reply's text, e.g. "rrr_servo 1.0.0".
        last_ack: the `Reply` to the last acknowledged command (None before any).
        notices: the ``#`` lines received so far (boot banner, watchdog reports).
        skipped: number of stale replies (duplicates or late) recognised and skipped.
    """

    def __init__(self, port, name: str = "port", timeout: float = 0.5):
        timeout = as_scalar("timeout", timeout, above=0.0, unit="s")
        self.port, self.name, self.timeout = port, name, timeout
        self.firmware = None
        self.last_ack: Reply | None = None
        self.notices: list[str] = []
        self.skipped = 0
        self._seq = 0
        self._recent = deque(maxlen=32)  # sequence numbers already answered or given up

    @classmethod
    def open(cls, port_name: str, *, timeout: float = 0.5, boot_wait: float = BOOT_WAIT,
             attempts: int = 5) -> ServoLink:
        """Open `port_name` at 115200 baud, wait `boot_wait` [s] and shake hands.

        Raises:
            ServoDisconnected: the port cannot be opened.
            ServoTimeout: no hello reply after `attempts` tries.
        """
        import serial

        try:
            port = serial.Serial(port_name, BAUD_RATE, timeout=timeout, write_timeout=timeout)
        except (serial.SerialException, OSError) as exc:
            raise ServoDisconnected(port_name, f"cannot open it: {exc}") from None
        link = cls(port, port_name, timeout)
        try:
            time.sleep(boot_wait)
            link.handshake(attempts)
        except BaseException:
            port.close()
            raise
        return link

    # context manager: any exception (Ctrl-C included) stops the servos where they are
    def __enter__(self) -> ServoLink:
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is not None:
            self.safe_stop()
        self.close()

    def close(self) -> None:
        """Close the port (the board's watchdog then holds the servos)."""
        try:
            self.port.close()
        except OSError:
            pass

    # commands --------------------------------------------------------------------------
    def handshake(self, attempts: int = 5) -> str:
        """Discard what the board sent so far, send H until it answers; return its firmware."""
        for _ in range(attempts):
            self._drain()
            try:
                reply = self.command("H")
            except (ServoTimeout, ServoProtocolError):
                continue  # still booting, or noise from the reset: flush and ask again
            self.firmware = reply.text
            return self.firmware
        raise ServoTimeout("H", self.timeout * attempts, self.last_ack,
                           f" ({attempts} attempts): is the rrr_servo firmware on "
                           f"{self.name}, at {BAUD_RATE} baud?")

    def send_pulses(self, pulses_us) -> Reply:
        """Set the three targets [us]; return the ack (targets echoed, then present outputs)."""
        pulses = _integers("pulses_us", pulses_us)

        def wrong_echo(reply):
            if reply.values[:3] != pulses:
                return f"the board echoed other targets than {pulses}"
            return None

        return self.command("T", pulses, check=wrong_echo)

    def set_rate(self, rates_us_per_s) -> Reply:
        """Set the rate limits [us/s] of the three outputs."""
        return self.command("R", _integers("rates_us_per_s", rates_us_per_s))

    def set_watchdog(self, milliseconds: int) -> Reply:
        """Hold the servos if no valid command comes for `milliseconds` [ms] (0: never)."""
        return self.command("W", _integers("milliseconds", [milliseconds]))

    def query(self) -> BoardState:
        """Return the board's targets, outputs, attached channels and watchdog state."""
        values = self.command("Q").values
        return BoardState(values[0:3], values[3:6], values[6], bool(values[7]))

    def stop(self) -> tuple[int, int, int]:
        """Hold every servo at its present output; return those outputs [us]."""
        return self.command("S").values

    def detach(self) -> None:
        """Stop the pulses (servos go limp)."""
        self.command("D")

    def wait_settled(self, timeout: float, poll: float = 0.05) -> BoardState:
        """Query until every output reached its target; raise ServoTimeout after `timeout` [s]."""
        deadline = time.monotonic() + timeout
        while True:
            state = self.query()
            if state.settled:
                return state
            if time.monotonic() > deadline:
                raise ServoTimeout("Q", timeout, self.last_ack,
                                   f" for the outputs {state.outputs_us} to reach the targets "
                                   f"{state.targets_us}")
            time.sleep(poll)

    def safe_stop(self) -> None:
        """Best effort: hold the servos where they are; never raises a ServoError."""
        try:
            self.stop()
        except ServoError:
            pass

    # the exchange ------------------------------------------------------------------------
    def command(self, letter: str, values=(), check=None) -> Reply:
        """Send one command and return its `Reply`; see the module docstring for errors.

        `check(reply)` may return a reason to refuse the reply (a ServoProtocolError); a
        refused reply never becomes `last_ack`.
        """
        self._seq = (self._seq + 1) % SEQ_MODULUS
        seq = self._seq
        line = format_command(letter, seq, values)
        self._io(self.port.write, (line + "\n").encode("ascii"))
        deadline = time.monotonic() + self.timeout
        try:
            while True:
                received = self._read_line(line, deadline)
                try:
                    message = parse_line(received)
                except ServoProtocolError as exc:
                    raise ServoProtocolError(exc.line, f"answer to {line!r} is garbage",
                                             self.last_ack) from None
                if isinstance(message, Notice):
                    self.notices.append(message.text)
                    continue
                if message.seq != seq:
                    if message.seq in self._recent:
                        self.skipped += 1
                        continue
                    raise ServoProtocolError(received, f"answers sequence number {message.seq}"
                                             f", but {line!r} is in flight", self.last_ack)
                if isinstance(message, ErrorReply):
                    raise ServoRefused(line, message.code, message.text, self.last_ack)
                if message.command != letter:
                    raise ServoProtocolError(received, f"answers {message.command}, not "
                                             f"{letter}", self.last_ack)
                reason = None if check is None else check(message)
                if reason is not None:
                    raise ServoProtocolError(received, reason, self.last_ack)
                self.last_ack = message
                return message
        finally:
            self._recent.append(seq)  # whatever happened, a later reply to it is stale

    def _drain(self, quiet: float = 0.05, limit: float = 1.0) -> None:
        """Discard input until the line has been quiet for `quiet` [s] (at most `limit` [s]).

        A plain flush could cut a line in transit (the boot banner, a late reply) and leave
        its tail to be read as garbage.
        """
        self._io(self.port.reset_input_buffer)
        self._io(setattr, self.port, "timeout", quiet)
        end = time.monotonic() + limit
        while self._io(self.port.read, 4096) and time.monotonic() < end:
            pass

    def _read_line(self, sent: str, deadline: float) -> str:
        data = b""
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise ServoTimeout(sent, self.timeout, self.last_ack,
                                   f" (partial line {data!r})" if data else "")
            self._io(setattr, self.port, "timeout", remaining)  # pyserial reconfigures here
            data += self._io(self.port.readline)
            if data.endswith(b"\n"):
                try:
                    return data.decode("ascii").rstrip("\r\n")
                except UnicodeDecodeError:
                    raise ServoProtocolError(data, f"answer to {sent!r} is not ASCII",
                                             self.last_ack) from None

    def _io(self, function, *args):
        try:
            return function(*args)
        except _PORT_ERRORS as exc:  # pyserial's SerialException is an OSError
            raise ServoDisconnected(self.name, f"lost ({type(exc).__name__}: {exc})",
                                    self.last_ack) from None


def _integers(name: str, values) -> tuple[int, ...]:
    """Return `values` as ints; refuse fractions rather than truncate them."""
    try:
        values = tuple(values)
    except TypeError:
        raise InvalidType(name, values, "a sequence of whole numbers") from None
    if not all(isinstance(v, numbers.Integral) or (isinstance(v, numbers.Real)
                                                   and math.isfinite(v) and v == int(v))
               for v in values):
        raise InvalidInput(name, values, "whole numbers (the protocol has no fractions)")
    return tuple(int(v) for v in values)
