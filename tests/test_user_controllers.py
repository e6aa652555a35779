"""A user's own controller runs its own law: a subclass, a `Controller` of their own, a duck.

The example of docs/controllers.md ("Writing your own controller") is executed here, and its
classes are checked against torques computed by hand at recorded states.
"""

import re
from pathlib import Path

import numpy as np
import pytest

from rrr_pin.control import ComputedTorque, NeuralGainTuning, NotAController
from rrr_pin.sim import CompiledLoopUnavailable, simulate, trajectory

DOC = Path(__file__).resolve().parents[1] / "docs" / "controllers.md"


@pytest.fixture(scope="module")
def example():
    """The namespace left by the docs example (it simulates each controller once)."""
    section = DOC.read_text().split("## Writing your own controller", 1)[1]
    (code,) = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    namespace = {}
    exec(compile(code, str(DOC), "exec"), namespace)
    return namespace


def _states(result, count=10):
    return np.linspace(1, len(result.time) - 1, count).astype(int)


@pytest.mark.parametrize("compiled", [None, False])
def test_a_subclass_overriding_command_runs_its_own_law(example, compiled):
    robot = example["robot"]
    result = simulate(robot, example["ZeroAcceleration"](robot), trajectory.circle(),
                      duration=0.2, initial_error=0.01, compiled=compiled)
    assert not result.info["compiled_loop"]
    for k in _states(result):  # tau = M_hat 0 + h_hat, h_hat from the readable reference path
        _, h_hat, _ = robot.terms(result.q_a[k], result.dq_a[k], result.pose[k], reference=True)
        assert np.abs(result.tau[k] - h_hat).max() <= 1e-10 * np.abs(h_hat).max()
    assert np.abs(result.dq_a).max() > 0.01  # and that is not the CTC's tracking torque


@pytest.mark.parametrize("compiled", [None, False])
def test_overriding_compute_gives_exactly_those_torques(paper_robot, compiled):
    class ZeroTorque(ComputedTorque):
        def compute(self, q_active, dq_active, q_d, dq_d, ddq_d):
            return np.zeros(3)

    result = simulate(paper_robot, ZeroTorque(paper_robot), trajectory.circle(), duration=0.1,
                      compiled=compiled)
    assert np.array_equal(result.tau, np.zeros_like(result.tau))


@pytest.mark.parametrize("name", ["JointPD", "DuckPD"])
@pytest.mark.parametrize("compiled", [None, False])
def test_user_pd_laws_give_the_hand_computed_torques(example, name, compiled):
    robot = example["robot"]
    controller = example[name](robot) if name == "JointPD" else example[name]()
    result = simulate(robot, controller, trajectory.circle(), duration=0.2, initial_error=0.01,
                      compiled=compiled)
    e, de = result.q_d - result.q_a, result.dq_d - result.dq_a
    for k in _states(result):
        assert result.tau[k] == pytest.approx(2.0 * e[k] + 0.2 * de[k], rel=1e-14, abs=1e-15)
    assert result.info["controller"] == controller.name


def test_compiled_true_refuses_a_user_law_and_says_why(paper_robot):
    class Slower(NeuralGainTuning):
        def update(self, *args):
            pass

    with pytest.raises(CompiledLoopUnavailable, match="Slower .*overrides update"):
        simulate(paper_robot, Slower(paper_robot), trajectory.circle(), duration=0.05,
                 compiled=True)
    plain = simulate(paper_robot, NeuralGainTuning(paper_robot), trajectory.circle(),
                     duration=0.05, compiled=True)
    assert plain.info["compiled_loop"]


def test_a_subclass_that_only_changes_defaults_keeps_the_compiled_law(paper_robot):
    class SoftCTC(ComputedTorque):
        def __init__(self, model):
            super().__init__(model, kp=400.0, kv=40.0)

    assert SoftCTC.compiled_law == ComputedTorque.compiled_law is not None
    result = simulate(paper_robot, SoftCTC(paper_robot), trajectory.circle(), duration=0.05)
    assert result.info["compiled_loop"] and result.gains["kp"][0] == pytest.approx([400.0] * 3)


def test_a_duck_missing_members_is_told_which(paper_robot):
    class HalfDuck:
        name = "half"

        def reset(self, pose=None):
            pass

        def compute(self, *args):
            return np.zeros(3)

    with pytest.raises(NotAController, match=r"HalfDuck is not a controller: it lacks gains, "
                                             r"update"):
        simulate(paper_robot, HalfDuck(), trajectory.circle(), duration=0.05)
