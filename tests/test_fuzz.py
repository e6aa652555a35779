"""Hostile inputs (hypothesis): every public entry point answers correctly or raises one of
our named errors. Never a NaN/inf result, a hang, or a bare traceback from deep inside.

An exception counts as *named* when it is an `RrrPinError`, or a ValueError/TypeError raised
by an explicit ``raise`` statement in rrr_pin's own source (the parameter dataclasses raise
ValueError with the allowed range, as STYLE.md asks); an OSError naming the file it could not
read is accepted too (a missing params file). Anything else, e.g. a numpy broadcast
error or a ``float()`` failure surfacing from a library, fails the test with the input.
Where a result can be checked it is (IK then FK returns the pose, forward then inverse
dynamics returns the torque, ...).

The cases tried are counted per entry point and printed when the module ends (shown with
``pytest -s``; the last line is ``fuzz: N cases tried``). ``FUZZ_DISCOVER=1`` records every
distinct failure instead of stopping at the first, and prints them all at the end.
"""

import contextlib
import io
import json
import linecache
import math
import os
import signal
import traceback
from collections import Counter
from dataclasses import fields, is_dataclass
from pathlib import Path

import numpy as np
import pytest
from conftest import require
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rrr_pin
from rrr_pin import LinkParams, PlatformParams, Robot, RobotParams, RrrPinError
from rrr_pin.cli import main
from rrr_pin.model import kinematics
from rrr_pin.model.urdf import read_closures, urdf_string

PACKAGE_DIR = Path(rrr_pin.__file__).resolve().parent
TIME_LIMIT = 10.0
"""Wall-clock limit of one call [s]; beyond it the call counts as a hang."""
CASES = Counter()
"""Cases tried, by entry point."""
DISCOVER = os.environ.get("FUZZ_DISCOVER") == "1"
FOUND = {}
FUZZ = settings(deadline=None, max_examples=300, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                       HealthCheck.function_scoped_fixture])

PAPER = Robot.from_profile("paper")
PROTOTYPE = Robot.from_profile("prototype")


# the rule every call obeys ---------------------------------------------------------------
class Hang(Exception):
    """A call ran past TIME_LIMIT."""


