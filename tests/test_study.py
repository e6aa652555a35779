import json

from rrr_pin.cli import main
from rrr_pin.sim import SimulationError
from rrr_pin.study import paper as study
from rrr_pin.study.paper import PAPER_FIGURES, claims, finite_metrics, scenarios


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
            # per-step timings (median below p99), not one whole-loop average
            assert m["step_time_median_us"] < m["step_time_p99_us"]
    assert finite_metrics(table)
    figures = sorted(p.name for p in out.glob("*.png"))
    assert len(figures) == 20
    for (scenario, quantity) in PAPER_FIGURES:
        assert (out / f"{scenario}_{quantity}.png").stat().st_size > 10_000
    report = (out / "REPORT.md").read_text()
    assert report.count("| gaussian |") == 3 and "paper figure 11" in report
    assert "controller step median / p99 [us]" in report
    assert "Plant and model are the paper profile" not in report
    assert "masses and inertias are 20 % above or below the model's" in report
    for claim in ("1. *The proposed (NN) controller has the smallest tracking error*",
                  "2. *Quicker convergence", "3. *Lower peak torques", "4. *NN average"):
        assert claim in report


def _row(rms, converge, peak, percent, of_range=0.05):
    return {"rms_joint_error_rad": rms, "convergence_time_s": converge,
            "max_abs_torque_first_500ms_Nm": peak, "average_percentage_error": [percent] * 3,
            "average_percentage_error_of_range": [of_range, 2 * of_range, None]}


def test_claims_follow_the_numbers():
    table = {
        "gaussian": {"ctc": _row(3.0, 0.3, 1.0, 0.1), "smc": _row(1.0, 0.2, 2.0, 0.1),
                     "nn": _row(2.0, 0.1, 0.5, 2.0)},
        "initial_error": {"ctc": _row(2.0, 0.3, 1.0, 0.1), "smc": _row(2.01, 0.2, 2.0, 0.1),
                          "nn": _row(1.0, 0.1, 0.5, 0.5)},
    }
    lines = claims(table)
    assert "**partly**" in lines[0] and "gaussian: SMC < NN < CTC" in lines[0]
    assert "initial_error: NN < CTC = SMC" in lines[0]  # within 1 %
    assert "**supported**" in lines[1] and "**supported**" in lines[2]
    assert "**partly**" in lines[3]  # 2 % in the gaussian case
    # claim 4 says which definition its verdict uses, and gives the other one too
    assert "with the error taken as 100 mean|e_i| / mean|q_d,i|" in lines[3]
    assert "100 mean|e_i| / (max q_d,i - min q_d,i): gaussian 0.1 %" in lines[3]
    table["gaussian"]["nn"]["max_abs_torque_first_500ms_Nm"] = 3.0
    assert "**contradicted**" in claims(table)[2]


def test_finite_metrics_sees_null_and_failed_runs():
    good = {"a": 1.0, "b": [1.0, 2.0, 3.0], "controller": "nn"}
    assert finite_metrics({"s": {"nn": good}})
    assert not finite_metrics({"s": {"nn": {**good, "b": [1.0, None, 3.0]}}})
    assert not finite_metrics({"s": {"nn": {**good, "a": float("nan")}}})
    assert not finite_metrics({"s": {"nn": {"controller": "nn", "error": "boom"}}})


def test_one_failing_run_is_reported_in_its_row_not_fatal(tmp_path, monkeypatch):
    real_run, real_scenarios = study.run, study.scenarios

    def run(scenario):
        if (scenario.name, scenario.controller) == ("gaussian", "smc"):
            raise SimulationError("the state diverged (non-finite)", 0.0123, "diverged")
        return real_run(scenario)

    monkeypatch.setattr(study, "run", run)
    monkeypatch.setattr(study, "scenarios", lambda duration: {
        k: v for k, v in real_scenarios(duration).items() if k in ("gaussian", "initial_error")})
    logged = []
    table = study.reproduce(tmp_path, duration=0.02, log=logged.append)
    assert table["gaussian"]["smc"] == {"controller": "smc", "scenario": "gaussian",
                                        "error": "the state diverged (non-finite) at "
                                                 "t = 0.0123 s"}
    assert "rms_joint_error_rad" in table["gaussian"]["nn"]  # the others ran
    assert any("failed: the state diverged" in line for line in logged)
    report = (tmp_path / "REPORT.md").read_text()
    assert "| gaussian | SMC | failed: the state diverged (non-finite) at t = 0.0123 s |" in report
    assert "Runs that failed are left out of these checks: gaussian/smc." in report
    assert not finite_metrics(table)
    json.loads((tmp_path / "metrics.json").read_text())


def test_plots_keep_the_chosen_matplotlib_backend(paper_robot):
    import matplotlib
    import matplotlib.pyplot as plt

    from rrr_pin.study import plots

    previous = matplotlib.get_backend()
    try:
        plt.switch_backend("svg")  # a user's (or MPLBACKEND's) choice, not Agg
        plt.close(plots.plot_mechanism(paper_robot, paper_robot.params.nominal_pose))
        assert matplotlib.get_backend() == "svg"
    finally:
        plt.switch_backend(previous)
