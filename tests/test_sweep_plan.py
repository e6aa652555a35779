"""The sweep plan is counted, estimated and refused without being built, and expanded lazily
when it runs; the estimate is the documented count x steps x cost."""

import itertools
import math

import pytest

from rrr_pin.cli import main
from rrr_pin.sim.trajectory import circle, line
from rrr_pin.sweep import plan as plan_module
from rrr_pin.sweep.config import SweepConfig, SweepConfigError

MILLION = {"sweep": {"controllers": ["ctc"]},
           "scenario": {"duration": 0.02},
           "grid": {"model_error": [i / 1000 for i in range(1000)],
                    "initial_error": [i / 1e6 for i in range(1000)]}}


@pytest.fixture
def built(monkeypatch):
    """Returns how many rollouts have been built so far (one scenario check each)."""
    calls = []
    original = plan_module.check_scenario

    def counting(field, fields_):
        calls.append(field == "design")
        return original(field, fields_)

    monkeypatch.setattr(plan_module, "check_scenario", counting)
    return lambda: sum(calls)


def test_a_million_rollout_design_is_refused_with_its_estimate_unbuilt(built):
    with pytest.raises(SweepConfigError, match=r"the design has 1000000 rollouts, more than "
                       r"max_rollouts = 100000 \(1000000 rollouts of 20 steps, about .* on "
                       r"one core\); raise"):
        SweepConfig.from_dict(MILLION)
    assert built() == 0


def test_a_million_rollout_plan_allowed_starts_without_expanding(built):
    config = SweepConfig.from_dict(MILLION, max_rollouts=math.inf)
    assert len(config.plan) == 1_000_000 and built() == 0
    first = list(itertools.islice(config.plan, 3))
    assert built() == 3
    assert [r.index for r in first] == [0, 1, 2]
    assert [r.scenario["model_error"] for r in first] == [0.0, 0.001, 0.002]
    assert config.plan[1].key == first[1].key and built() == 3 + 2
    assert config.design_digest() == SweepConfig.from_dict(
        {**MILLION, "sweep": {"controllers": ["ctc"], "chunk": 9}},
        max_rollouts=math.inf).design_digest()  # run options are not the design
    assert built() == 5


def test_the_cli_prints_the_estimate_before_it_starts(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text('[sweep]\ncontrollers = ["ctc", "smc"]\nseeds = 2\n'
                    '[scenario]\nduration = 0.02\n')
    assert main(["sweep", "--config", str(path), "--out", str(tmp_path / "o"),
                 "--workers", "0", "--no-progress", "--no-report"]) == 0
    err = capsys.readouterr().err
    assert "4 rollouts of 20 steps, about " in err
    assert err.index("rollouts of 20 steps") < err.index("4 rollouts run")


def test_the_estimate_is_count_times_steps_times_cost():
    from rrr_pin.sweep.estimate import ROLLOUT_OVERHEAD_S, STEP_COST_S

    grid = {"sweep": {"controllers": ["ctc", "nn"], "seeds": 3},
            "grid": {"duration": [0.5, 1.5], "control_rate": [500.0, 1000.0, 2000.0],
                     "substeps": [1, 4]}}
    estimate = SweepConfig.from_dict(grid).estimate()
    combos = [d * r * s for d in (0.5, 1.5) for r in (500.0, 1000.0, 2000.0) for s in (1, 4)]
    assert estimate.rollouts == 12 * 2 * 3
    assert estimate.steps == pytest.approx(sum(combos) / len(combos), rel=1e-12)
    assert estimate.seconds == pytest.approx(
        sum(2 * 3 * (ROLLOUT_OVERHEAD_S + c * STEP_COST_S) for c in combos), rel=1e-12)
    # no duration given: each trajectory's own, averaged over the grid
    own = {"sweep": {"controllers": ["ctc"]}, "grid": {"trajectory": ["circle", "line"]}}
    steps = (circle().duration + line().duration) / 2 * 1000.0
    assert SweepConfig.from_dict(own).estimate().steps == pytest.approx(steps, rel=1e-12)
    # a random design: the expected steps of independent draws
    rand = {"sweep": {"controllers": ["smc"], "design": "random"},
            "random": {"samples": 7, "duration": {"uniform": [1.0, 3.0]},
                       "control_rate": {"choice": [100.0, 300.0]}}}
    estimate = SweepConfig.from_dict(rand).estimate()
    assert (estimate.rollouts, estimate.steps) == (7, pytest.approx(2.0 * 200.0))


def test_a_normal_draw_beyond_a_bound_is_named_when_it_is_reached():
    raw = {"sweep": {"controllers": ["ctc"], "design": "random"},
           "random": {"samples": 50, "seed": 1, "model_error": {"normal": [0.0, 2.0]}}}
    config = SweepConfig.from_dict(raw)  # the mean is inside (-1, 100]: accepted
    with pytest.raises(SweepConfigError, match=r"\[random\]\.model_error\.normal drew -\d"):
        list(config.plan)