@contextlib.contextmanager
def _time_limit(seconds):
    def expire(signum, frame):
        raise Hang(f"call still running after {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _raised_on_purpose(exc: BaseException) -> bool:
    """True if `exc` comes from an explicit `raise` in rrr_pin's source, with a message."""
    frames = traceback.extract_tb(exc.__traceback__)
    if not frames:
        return False
    last = frames[-1]
    if PACKAGE_DIR not in Path(last.filename).resolve().parents:
        return False
    line = linecache.getline(last.filename, last.lineno).strip()
    return line.startswith("raise ") and bool(str(exc))


def _assert_finite(value, where="result"):
    if isinstance(value, (bool, str, bytes, type(None))):
        return
    if isinstance(value, (int, float, np.number)):
        assert math.isfinite(value), f"{where} is {value}"
    elif isinstance(value, np.ndarray):
        if value.dtype.kind in "fc":
            assert np.all(np.isfinite(value)), f"{where} has non-finite entries: {value}"
    elif isinstance(value, (tuple, list)):
        for i, item in enumerate(value):
            _assert_finite(item, f"{where}[{i}]")
    elif isinstance(value, dict):
        for key, item in value.items():
            _assert_finite(item, f"{where}[{key!r}]")
    elif is_dataclass(value):
        for f in fields(value):
            _assert_finite(getattr(value, f.name), f"{where}.{f.name}")


def _fail(message):
    if not DISCOVER:
        pytest.fail(message)
    lines = message.strip().splitlines()
    where = [x.strip() for x in lines if x.strip().startswith('File "')]
    key = " | ".join([lines[0].split(" for args")[0], where[-1] if where else "",
                      lines[-1].split(":")[0]])
    FOUND.setdefault(key, message)


def call(entry: str, fn, *args, **kwargs):
    """Run fn(*args, **kwargs) under the rule; return (value, None) or (None, named error)."""
    CASES[entry] += 1
    shown = f"args={args!r:.300} kwargs={kwargs!r:.300}"
    try:
        with _time_limit(TIME_LIMIT):
            value = fn(*args, **kwargs)
    except Hang:
        _fail(f"{entry}: hang for {shown}")
        return None, None
    except RrrPinError as exc:
        if not str(exc):
            _fail(f"{entry}: {type(exc).__name__} without a message for {shown}")
        return None, exc
    except OSError as exc:  # a file that cannot be read: fine if the message names it
        if exc.filename is None:
            _fail(f"{entry}: {type(exc).__name__} naming no file for {shown}: {exc}")
        return None, exc
    except (ValueError, TypeError) as exc:
        if not _raised_on_purpose(exc):
            _fail(f"{entry}: bare {type(exc).__name__} from deep inside for {shown}:\n"
                  f"{''.join(traceback.format_exception(exc))}")
            return None, None
        return None, exc
    except Exception as exc:  # noqa: BLE001 - anything else breaks the rule
        _fail(f"{entry}: {type(exc).__name__} for {shown}:\n"
              f"{''.join(traceback.format_exception(exc))}")
        return None, None
    try:
        _assert_finite(value, f"{entry} result")
    except AssertionError as exc:
        _fail(f"{entry}: non-finite result for {shown}: {exc}")
        return None, None
    return value, None


@pytest.fixture(scope="module", autouse=True)
def _report_cases(request):
    yield
    total = sum(CASES.values())
    lines = [f"  {k}: {n}" for k, n in sorted(CASES.items())] + [f"fuzz: {total} cases tried"]
    capture = request.config.pluginmanager.getplugin("capturemanager")
    with capture.global_and_fixture_disabled() if capture else contextlib.nullcontext():
        print("\n" + "\n".join(lines))
        for key, message in FOUND.items():
            print("=" * 70 + "\n" + key + "\n" + message[-1500:])


# strategies ------------------------------------------------------------------------------
SPECIAL = [math.nan, math.inf, -math.inf, 0.0, -0.0, 1e308, -1e308, 5e-324, 1e-300, 1e300]
floats_any = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from(SPECIAL)
junk = (st.none() | st.booleans() | st.text(max_size=6) | st.binary(max_size=6)
        | st.integers(-10**30, 10**30) | st.just(object()) | st.just([[1.0, 2.0], [3.0]])
        | st.just({"x": 1.0}))
vectors_any = (
    st.lists(floats_any, min_size=0, max_size=5)
    | st.just(np.zeros(0))
    | st.tuples(floats_any, floats_any, floats_any)
    | st.lists(st.floats(-10, 10), min_size=3, max_size=3).map(lambda v: np.array(v)[:, None])
    | st.lists(st.floats(-10, 10), min_size=9, max_size=9).map(lambda v: np.reshape(v, (3, 3)))
    | st.integers(0, 5).map(lambda n: np.arange(n, dtype=np.int64))
    | junk
)


@st.composite
def near_workspace_poses(draw, robot=PAPER):
    """Poses around the nominal one, inside and outside the workspace."""
    scale = robot.params.base_side
    spread = draw(st.sampled_from([0.02, 0.1, 0.5, 5.0]))
    offset = draw(st.tuples(*[st.floats(-1, 1)] * 3))
    return robot.params.nominal_pose + spread * np.array(offset) * np.array([scale, scale, 3.0])


@st.composite
def boundary_poses(draw, robot=PAPER):
    """Poses placing one vertex exactly at the reach limit of its limb (serial singularity)."""
    p = robot.params
    limb = draw(st.integers(0, 2))
    phi = draw(st.floats(-0.5, 0.5))
    direction = draw(st.floats(-math.pi, math.pi))
    distance = p.reach[draw(st.integers(0, 1))]
    a = kinematics.PLATFORM_VERTEX_ANGLES[limb]
    arm = p.platform.circumradius * np.array([math.cos(a + phi), math.sin(a + phi)])
    vertex = p.base_joints[limb] + distance * np.array([math.cos(direction),
                                                        math.sin(direction)])
    return np.array([*(vertex - arm), phi])


def _parallel_singular_poses(robot, samples=40, seed=0):
    """Poses where the parallel measure is below 1e-6: a phi scan, then a bounded minimum."""
    from scipy.optimize import minimize_scalar

    rng = np.random.default_rng(seed)
    found = []
    for _ in range(samples):
        x, y = robot.params.nominal_pose[:2] + rng.uniform(-0.08, 0.08, 2)

        def measure(phi, x=x, y=y):
            pose = np.array([x, y, phi])
            try:
                q_active = kinematics.inverse_kinematics(robot.params, pose)
            except RrrPinError:
                return 1.0
            return kinematics.singularity_measure(robot.params, q_active, pose).parallel

        grid = np.linspace(-1.5, 1.5, 31)
        k = int(np.argmin([measure(phi) for phi in grid]))
        best = minimize_scalar(measure, bounds=(grid[max(k - 1, 0)], grid[min(k + 1, 30)]),
                               method="bounded", options={"xatol": 1e-12})
        if best.fun < 1e-6:
            found.append(np.array([x, y, best.x]))
    assert len(found) >= 5, "the scan should find parallel singularities"
    return found


PARALLEL_SINGULAR = _parallel_singular_poses(PAPER)
parallel_singular_poses = st.builds(
    lambda pose, offset: pose + offset * np.array([1.0, 1.0, 10.0]),
    st.sampled_from(PARALLEL_SINGULAR), st.sampled_from([0.0, 1e-12, -1e-9, 1e-6, 1e-4]))
poses = near_workspace_poses() | boundary_poses() | parallel_singular_poses | vectors_any
rates = (st.floats(-5, 5) | st.floats(-1e200, 1e200) | st.sampled_from([1e154, -1e160, 1e300])
         | floats_any)
rate_vectors = st.tuples(rates, rates, rates).map(np.array) | vectors_any


@st.composite
def states(draw, robot=PAPER):
    """(q_active, dq_active, pose): mostly assembled states with hostile rates, sometimes
    hostile vectors in any slot."""
    pose = draw(near_workspace_poses(robot) | boundary_poses(robot) | parallel_singular_poses)
    try:
        q_active = robot.inverse_kinematics(pose)
    except RrrPinError:
        q_active = draw(st.tuples(*[st.floats(-4, 4)] * 3).map(np.array))
    hostile = draw(st.integers(0, 9))
    if hostile == 1:
        q_active = draw(vectors_any)
    elif hostile == 2:
        pose = draw(vectors_any)
    elif hostile == 3:
        q_active = np.array(q_active) + draw(st.sampled_from([1e-9, 1e-3, 0.3, 1e6]))
    return q_active, draw(rate_vectors), pose


# params ----------------------------------------------------------------------------------
numbers_any = floats_any | junk
link_values = st.builds(lambda a, b, c: {"length": a, "mass": b, "inertia_z": c},
                        numbers_any, numbers_any, numbers_any)


@FUZZ
@given(st.dictionaries(
    st.sampled_from(["base_side", "active", "distal", "platform", "working_mode", "gravity",
                     "name", "bogus"]),
    numbers_any | link_values | st.lists(numbers_any, max_size=4) | st.text(max_size=4),
    max_size=5))
def test_params_from_dict(data):
    """Parameter dicts with missing, unknown, non-numeric and non-finite fields."""
    params, _ = call("RobotParams.from_dict", RobotParams.from_dict, data)
    if params is not None:
        robot, _ = call("Robot(params)", Robot, params)
        if robot is not None:
            call("Robot.inverse_kinematics", robot.inverse_kinematics, params.nominal_pose)


@FUZZ
@given(numbers_any, numbers_any, numbers_any, st.sampled_from([LinkParams, PlatformParams]))
def test_link_and_platform_params(a, b, c, kind):
    call(f"{kind.__name__}()", kind, a, b, c)


@FUZZ
@given(st.dictionaries(st.sampled_from(["base_side", "working_mode", "gravity", "name"]),
                       numbers_any | st.lists(numbers_any, max_size=4) | vectors_any,
                       max_size=3),
       numbers_any, numbers_any)
def test_params_constructor_and_derived(kwargs, factor, fraction):
    params, _ = call("RobotParams()", RobotParams, **kwargs)
    if params is None:
        return
    call("RobotParams.scaled", params.scaled, factor)
    call("RobotParams.with_inertia_error", params.with_inertia_error, fraction)
    call("profile", rrr_pin.profile, factor)


# IK / FK ---------------------------------------------------------------------------------
@FUZZ
@given(poses, st.sampled_from([PAPER, PROTOTYPE]))
def test_inverse_kinematics(pose, robot):
    q_active, _ = call("Robot.inverse_kinematics", robot.inverse_kinematics, pose)
    if q_active is None:
        return
    back, _ = call("Robot.forward_kinematics", robot.forward_kinematics, q_active, pose)
    if back is not None:  # the answer is right: FK warm-started at the pose returns it
        assert np.allclose(back, np.asarray(pose, float), atol=1e-7)


@FUZZ
@given(vectors_any | st.tuples(*[st.floats(-10, 10)] * 3).map(np.array), poses | st.none())
def test_forward_kinematics(q_active, guess):
    pose, _ = call("Robot.forward_kinematics", PAPER.forward_kinematics, q_active, guess)
    if pose is None:
        return
    link = kinematics.platform_vertices(PAPER.params, pose) - kinematics.elbows(PAPER.params,
                                                                                q_active)
    assert np.allclose(np.hypot(link[:, 0], link[:, 1]), PAPER.params.distal.length,
                       atol=1e-9)  # the answer is right: every loop closes
    call("Robot.configuration", PAPER.configuration, q_active, pose)
    call("Robot.singularity", PAPER.singularity, q_active, pose)


# dynamics --------------------------------------------------------------------------------
@FUZZ
@given(states(), rate_vectors)
def test_dynamics(state, tau):
    q_active, dq_active, pose = state
    ddq, _ = call("Robot.forward_dynamics", PAPER.forward_dynamics, q_active, dq_active, tau,
                  pose)
    call("Robot.mass_matrix", PAPER.mass_matrix, q_active, pose)
    call("Robot.terms", PAPER.terms, q_active, dq_active, pose)
    call("Robot.kinetic_energy", PAPER.kinetic_energy, q_active, dq_active, pose)
    if ddq is None:
        return
    back, _ = call("Robot.inverse_dynamics", PAPER.inverse_dynamics, q_active, dq_active, ddq,
                   pose)
    bias, _ = call("Robot.bias", PAPER.bias, q_active, dq_active, pose)
    if back is not None and bias is not None:  # right: inverse dynamics returns the torque
        # to round-off of the largest term: |tau| or |h_hat| (huge rates cancel in M q'' + h)
        scale = max(1.0, float(np.abs(tau).max()), float(np.abs(bias).max()))
        assert np.allclose(back, tau, rtol=1e-6, atol=1e-6 * scale)


@FUZZ
@given(states(), rate_vectors, rate_vectors)
def test_joint_motion(state, velocity, acceleration):
    call("Robot.joint_motion", PAPER.joint_motion, state[2], velocity, acceleration)


# controllers -----------------------------------------------------------------------------
gains = (st.floats(0, 1e4) | st.sampled_from([1e300, 1e308, 1e-300]) | floats_any
         | st.lists(floats_any, min_size=0, max_size=4) | junk)


@FUZZ
@given(st.sampled_from(["ctc", "smc", "nn"]), gains, gains, states(), rate_vectors,
       rate_vectors, rate_vectors)
def test_controllers(name, gain_a, gain_b, state, q_d, dq_d, ddq_d):
    from rrr_pin.control import CONTROLLERS

    keys = {"ctc": ("kp", "kv"), "smc": ("kp", "kv"), "nn": ("kp0", "kv0")}[name]
    controller, _ = call(f"{name} controller", CONTROLLERS[name], PAPER,
                         **dict(zip(keys, (gain_a, gain_b), strict=True)))
    if controller is None:
        controller = CONTROLLERS[name](PAPER)
    q_active, dq_active, pose = state
    call(f"{name}.reset", controller.reset, pose)
    tau, _ = call(f"{name}.compute", controller.compute, q_active, dq_active, q_d, dq_d, ddq_d)
    if tau is not None:
        assert tau.shape == (3,)
    call(f"{name}.update", controller.update, q_active, dq_active, q_d, dq_d, 1e-3)
    call(f"{name}.gains", lambda: controller.gains)


# simulator -------------------------------------------------------------------------------
@settings(FUZZ, max_examples=80)
@given(st.sampled_from(["ctc", "smc", "nn"]),
       st.floats(1e-4, 0.02) | floats_any | junk,
       st.sampled_from([100.0, 500.0, 1000.0, 1e9, 1e300]) | floats_any | junk,
       st.integers(1, 3) | st.sampled_from([0, -1, 1.5, "2", None]),
       st.floats(-0.05, 0.05) | st.sampled_from([0.5, 3.0, 1e6]) | floats_any | vectors_any,
       st.none() | st.floats(1e-3, 10) | floats_any,
       st.sampled_from(["circle", "line"]))
def test_simulate(name, duration, rate, substeps, initial_error, torque_limit, path_name):
    from rrr_pin.control import CONTROLLERS
    from rrr_pin.sim import trajectory
    from rrr_pin.sim.simulation import simulate

    # runs stay short when the flags are valid (a valid 1 kHz circle takes seconds); the
    # grid's own cap refuses the huge rates before anything is allocated
    if (isinstance(duration, float) and isinstance(rate, float) and math.isfinite(duration)
            and 0 < rate < 1e6 and abs(duration * rate) > 30):
        duration = 30 / rate
    robot = PROTOTYPE if path_name == "line" else PAPER
    result, _ = call("simulate", simulate, robot, CONTROLLERS[name](robot),
                     getattr(trajectory, path_name)(), duration=duration, control_rate=rate,
                     substeps=substeps, initial_error=initial_error, torque_limit=torque_limit)
    if result is not None:
        assert result.time.shape[0] == result.q_a.shape[0] >= 1


# loaders ---------------------------------------------------------------------------------
def _valid_params_text(suffix):
    params = rrr_pin.profile("prototype")
    if suffix == ".json":
        return json.dumps(params.to_dict())
    import tomli_w

    return tomli_w.dumps(params.to_dict())


@FUZZ
@given(st.sampled_from([".toml", ".json", ".yaml", ""]), st.integers(0, 400),
       st.binary(max_size=40), st.booleans())
def test_params_file_loader(tmp_path_factory, suffix, cut, noise, garble):
    text = _valid_params_text(".json" if suffix == ".json" else ".toml").encode()
    path = tmp_path_factory.mktemp("params") / f"p{suffix}"
    path.write_bytes(text[:cut] + (noise if garble else b""))
    params, _ = call("RobotParams.load", RobotParams.load, path)
    if params is not None:
        call("Robot(params)", Robot, params)
    call("RobotParams.load", RobotParams.load, path.with_name("missing.toml"))


URDF_TEXT = urdf_string(rrr_pin.profile("paper"))


@FUZZ
@given(st.integers(0, len(URDF_TEXT)), st.text(max_size=30), st.booleans())
def test_urdf_loaders(cut, noise, garble):
    from rrr_pin.interop.urdf_lint import check_urdf

    text = URDF_TEXT[:cut] + (noise if garble else "")
    closures, _ = call("urdf.read_closures", read_closures, text)
    findings, _ = call("check_urdf", check_urdf, "<" + text)
    if cut == len(URDF_TEXT) and not garble:
        assert len(closures) == 3
        assert call("check_urdf", check_urdf, text)[0] == []


@FUZZ
@given(st.integers(0, 4000), st.binary(max_size=30), st.booleans())
def test_result_loader(tmp_path_factory, cut, noise, garble):
    from rrr_pin.sim.simulation import SimulationResult
    from rrr_pin.viewer.playback import Playback

    folder = tmp_path_factory.mktemp("loaders")
    valid = _saved_result_bytes(folder)
    path = folder / "f.npz"
    path.write_bytes(valid[:cut] + (noise if garble else b""))
    result, _ = call("SimulationResult.load", SimulationResult.load, path)
    if result is not None and cut >= len(valid) and not garble:
        assert result.time.shape[0] == 11
    motion, _ = call("Playback.load", Playback.load, path)
    if motion is not None and cut >= len(valid) and not garble:
        assert motion.time.shape[0] == 11


@FUZZ
@given(st.integers(0, 2000), st.binary(max_size=30), st.booleans())
def test_calibration_loader(tmp_path_factory, cut, noise, garble):
    from rrr_pin.servo.calibration import DEFAULT_CALIBRATION, Calibration

    valid = Path(DEFAULT_CALIBRATION).read_bytes()
    path = tmp_path_factory.mktemp("calibration") / "c.toml"
    path.write_bytes(valid[:cut] + (noise if garble else b""))
    calibration, _ = call("Calibration.load", Calibration.load, path)
    if calibration is not None and cut >= len(valid) and not garble:
        assert len(calibration.servos) == 3


@FUZZ
@given(st.integers(0, 3000), st.binary(max_size=30), st.booleans())
def test_sweep_config_loader(tmp_path_factory, cut, noise, garble):
    from rrr_pin.sweep.config import SweepConfig

    valid = (Path(__file__).resolve().parents[1] / "examples" / "sweep_small.toml").read_bytes()
    path = tmp_path_factory.mktemp("sweep") / "s.toml"
    path.write_bytes(valid[:cut] + (noise if garble else b""))
    config, _ = call("SweepConfig.load", SweepConfig.load, path)
    if config is not None and cut >= len(valid) and not garble:
        assert len(config.plan) > 0
    call("SweepConfig.load", SweepConfig.load, path.with_name("missing.toml"))
    call("SweepConfig.load", SweepConfig.load, path.parent)  # a directory


_SAVED = {}


def _saved_result_bytes(folder):
    if "npz" not in _SAVED:
        from rrr_pin.control import ComputedTorque
        from rrr_pin.sim import trajectory
        from rrr_pin.sim.simulation import simulate

        result = simulate(PAPER, ComputedTorque(PAPER), trajectory.circle(), duration=0.01)
        _SAVED["npz"] = result.save(folder / "r.npz").read_bytes()
    return _SAVED["npz"]


# CLI flags -------------------------------------------------------------------------------
FLAG_VALUES = ["nan", "inf", "-inf", "1e999", "-1", "0", "abc", "", "0.21", "1e-300", "--",
               "paper", "prototype", "robot", "1e9"]
FLAGS = ["--profile", "--params", "--pose", "-o", "--rate", "--duration", "--model-error",
         "--initial-error", "--seed", "--controller", "--trajectory", "--disturbance", "-h",
         "--calibration", "--max-speed", "--watchdog", "--timeout"]


@FUZZ
@given(st.sampled_from(["info", "urdf", "mjcf", "check-urdf", "simulate", "servo", "sweep",
                        "nonsense", ""]),
       st.lists(st.sampled_from(FLAGS) | st.sampled_from(FLAG_VALUES) | st.text(max_size=5),
                max_size=6),
       st.sampled_from(["garbage", "truncated", "missing", "directory"]))
def test_cli_flags(tmp_path_factory, command, words, file_kind):
    folder = tmp_path_factory.mktemp("cli")
    params_file = folder / "p.toml"
    if file_kind == "garbage":
        params_file.write_bytes(b"\x00\xff[[[ = =")
    elif file_kind == "truncated":
        params_file.write_text(_valid_params_text(".toml")[:57])
    elif file_kind == "directory":
        params_file.mkdir()
    if command == "simulate":
        # a valid simulate run writes figures (slow): keep to runs that must be refused
        words = words + ["--rate", "nan", "--out", str(folder / "out")]
    if command == "servo":  # never a real port; the log goes to the temporary folder
        words = ["--dry-run", *words, "--log", str(folder / "log.csv")]
    if "--calibration" in words:
        words.insert(words.index("--calibration") + 1, str(params_file))
    if command in ("urdf", "mjcf"):
        words = words + ["-o", str(folder / "out.xml")]
    if command == "check-urdf":
        words = [str(params_file)] + words
    if command == "sweep":  # never a valid sweep file (no rollout is run): garbage, a
        # params file (its tables are unknown to a sweep), a missing file or a directory
        words = ["--config", str(params_file), *words, "--out", str(folder / "sweep"),
                 "--workers", "0", "--no-progress"]
    argv = [command, *words] if command else words
    if "--params" in argv:
        argv.insert(argv.index("--params") + 1, str(params_file))
    CASES["cli"] += 1
    try:
        with _time_limit(TIME_LIMIT), contextlib.redirect_stdout(io.StringIO()), \
                contextlib.redirect_stderr(io.StringIO()):
            status = main(argv)
    except SystemExit as exc:  # argparse: a usage error (2) or --help (0)
        assert exc.code in (0, 2), argv
        return
    assert status in (0, 1, 2), (argv, status)


# servo protocol --------------------------------------------------------------------------
reply_words = st.sampled_from(["OK", "ERR", "#", "-", "H", "T", "R", "W", "Q", "S", "D",
                               "SYNTAX", "RANGE", "rrr_servo", "1.0", "65535", "65536", "-1",
                               "007", "1e3", "0x10", "", " ", "\t", "\u00b2", "\u0663",
                               "\uff11"])


@FUZZ
@given(st.lists(reply_words | st.text(max_size=6), max_size=10).map(" ".join)
       | st.text(max_size=60))
def test_servo_reply_parser(line):
    """Noise, truncated replies, non-ASCII digits ('²'.isdigit() is True)."""
    from rrr_pin.servo.protocol import ErrorReply, Notice, Reply, parse_line

    reply, _ = call("servo parse_line", parse_line, line)
    if isinstance(reply, Reply):
        assert all(isinstance(v, int) and 0 <= v <= 65535 for v in reply.values)
        assert line.split()[0] == "OK"
    assert reply is None or isinstance(reply, (Reply, ErrorReply, Notice))


@FUZZ
@given(st.text(max_size=3) | junk | st.just(["H"]),
       st.integers(-5, 70000) | floats_any | junk,
       st.lists(st.integers(-5, 70000) | floats_any | junk, max_size=4) | junk)
def test_servo_command_formatter(command, seq, values):
    """Letters, sequence numbers and values of every type and size."""
    from rrr_pin.servo.protocol import LINE_MAX, REPLY_VALUES, format_command, parse_line

    line, _ = call("servo format_command", format_command, command, seq, values)
    if line is not None:
        assert len(line) <= LINE_MAX and "\n" not in line
        assert line.split()[:2] == [command, str(seq)]
        if command != "H":  # a well-formed answer to it parses back to the same seq, letter
            reply = parse_line(f"OK {seq} {command}" + " 0" * REPLY_VALUES[command])
            assert (reply.seq, reply.command) == (seq, command)


@FUZZ
@given(st.tuples(*[st.floats(-4, 4)] * 3).map(np.array)
       | st.tuples(floats_any, floats_any, floats_any).map(np.array)
       | st.lists(st.floats(-4, 4), max_size=5).map(np.array) | vectors_any,
       st.floats(0, 1e4) | floats_any | junk)
def test_servo_calibration(q_active, speed):
    """Joint angles and speeds, numeric or not."""
    from rrr_pin.servo.calibration import Calibration

    calibration = Calibration.load()
    pulses, _ = call("Calibration.pulses_us", calibration.pulses_us, q_active)
    if pulses is not None:
        back, _ = call("Calibration.joint_angles", calibration.joint_angles, pulses)
        # one microsecond of pulse is well under a fifth of a degree; beyond 1e3 rad the
        # wrap to the neutral turn loses precision (1e15 rad comes back 2.4 deg off: reported)
        if back is not None and np.all(np.abs(np.asarray(q_active, float)) < 1e3):
            wrapped = (back - q_active + math.pi) % (2 * math.pi) - math.pi
            assert np.allclose(wrapped, 0.0, atol=math.radians(0.2))
    call("Calibration.rates_us_per_s", calibration.rates_us_per_s, speed)


# MuJoCo plant and MJCF -------------------------------------------------------------------
_PLANTS = {}


def _require_mujoco():
    try:
        import mujoco
    except ImportError:
        mujoco = None
    require(mujoco is not None, "mujoco not installed (pip install -e '.[dev]')")
    return mujoco


@pytest.fixture()
def quiet_mujoco():
    """Collect MuJoCo's warnings (its default handler writes MUJOCO_LOG.TXT in the cwd)."""
    mujoco = _require_mujoco()
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda message: None)
    yield
    mujoco.set_mju_user_warning(previous)


