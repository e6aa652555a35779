"""The fused dynamics calls, the chunked compiled loop, simulate_batch and the sweep cache."""

import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from helpers import constraint_dynamics_acceleration, random_states

from rrr_pin import InvalidInput
from rrr_pin.control import ComputedTorque, NeuralGainTuning
from rrr_pin.fast import loop as fast_loop
from rrr_pin.sim import GaussianDisturbance, SimulationError, simulate, simulate_batch
from rrr_pin.sim.trajectory import circle, sample
from rrr_pin.sweep.rollout import run_rollout


def _rel(a, b):
    return np.abs(a - b).max() / max(np.abs(b).max(), 1e-300)


@pytest.fixture(params=["paper_robot", "prototype_robot", "vertical_robot"])
def any_robot(request):
    return request.getfixturevalue(request.param)


def test_fused_calls_equal_the_readable_path_and_pinocchio(any_robot):
    robot, rng = any_robot, np.random.default_rng(50)
    for q_active, dq_active, pose in random_states(robot, 20, seed=51):
        tau = rng.uniform(-1, 1, 3)
        ddq = robot.forward_dynamics(q_active, dq_active, tau, pose)
        assert _rel(ddq, robot.forward_dynamics(q_active, dq_active, tau, pose,
                                                reference=True)) <= 1e-12
        expected = constraint_dynamics_acceleration(robot, q_active, dq_active, tau, pose)
        assert _rel(ddq, expected[robot.idx_active]) <= 1e-10
        tau_back = robot.inverse_dynamics(q_active, dq_active, ddq, pose)
        assert _rel(tau_back, robot.inverse_dynamics(q_active, dq_active, ddq, pose,
                                                     reference=True)) <= 1e-12
        assert _rel(tau_back, tau) <= 1e-10
        assert _rel(robot.mass_matrix(q_active, pose),
                    robot.mass_matrix(q_active, pose, reference=True)) <= 1e-12
        assert _rel(robot.bias(q_active, dq_active, pose),
                    robot.bias(q_active, dq_active, pose, reference=True)) <= 1e-12


def test_fused_calls_raise_the_named_errors(paper_robot):
    robot = paper_robot
    pose = robot.params.nominal_pose
    q_active = robot.inverse_kinematics(pose)
    with pytest.raises(InvalidInput, match="tau"):
        robot.forward_dynamics(q_active, np.zeros(3), [np.nan, 0, 0], pose)
    with pytest.raises(InvalidInput, match="tau"):
        robot.forward_dynamics(q_active, np.zeros(3), np.full(3, 1e308), pose)
    with pytest.raises(InvalidInput, match="ddq_active"):
        robot.inverse_dynamics(q_active, np.zeros(3), np.zeros(2), pose)
    with pytest.raises(InvalidInput, match="dq_active"):
        robot.forward_dynamics(q_active, np.full(3, 1e200), np.zeros(3), pose)
    lists = robot.forward_dynamics(list(q_active), [0.1, 0, 0], [1, 2, 3], list(pose))
    arrays = robot.forward_dynamics(q_active, np.array([0.1, 0, 0]), np.array([1.0, 2, 3]), pose)
    assert np.array_equal(lists, arrays)


def _loop_args(robot, law_class, n=400):
    ref = sample(robot, circle(), np.arange(n) / 1000.0)
    controller = law_class(robot)
    pose = ref.pose[0]
    state = np.concatenate([ref.q[0] + 0.01, ref.dq[0], pose, pose])
    dist = GaussianDisturbance().sequence(ref.time, np.random.default_rng(1))
    return controller, ref, state, np.array(dist, dtype=float)


@pytest.mark.parametrize("law_class", [ComputedTorque, NeuralGainTuning])
def test_chunked_loop_equals_one_call_bit_for_bit(paper_robot, law_class):
    controller, ref, state, dist = _loop_args(paper_robot, law_class)
    runs, fractions = [], []
    for chunk, progress in ((len(ref.time), None), (7, fractions.append), (1, None)):
        vector = controller.law_vector_for(1e-3)
        runs.append(fast_loop.closed_loop(paper_robot.fast_path, paper_robot.fast_path,
                                          controller.compiled_law, vector, ref, state, dist,
                                          1e-3 / 2, 2, progress=progress, chunk_steps=chunk)
                    + (vector,))
    for other in runs[1:]:
        assert other[0] == runs[0][0] == 0 and other[1] == runs[0][1] == len(ref.time)
        for a, b in zip(other[2], runs[0][2], strict=True):
            assert np.array_equal(a, b)
        assert np.array_equal(other[3], runs[0][3]) and np.array_equal(other[4], runs[0][4])
    assert fractions == sorted(fractions) and len(fractions) == len(ref.time) // 7


