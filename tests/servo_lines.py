"""One table of hand-written lines and the firmware's answer to each, run against both the
real firmware in simavr (tests/test_servo_firmware.py) and `ServoEmulator`
(tests/test_servo_driver.py), so that the emulator stays exactly as strict as the firmware.

Each row: (what it tries, the bytes sent before the newline, the expected answer without its
check field, or None for no answer). `framed(payload)` appends the right check field.
"""

from rrr_pin.servo.protocol import frame


def framed(payload: str | bytes) -> bytes:
    """`payload` with its correct check field (bytes, no newline)."""
    from rrr_pin.servo.protocol import line_check

    data = payload.encode("latin-1") if isinstance(payload, str) else payload
    return data + b" *" + line_check(data).encode()


def _wrong_check(payload: str) -> bytes:
    right = frame(payload)[-4:]
    wrong = f"{(int(right, 16) + 1) % 65536:04X}"
    return f"{payload} *{wrong}".encode()


def _lower_check() -> bytes:
    """A valid line whose check has hex letters, with them in lower case."""
    line = next(framed(f"W 105 {v}") for v in range(500, 600)
                if any(c in "ABCDEF" for c in frame(f"W 105 {v}")[-4:]))
    return line[:-4] + line[-4:].lower()


LINES = [
    ("a valid watchdog", framed("W 101 500"), "OK 101 W 500"),
    ("a valid rate", framed("R 102 1 65535 667"), "OK 102 R 1 65535 667"),
    ("no check field", b"W 103 500", "ERR - CHECK line check missing or wrong"),
    ("a wrong check", _wrong_check("W 104 500"), "ERR - CHECK line check missing or wrong"),
    ("a lower-case check", _lower_check(), "ERR - CHECK line check missing or wrong"),
    ("no space before the check", framed("W 106 500").replace(b" *", b"*"),
     "ERR - CHECK line check missing or wrong"),
    ("a check with three digits", framed("W 107 500")[:-1],
     "ERR - CHECK line check missing or wrong"),
    ("a check of another line", b"W 108 501 *" + framed("W 108 500")[-4:],
     "ERR - CHECK line check missing or wrong"),
    ("six digits with leading zeros", framed("T 109 001500 1500 1500"),
     "ERR 109 SYNTAX value 1 is not an integer 0..65535"),
    ("five digits with leading zeros", framed("W 110 00500"), "OK 110 W 500"),
    ("a tab after the letter", framed("T\t111 1500 1500 1500"),
     "ERR 1500 UNKNOWN commands are H T R W Q S D"),
    ("a tab after the sequence number", framed("W 111\t500"),
     "ERR - SYNTAX expected <command> <seq 0..65535> [values]"),
    ("a tab between values", framed("T 112 1500\t1500 1500"),
     "ERR 112 SYNTAX expected 3 values, got 2"),
    ("a plus sign", framed("W 113 +500"), "ERR 113 SYNTAX value 1 is not an integer 0..65535"),
    ("a non-ASCII byte", framed(b"W 114 5\xb500"),
     "ERR 114 SYNTAX value 1 is not an integer 0..65535"),
    ("letters for digits", framed("T 115 15OO 1500 1500"),
     "ERR 115 SYNTAX value 1 is not an integer 0..65535"),
    ("a watchdog out of range", framed("W 116 60001"),
     "ERR 116 RANGE value 1 is 60001, allowed 0..60000"),
    ("a pulse below the range", framed("T 117 499 1500 1500"),
     "ERR 117 RANGE value 1 is 499, allowed 500..2500"),
    ("a zero rate", framed("R 118 667 0 667"), "ERR 118 RANGE value 2 is 0, allowed 1..65535"),
    ("too few values", framed("T 119 1 2"), "ERR 119 SYNTAX expected 3 values, got 2"),
    ("four values for R", framed("R 120 1 2 3 4"), "ERR 120 SYNTAX expected 3 values, got 4"),
    ("seven fields", framed("T 121 1 2 3 4 5"), "ERR 121 SYNTAX too many values"),
    ("values for H", framed("H 122 1"), "ERR 122 SYNTAX H takes no values"),
    ("values for S", framed("S 123 1"), "ERR 123 SYNTAX S takes no values"),
    ("an unknown letter", framed("Z 124"), "ERR 124 UNKNOWN commands are H T R W Q S D"),
    ("a lower-case letter", framed("w 125 500"), "ERR 125 UNKNOWN commands are H T R W Q S D"),
    ("two letters", framed("WW 126 500"), "ERR 126 UNKNOWN commands are H T R W Q S D"),
    ("no sequence number", framed("Q"),
     "ERR - SYNTAX expected <command> <seq 0..65535> [values]"),
    ("a sequence number above 65535", framed("W 65536 500"),
     "ERR - SYNTAX expected <command> <seq 0..65535> [values]"),
    ("a CR inside the line", framed("W 127 500").replace(b"12", b"1\r2"), "OK 127 W 500"),
    ("extra spaces", framed("W  128   500"), "OK 128 W 500"),
    ("48 characters", framed("W 129 " + "1" * 36), "ERR - TOOLONG lines are at most 47 characters"),
    ("47 characters", framed("W 130" + " " * 35 + "5"), "OK 130 W 5"),
    ("a blank line", b"", None),
    ("spaces only", b"     ", None),
    ("a NUL cuts the line", framed(b"W 131 500\x00junk"), "OK 131 W 500"),
]
"""(what, bytes sent, expected answer without check field or None)."""


def answers(port) -> list[tuple[str, str | None]]:
    """Send every line of `LINES` on the pyserial `port`; return (what, answer) pairs, the
    answer without its check field (None when nothing came)."""
    from rrr_pin.servo.protocol import unframe

    got = []
    for what, sent, expected in LINES:
        port.reset_input_buffer()
        port.write(sent + b"\n")
        port.timeout = 0.4 if expected is None else 3.0
        data = port.readline()
        if not data:
            got.append((what, None))
            continue
        payload = unframe(data.rstrip(b"\n"))
        got.append((what, f"bad check field: {data!r}" if payload is None
                    else payload.decode("ascii")))
    return got


EXPECTED = [(what, expected) for what, _, expected in LINES]
