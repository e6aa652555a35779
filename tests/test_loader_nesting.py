"""Files nested 50 000 levels deep are refused by name, not with a RecursionError."""

import pytest

from rrr_pin.cli import main

DEEP = 50_000


@pytest.mark.parametrize("flag, name, text", [
    ("--params", "p.json", "[" * DEEP + "]" * DEEP),
    ("--params", "p.toml", "a = " + "[" * DEEP + "]" * DEEP + "\n"),
    ("--calibration", "c.toml", "servo = " + "[" * DEEP + "]" * DEEP + "\n"),
])
def test_deep_nesting_in_simulate_and_servo_files_is_refused(tmp_path, capsys, flag, name,
                                                             text):
    path = tmp_path / name
    path.write_text(text)
    command = (["simulate", "--out", str(tmp_path / "o")] if flag == "--params"
               else ["servo", "--dry-run", "--log", str(tmp_path / "l.csv")])
    assert main([*command, flag, str(path)]) == 2
    err = capsys.readouterr().err
    assert "nested at most a few hundred levels deep" in err and "Traceback" not in err


def test_deep_nesting_in_a_sweep_config_is_refused(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text("[sweep]\ncontrollers = " + "[" * DEEP + "]" * DEEP + "\n")
    assert main(["sweep", "--config", str(path), "--out", str(tmp_path / "o")]) == 2
    assert "nested too deeply" in capsys.readouterr().err