def test_divergence_in_the_compiled_loop_is_simulation_error_with_its_time(paper_robot):
    class Huge(GaussianDisturbance):
        def sequence(self, times, rng):
            d = np.zeros((len(times), 3))
            d[50:] = 1e300
            return d

    with pytest.raises(SimulationError) as info:
        simulate(paper_robot, ComputedTorque(paper_robot), circle(), duration=0.2,
                 disturbance=Huge(), compiled=True)
    assert info.value.reason == "diverged"
    assert 0.05 <= info.value.time <= 0.06


CHILD = """
import sys
from rrr_pin import Robot
from rrr_pin.control import ComputedTorque
from rrr_pin.sim import simulate
from rrr_pin.sim.trajectory import circle
robot = Robot()
simulate(robot, ComputedTorque(robot), circle(), duration=0.01)
print("ready", flush=True)
simulate(robot, ComputedTorque(robot), circle(), duration=6.0, substeps=2000)
"""


def test_ctrl_c_stops_a_long_compiled_run_within_a_second():
    child = subprocess.Popen([sys.executable, "-c", CHILD], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "ready"
        time.sleep(1.0)  # well inside the 6 s x 2000 substeps run (minutes)
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        child.wait(timeout=5)
        waited = time.monotonic() - sent
    finally:
        child.kill()
    assert "KeyboardInterrupt" in child.stderr.read()
    assert waited < 1.0


def test_simulate_batch_equals_a_loop_of_simulate(paper_robot):
    from rrr_pin import Robot

    controller = ComputedTorque(paper_robot)
    options = {"duration": 0.1, "disturbance": GaussianDisturbance()}
    batch = simulate_batch(paper_robot, controller, circle(), seeds=[0, 3],
                           model_errors=[0.0, 0.2], initial_errors=[0.0, 0.01],
                           keep=("q_a", "tau"), **options)
    assert len(batch) == 8 and batch.ok.all()
    r = 0
    for seed in (0, 3):
        for error in (0.0, 0.2):
            plant = paper_robot if error == 0 else Robot(
                paper_robot.params.with_inertia_error(error))
            for init in (0.0, 0.01):
                one = simulate(plant, controller, circle(), seed=seed, initial_error=init,
                               **options)
                assert (batch.seed[r], batch.model_error[r], batch.initial_error[r]) == (
                    seed, error, init)
                assert np.array_equal(batch.arrays["q_a"][r], one.q_a)
                assert np.array_equal(batch.arrays["tau"][r], one.tau)
                r += 1


def test_simulate_batch_rows_record_failures(paper_robot):
    batch = simulate_batch(paper_robot, ComputedTorque(paper_robot), circle(),
                           initial_errors=[0.0, 0.5], duration=0.05, torque_limit=5.0, keep=())
    assert batch.ok.tolist() == [True, False]
    assert batch.status[1] == "torque_limit" and batch.failure_time[1] == 0.0
    with pytest.raises(InvalidInput, match="keep"):
        simulate_batch(paper_robot, ComputedTorque(paper_robot), circle(), keep=("nope",))


@pytest.mark.parametrize("scenario", [
    {"controller": "nn", "model_error": 0.2, "disturbance": "gaussian", "seed": 4},
    {"controller": "smc", "model_error": 0.0, "disturbance": "sinusoidal", "seed": 0},
])
def test_cached_sweep_rows_are_bit_identical_to_uncached(scenario):
    full = {"profile": "paper", "trajectory": "circle", "initial_error": 0.01,
            "duration": 0.2, "control_rate": 1000.0, "substeps": 1, "gains": {}, **scenario}
    rows = [run_rollout(0, "k", "v", full, None, cache=cache) for cache in (False, True, True)]
    for row in rows:
        row.pop("wall_time_s")
    assert rows[0] == rows[1] == rows[2]