@settings(FUZZ, max_examples=200)
@given(states(), rate_vectors, st.floats(1e-5, 0.05) | floats_any | junk)
def test_mujoco_plant(quiet_mujoco, state, tau, dt):
    from rrr_pin.interop.mujoco_plant import MujocoPlant

    plant = _PLANTS.setdefault("paper", MujocoPlant())
    q_active, dq_active, pose = state
    _, reset_error = call("MujocoPlant.reset", plant.reset, q_active, dq_active, pose)
    if reset_error is not None:
        plant.reset(PAPER.inverse_kinematics(PAPER.params.nominal_pose))
    before = plant.state.time
    moved, _ = call("MujocoPlant.step", plant.step, tau, dt)
    if moved is not None:
        assert moved.time == pytest.approx(before + dt)
    call("MujocoPlant.state", lambda: plant.state)


@FUZZ
# half the draws are positive numbers around MJCF_RANGES, so whole links get built often
@given(*[st.floats(1e-13, 1e7) | numbers_any.map(lambda v: v)] * 3, st.floats(0.05, 2.0))
def test_mjcf_export(quiet_mujoco, length, mass, inertia, scale):
    from rrr_pin.interop.mjcf import mjcf_string

    # hostile length, mass and inertia reach the export (MJCF_RANGES) through the links
    link, _ = call("LinkParams()", LinkParams, length, mass, inertia)
    params = None if link is None else call("RobotParams()", RobotParams, active=link)[0]
    if params is None:
        params = rrr_pin.profile("paper").scaled(scale)
    text, _ = call("mjcf_string", mjcf_string, params)
    if text is not None:  # what it exports, MuJoCo compiles
        assert _require_mujoco().MjModel.from_xml_string(text).neq == 3
    call("mjcf_string", mjcf_string, mass)


def test_empty_lists_reach_the_named_error():
    """Was a bare numba ValueError through the fast path (fixed in fast.py)."""
    q_active = PAPER.inverse_kinematics(PAPER.params.nominal_pose)
    with pytest.raises(rrr_pin.InvalidInput, match="q_active"):
        PAPER.forward_kinematics([])
    with pytest.raises(rrr_pin.InvalidInput, match="dq_active"):
        PAPER.terms(q_active, [])


