import json

import numpy as np

from rrr_pin.cli import main
from rrr_pin.study import PAPER_FIGURES, _claims, scenarios


def test_study_covers_the_papers_cases_and_the_extensions():
    cases = scenarios()
    assert set(cases) == {"nominal", "gaussian", "model_error_+20", "model_error_-20",
                          "initial_error"}
    for name, runs in cases.items():
        assert [r.controller for r in runs] == ["ctc", "smc", "nn"]
        nn = runs[2]
        assert nn.gains["kp0"] == (500.0 if name == "gaussian" else 800.0)
    assert cases["model_error_+20"][0].model_error == 0.2


def test_reproduce_on_a_short_horizon_writes_every_figure_and_the_table(tmp_path, capsys):
    out = tmp_path / "study"
    assert main(["reproduce", "--out", str(out), "--duration", "0.02"]) == 0
    printed = capsys.readouterr().out
    assert "[15/15]" in printed
    table = json.loads((out / "metrics.json").read_text())
    assert set(table) == set(scenarios())
    for rows in table.values():
        assert set(rows) == {"ctc", "smc", "nn"}
        for m in rows.values():
            for key in ("rms_joint_error_rad", "max_abs_torque_Nm", "step_time_median_us",
                        "average_percentage_error"):
                assert np.all(np.isfinite(m[key]))
    figures = sorted(p.name for p in out.glob("*.png"))
    assert len(figures) == 20
    for (scenario, quantity) in PAPER_FIGURES:
        assert (out / f"{scenario}_{quantity}.png").stat().st_size > 10_000
    report = (out / "REPORT.md").read_text()
    assert report.count("| gaussian |") == 3 and "paper figure 11" in report
    for claim in ("1. *The proposed (NN) controller has the smallest tracking error*",
                  "2. *Quicker convergence", "3. *Lower peak torques", "4. *NN average"):
        assert claim in report


def _row(rms, converge, peak, percent):
    return {"rms_joint_error_rad": rms, "convergence_time_s": converge,
            "max_abs_torque_first_500ms_Nm": peak, "average_percentage_error": [percent] * 3}


def test_claims_follow_the_numbers():
    table = {
        "gaussian": {"ctc": _row(3.0, 0.3, 1.0, 0.1), "smc": _row(1.0, 0.2, 2.0, 0.1),
                     "nn": _row(2.0, 0.1, 0.5, 2.0)},
        "initial_error": {"ctc": _row(2.0, 0.3, 1.0, 0.1), "smc": _row(2.01, 0.2, 2.0, 0.1),
                          "nn": _row(1.0, 0.1, 0.5, 0.5)},
    }
    lines = _claims(table)
    assert "**partly**" in lines[0] and "gaussian: SMC < NN < CTC" in lines[0]
    assert "initial_error: NN < CTC = SMC" in lines[0]  # within 1 %
    assert "**supported**" in lines[1] and "**supported**" in lines[2]
    assert "**partly**" in lines[3]  # 2 % in the gaussian case
    table["gaussian"]["nn"]["max_abs_torque_first_500ms_Nm"] = 3.0
    assert "**contradicted**" in _claims(table)[2]
