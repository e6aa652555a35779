import json

import numpy as np
import pytest

from rrr_pin import InvalidInput, Robot, SingularConfiguration
from rrr_pin import trajectory as T
from rrr_pin.cli import main
from rrr_pin.control import ComputedTorque, NeuralGainTuning
from rrr_pin.metrics import metrics
from rrr_pin.simulate import (
    ConstantDisturbance,
    GaussianDisturbance,
    SimulationError,
    SimulationResult,
    SinusoidalDisturbance,
    simulate,
)


@pytest.fixture(scope="module")
def robot():
    return Robot.from_profile("paper")


def _run(robot, seed):
    return simulate(robot, NeuralGainTuning(robot, kp0=500), T.circle(), duration=0.05,
                    disturbance=GaussianDisturbance(), seed=seed)


def test_gaussian_disturbance_is_reproducible_and_seeded(robot):
    a, b, c = _run(robot, 3), _run(robot, 3), _run(robot, 4)
    for name in ("q_a", "tau", "disturbance", "pose"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.disturbance, c.disturbance)
    assert not np.array_equal(a.q_a, c.q_a)
    assert np.abs(a.disturbance).max() <= 1.0
    assert np.abs(a.disturbance).max() > 0.3


def test_disturbance_models_act_at_the_joints():
    times = np.linspace(0, 1, 5)
    rng = np.random.default_rng(0)
    assert ConstantDisturbance((0.1, 0.2, 0.3)).sequence(times, rng)[3] == pytest.approx(
        [0.1, 0.2, 0.3])
    wave = SinusoidalDisturbance((1, 1, 1), frequency=1.0, phase=(0, 0, 0)).sequence(times, rng)
    assert wave[:, 0] == pytest.approx(np.sin(2 * np.pi * times), abs=1e-12)


def test_constant_disturbance_leaves_the_ctc_steady_state_error(robot):
    """A constant joint torque d under CTC gives e -> -M_hat^-1 d / kp (a closed form)."""
    d = np.array([0.05, -0.05, 0.02])
    result = simulate(robot, ComputedTorque(robot), T.circle(angular_rate=0.0), duration=0.5,
                      disturbance=ConstantDisturbance(tuple(d)))
    q_final = result.q_a[-1]
    M_hat = robot.mass_matrix(q_final, result.pose[-1])
    assert result.joint_error[-1] == pytest.approx(-np.linalg.solve(M_hat, d) / 1000.0,
                                                   rel=1e-3)


def test_result_save_and_load_round_trip(robot, tmp_path):
    result = _run(robot, 1)
    path = result.save(tmp_path / "r.npz")
    loaded = SimulationResult.load(path)
    assert loaded.info == result.info
    for name in ("time", "q_a", "dq_a", "q_d", "pose", "pose_desired", "tau", "step_time"):
        assert np.array_equal(getattr(loaded, name), getattr(result, name))
    assert np.array_equal(loaded.gains["kp"], result.gains["kp"])
    with pytest.raises(ValueError, match="read-only"):
        result.q_a[0, 0] = 1.0
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(InvalidInput, match="result file"):
        SimulationResult.load(tmp_path / "junk.npz")


def test_plant_reaching_a_parallel_singularity_stops_with_the_time(robot):
    # rotate the platform about the circle centre through the singularity near phi = 0.9 rad
    path = T.FunctionPath(lambda t: (0.21, 0.21, 0.8 + 0.5 * t), duration=0.4,
                          velocity=lambda t: (0, 0, 0.5), acceleration=lambda t: (0, 0, 0))
    with pytest.raises(SingularConfiguration, match=r"parallel singularity .* in the plant at t ="):
        simulate(robot, ComputedTorque(robot), path)


def test_torque_limit_stops_the_run(robot):
    with pytest.raises(SimulationError, match=r"exceeds the limit 0\.01 N m at t = 0"):
        simulate(robot, ComputedTorque(robot), T.circle(), duration=0.05, initial_error=0.05,
                 torque_limit=0.01)


def test_bad_simulation_arguments(robot):
    with pytest.raises(InvalidInput, match="substeps"):
        simulate(robot, ComputedTorque(robot), T.circle(), substeps=0)
    with pytest.raises(InvalidInput, match="initial_error"):
        simulate(robot, ComputedTorque(robot), T.circle(), initial_error=[0.1, 0.2])


def test_metrics_on_a_known_error():
    n = 101
    time = np.linspace(0, 2, n)
    q_d = np.tile([0.5, 1.0, -2.0], (n, 1))
    pose_d = np.tile([0.21, 0.21, 0.0], (n, 1))
    result = SimulationResult(
        time=time, q_a=q_d - 0.01, dq_a=np.zeros((n, 3)), q_d=q_d, dq_d=np.zeros((n, 3)),
        pose=pose_d + [0.003, 0.004, 0.0], pose_desired=pose_d,
        tau=np.tile([1.0, -2.0, 0.5], (n, 1)), disturbance=np.zeros((n, 3)),
        step_time=np.full(n, 5e-6), info={"controller": "ctc"})
    m = metrics(result, scenario="known")
    assert m["rms_joint_error_rad"] == pytest.approx(0.01)
    assert m["max_joint_error_after_settling_rad"] == pytest.approx(0.01)
    assert m["average_percentage_error"] == pytest.approx([2.0, 1.0, 0.5])
    assert m["rms_pose_error_m"] == pytest.approx(0.005)
    assert m["max_abs_torque_Nm"] == 2.0
    assert m["rms_torque_Nm"] == pytest.approx(np.sqrt((1 + 4 + 0.25) / 3))
    assert m["step_time_median_us"] == pytest.approx(5.0)


def test_cli_simulate_writes_metrics_and_figures(tmp_path):
    out = tmp_path / "sim"
    assert main(["simulate", "--profile", "prototype", "--controller", "smc", "--trajectory",
                 "line", "--disturbance", "gaussian", "--seed", "2", "--model-error", "0.1",
                 "--initial-error", "0.005", "--duration", "0.05", "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    for key in ("controller", "scenario", "rms_joint_error_rad", "max_joint_error_rad",
                "rms_pose_error_m", "max_abs_torque_Nm", "step_time_median_us"):
        assert key in m
    assert m["controller"] == "smc" and np.isfinite(m["rms_joint_error_rad"])
    for name in ("xy", "errors", "gains", "torques"):
        assert (out / f"{name}.png").stat().st_size > 10_000
    info = SimulationResult.load(out / "result.npz").info
    assert (info["model_profile"], info["profile"]) == ("prototype", "prototype+10%")


def test_cli_line_on_paper_profile_says_use_prototype(tmp_path, capsys):
    assert main(["simulate", "--trajectory", "line", "--out", str(tmp_path)]) == 2
    assert "use --profile prototype" in capsys.readouterr().err


def test_convergence_time_of_an_exponential_decay():
    n = 2001
    time = np.linspace(0, 2, n)
    q_d = np.zeros((n, 3))
    error = 0.01 * np.exp(-10 * time)[:, None] * np.ones(3)
    result = SimulationResult(
        time=time, q_a=q_d - error, dq_a=q_d, q_d=q_d, dq_d=q_d, pose=q_d, pose_desired=q_d,
        tau=q_d, disturbance=q_d, step_time=np.zeros(n), info={})
    # the error last exceeds 5 % of its peak at t = ln(20) / 10
    assert metrics(result)["convergence_time_s"] == pytest.approx(np.log(20) / 10, abs=1e-3)
