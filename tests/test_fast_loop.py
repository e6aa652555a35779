"""The compiled closed loop (rrr_pin.fast_loop) and the fused CTC law against the Python ones."""

import numpy as np
import pinocchio as pin
import pytest
from helpers import random_states

from rrr_pin import InvalidInput, Robot, RobotParams, fast, fast_loop
from rrr_pin.control import ComputedTorque, Controller
from rrr_pin.simulate import GaussianDisturbance, SimulationError, simulate
from rrr_pin.trajectory import circle


class PythonLoopCTC(ComputedTorque):
    """The same law, but a subclass: `simulate` then keeps its Python loop."""


@pytest.fixture(scope="module")
def paper():
    return Robot.from_profile("paper")


@pytest.mark.parametrize("gravity", [(0.0, 0.0, -9.81), (0.0, -9.81, 0.0), (0.3, -9.7, -1.0)])
def test_closed_form_tree_equals_pinocchio(gravity):
    robot = Robot(RobotParams(gravity=gravity))
    work = robot._fast_path().terms.work.copy()
    dyn = fast.inertia_vector(robot.params)
    data = robot.model.createData()
    M_tree, nle_tree = np.zeros((9, 9)), np.zeros(9)
    for q_active, dq_active, pose in random_states(robot, 20, seed=40):
        assert fast.assemble_kernel(work, q_active, dq_active, pose) == fast.OK
        q, v = work[fast._W_Q:fast._W_Q + 9], work[fast._W_V:fast._W_V + 9]
        fast.tree_terms_kernel(work, dyn, M_tree, nle_tree)
        M = pin.crba(robot.model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        nle = pin.nonLinearEffects(robot.model, data, q, v)
        assert np.abs(M_tree - M).max() <= 1e-14 * np.abs(M).max()
        assert np.abs(nle_tree - nle).max() <= 1e-13 * np.abs(nle).max()
    assert fast_loop.tree_matches_pinocchio(robot)


def _compare(fast_result, python_result, rel=1e-9):
    for name in ("q_a", "dq_a", "tau", "pose"):
        a, b = getattr(fast_result, name), getattr(python_result, name)
        assert a.shape == b.shape
        assert np.abs(a - b).max() <= rel * np.abs(b).max(), name
    assert fast_result.gains.keys() == python_result.gains.keys()
    for name, value in python_result.gains.items():
        assert np.array_equal(fast_result.gains[name], value)


@pytest.mark.parametrize(
    "case",
    [
        {},
        {"disturbance": GaussianDisturbance(), "seed": 3, "initial_error": 0.01},
        {"substeps": 3, "control_rate": 500.0, "model_error": 0.2},
        {"vertical": True, "kp": 400.0, "kv": 40.0},
    ],
)
def test_compiled_loop_equals_python_loop(paper, case):
    case = dict(case)
    plant = Robot(RobotParams(gravity=(0, -9.81, 0))) if case.pop("vertical", False) else paper
    model_error = case.pop("model_error", 0.0)
    model = Robot(plant.params.with_inertia_error(model_error)) if model_error else plant
    gains = {k: case.pop(k) for k in ("kp", "kv") if k in case}
    kwargs = {"duration": 0.4, **case}
    fast_run = simulate(plant, ComputedTorque(model, **gains), circle(), **kwargs)
    python_run = simulate(plant, PythonLoopCTC(model, **gains), circle(), **kwargs)
    assert fast_run.info["compiled_loop"] and not python_run.info["compiled_loop"]
    _compare(fast_run, python_run)
    assert np.abs(fast_run.q_a - fast_run.q_d).max() < 0.05  # it does track


def test_compiled_loop_stops_like_python_loop(paper):
    """A torque limit hit mid-run: the compiled loop hands over and the error is the same."""
    free = simulate(paper, ComputedTorque(paper), circle(), duration=0.3)
    peak = np.maximum.accumulate(np.abs(free.tau).max(axis=1))
    k = int(np.argmax(peak > peak[len(peak) // 3]))  # first new peak after a third of the run
    assert k > 0
    kwargs = {"duration": 0.3, "torque_limit": float(peak[len(peak) // 3])}
    with pytest.raises(SimulationError, match="exceeds the limit") as fast_info:
        simulate(paper, ComputedTorque(paper), circle(), **kwargs)
    with pytest.raises(SimulationError, match="exceeds the limit") as python_info:
        simulate(paper, PythonLoopCTC(paper), circle(), **kwargs)
    assert fast_info.value.time == python_info.value.time == free.time[k]


def test_fused_ctc_law_equals_generic_law(paper):
    rng = np.random.default_rng(41)
    fused = ComputedTorque(paper, kp=[900.0, 1000.0, 1100.0])
    generic = ComputedTorque(paper, kp=[900.0, 1000.0, 1100.0])
    for q_active, dq_active, pose in random_states(paper, 25, seed=42):
        q_d, dq_d, ddq_d = q_active + rng.normal(0, 0.01, 3), rng.normal(0, 1, 3), rng.normal(
            0, 5, 3
        )
        guess = pose + rng.normal(0, 1e-4, 3)
        fused.reset(guess)
        generic.reset(guess)
        tau = fused.compute(q_active, dq_active, q_d, dq_d, ddq_d)
        expected = Controller.compute(generic, q_active, dq_active, q_d, dq_d, ddq_d)
        assert np.abs(tau - expected).max() <= 1e-12 * np.abs(expected).max()
        assert fused._pose == pytest.approx(generic._pose, abs=1e-14)


def test_fused_ctc_law_falls_back_for_odd_inputs(paper):
    ctrl = ComputedTorque(paper)
    pose = paper.params.nominal_pose
    q_active = paper.inverse_kinematics(pose)
    expected = ctrl.compute(q_active, np.zeros(3), q_active + 0.01, np.zeros(3), np.zeros(3))
    ctrl.reset(pose)
    as_lists = ctrl.compute(list(q_active), [0, 0, 0], list(q_active + 0.01), [0.0] * 3, [0] * 3)
    assert np.abs(as_lists - expected).max() <= 1e-12 * np.abs(expected).max()
    with pytest.raises(InvalidInput, match="q_d"):
        ctrl.compute(q_active, np.zeros(3), [np.nan, 0, 0], np.zeros(3), np.zeros(3))
    with pytest.raises(InvalidInput, match="ddq_d"):
        ctrl.compute(q_active, np.zeros(3), q_active, np.zeros(3), np.zeros(2))
