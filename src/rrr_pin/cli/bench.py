"""`rrr-pin bench`: the control step and the studies, timed against Pinocchio in one run.

Every per-call time is the median over interleaved rounds (each round times every case once,
so machine noise hits all of them alike) and is quoted as a ratio (median over rounds of
the per-round ratio) to one
`pin.constraintDynamics` call on the closed 3-RRR at the same state (ProximalSettings(1e-14,
1e-12, 50) built once): on a shared machine absolute times drift, ratios from one run do not.
The studies report the real-time factor (simulated time / wall time) of the paper's circle
(6.3 s, 1 kHz control, RK4) with the rrr_pin plant and with a MuJoCo plant under the same
controller; the import row is a fresh interpreter (warm numba cache) up to the first
`Robot.terms` result.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import timeit
from dataclasses import asdict, dataclass
from itertools import cycle

import numpy as np
import pinocchio as pin

from ..errors import RrrPinError
from ..model.robot import Robot

BASELINE = "pin.constraintDynamics"


@dataclass(frozen=True)
class Row:
    """One line of the table: `value` in `unit` and, for per-call rows, the ratio.

    Attributes:
        name: what was timed. value: median time per call [us], or a real-time factor [x],
        or seconds [s]. unit: "us", "x RT" or "s". ratio: value / the constraintDynamics
        median (per-call rows only). goal: the issue's target, as text.
    """

    name: str
    value: float
    unit: str
    ratio: float | None = None
    goal: str = ""


def interleaved_medians(cases: dict, rounds: int = 15, target_s: float = 0.01) -> dict:
    """Return the median time per call [s] of each zero-argument callable in `cases`."""
    samples = interleaved_samples(cases, rounds, target_s)
    return {name: statistics.median(values) for name, values in samples.items()}


def interleaved_samples(cases: dict, rounds: int = 15, target_s: float = 0.01) -> dict:
    """Return `rounds` times per call [s] of each zero-argument callable in `cases`.

    Each case is calibrated to about `target_s` per timing, then all cases are timed once per
    round, in the same order, so that sample r of every case saw the same machine load.
    """
    numbers = {}
    for name, fn in cases.items():
        fn()  # warm-up (JIT cache load, first-touch allocations)
        n, elapsed = 1, 0.0
        while True:
            elapsed = timeit.timeit(fn, number=n)
            if elapsed >= target_s / 4 or n >= 1 << 20:
                break
            n *= 4
        numbers[name] = max(1, int(n * target_s / max(elapsed, 1e-9)))
    samples = {name: [] for name in cases}
    for _ in range(rounds):
        for name, fn in cases.items():
            samples[name].append(timeit.timeit(fn, number=numbers[name]) / numbers[name])
    return samples


def _constraint_dynamics_case(robot, q, v):
    solve = robot.closures.constraint_dynamics()
    tau = np.zeros(robot.model.nv)
    return lambda: solve(q, v, tau)


def _circle_reference(robot, rate=1000.0):
    from ..sim.trajectory import circle, sample, time_grid

    traj = circle()
    return traj, sample(robot, traj, time_grid(traj.duration, rate))


def _stepper(controller, rows):
    """A zero-argument call of `controller.compute` on the next state of `rows` (cycling)."""
    states = cycle(rows)
    return lambda: controller.compute(*next(states))


def control_cases(robot: Robot) -> tuple[dict, dict]:
    """Return (cases, goals): the per-call callables of the table and their targets."""
    pose = robot.params.nominal_pose
    q_active = robot.inverse_kinematics(pose)
    dq_active = np.array([0.5, -0.3, 0.2])
    q = robot.configuration(q_active, pose)
    v = robot.velocity(q_active, dq_active, pose)
    model, data = robot.model, robot.model.createData()
    off = pose + np.array([1e-6, -1e-6, 1e-6])  # a predictor's miss: Newton iterates
    cases = {
        BASELINE: _constraint_dynamics_case(robot, q, v),
        "pin.crba + pin.nonLinearEffects (9-joint tree)": lambda: (
            pin.crba(model, data, q), pin.nonLinearEffects(model, data, q, v)
        ),
        "Robot.terms(reference=True): numpy path": lambda: robot.terms(
            q_active, dq_active, pose, reference=True
        ),
        "Robot.terms: fast, pose assembled": lambda: robot.terms(q_active, dq_active, pose),
        "Robot.terms: fast, warm start 1e-6 off": lambda: robot.terms(q_active, dq_active, off),
        "Robot.forward_kinematics: fast, 1e-6 off": lambda: robot.forward_kinematics(
            q_active, off
        ),
    }
    goals = {"Robot.terms: fast, warm start 1e-6 off": "<= 0.75x"}
    try:
        from ..control import ComputedTorque, HybridSlidingMode, NeuralGainTuning
    except ImportError:
        pass
    else:
        _, ref = _circle_reference(robot)
        controller = ComputedTorque(model=robot)
        controller.reset(ref.pose[0])
        rows = [
            (ref.q[k].copy(), ref.dq[k].copy(), ref.q[k].copy(), ref.dq[k].copy(),
             ref.ddq[k].copy())
            for k in range(len(ref.time))
        ]  # fmt: skip
        states = cycle(rows)
        name = "CTC step: ComputedTorque.compute along the circle"
        cases[name] = lambda: controller.compute(*next(states))
        goals[name] = "<= 1.0x"
        generic = ComputedTorque(model=robot)
        generic.reset(ref.pose[0])
        generic_states = cycle(rows)
        cases["CTC step, generic numpy law (Controller.generic_compute)"] = (
            lambda: generic.generic_compute(*next(generic_states))
        )
        for kind in (HybridSlidingMode, NeuralGainTuning):
            fused = kind(model=robot)  # FK, terms and the law in compiled kernels
            fused.reset(ref.pose[0])
            cases[f"{kind.__name__} step: compute (fused compiled law)"] = _stepper(fused, rows)
            other = kind(model=robot)
            other.reset(ref.pose[0])
            other_states = cycle(rows)
            cases[f"{kind.__name__} step, generic numpy law (fast terms)"] = (
                lambda c=other, s=other_states: c.generic_compute(*next(s))
            )
    try:
        import mujoco

        from ..interop.mjcf import mjcf_string
    except ImportError:
        pass
    else:
        mj_model = mujoco.MjModel.from_xml_string(mjcf_string(robot.params))
        mj_data = mujoco.MjData(mj_model)
        mujoco.mj_forward(mj_model, mj_data)
        cases["MuJoCo mj_forward (MJCF of rrr_pin.interop.mjcf)"] = lambda: mujoco.mj_forward(
            mj_model, mj_data
        )
    return cases, goals


def _rrr_pin_circle(robot, python_loop=False, law="ctc") -> float:
    """Real-time factor of `simulate` on the circle with the controller `law` ("ctc", "smc",
    "nn"; median of 3 runs); with `python_loop` a subclass keeps simulate's Python loop
    (fast terms and fused laws only)."""
    from ..control import CONTROLLERS
    from ..sim.simulation import simulate
    from ..sim.trajectory import circle

    kind = CONTROLLERS[law]
    kind = type(f"PythonLoop{kind.__name__}", (kind,), {}) if python_loop else kind
    controller = kind(model=robot)
    simulate(robot, controller, circle(), duration=0.05)  # warm-up
    factors = []
    for _ in range(1 if python_loop else 3):
        start = timeit.default_timer()
        result = simulate(robot, controller, circle())
        factors.append(float(result.time[-1]) / (timeit.default_timer() - start))
    return statistics.median(factors)


def _mujoco_circle(robot) -> float:
    """The same controller and reference with `mujoco_plant.MujocoPlant` (RK4) as the plant."""
    from ..control import ComputedTorque
    from ..interop.mujoco_plant import MujocoPlant

    traj, ref = _circle_reference(robot)
    plant = MujocoPlant(robot.params)
    controller = ComputedTorque(model=robot)
    dt = 1.0 / 1000.0
    n = len(ref.time)
    q_log, tau_log = np.zeros((n, 3)), np.zeros((n, 3))
    start = timeit.default_timer()
    plant.reset(ref.q[0], ref.dq[0], pose=ref.pose[0])
    controller.reset(ref.pose[0])
    state = plant.state
    for k in range(n):
        tau = controller.compute(state.q_active, state.dq_active, ref.q[k], ref.dq[k],
                                 ref.ddq[k])
        q_log[k], tau_log[k] = state.q_active, tau
        if k < n - 1:
            state = plant.step(tau, dt)
    elapsed = timeit.default_timer() - start
    return float(ref.time[-1]) / elapsed


def warm_up() -> float:
    """Compile (or load from numba's cache) every kernel of the fast path; return seconds.

    CI runs this before the tests so that no test pays the first compilation (~5 s cold)."""
    from ..control import ComputedTorque, HybridSlidingMode, NeuralGainTuning
    from ..sim.simulation import simulate
    from ..sim.trajectory import circle

    start = timeit.default_timer()
    robot = Robot.from_profile("paper")
    pose = robot.params.nominal_pose
    q_active = robot.inverse_kinematics(pose)
    robot.terms(q_active, np.ones(3), pose)
    robot.forward_kinematics(q_active, pose)
    simulate(robot, ComputedTorque(robot), circle(), duration=0.01)  # CTC law + compiled loop
    for kind in (HybridSlidingMode, NeuralGainTuning):  # the fused laws
        controller = kind(robot)
        controller.reset(pose)
        controller.compute(q_active, np.zeros(3), q_active, np.zeros(3), np.zeros(3))
    return timeit.default_timer() - start


def import_and_first_call() -> float:
    """Seconds from a fresh interpreter's `import rrr_pin` to the first `Robot.terms` result
    (run twice; the second, with a warm cache, is returned)."""
    code = (
        "import time; t = time.perf_counter(); import rrr_pin; "
        "r = rrr_pin.Robot.from_profile('paper'); p = r.params.nominal_pose; "
        "r.terms(r.inverse_kinematics(p), [0.1, 0.2, 0.3], p); "
        "print(time.perf_counter() - t)"
    )
    seconds = []
    for _ in range(2):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True)
        seconds.append(float(out.stdout.strip().splitlines()[-1]))
    return seconds[-1]


def reproduce_seconds() -> float:
    """Wall time [s] of `rrr-pin reproduce` in a fresh interpreter, into a temporary folder."""
    import tempfile

    with tempfile.TemporaryDirectory() as out:
        start = timeit.default_timer()
        subprocess.run([sys.executable, "-m", "rrr_pin.cli", "reproduce", "--out", out],
                       check=True, capture_output=True)
        return timeit.default_timer() - start


def run(rounds: int = 15, studies: bool = True, reproduce: bool = False,
        robot: Robot | None = None) -> list[Row]:
    """Return the table rows: per-call medians with ratios, then studies and import time."""
    robot = Robot.from_profile("paper") if robot is None else robot
    cases, goals = control_cases(robot)
    samples = interleaved_samples(cases, rounds=rounds)
    base = samples[BASELINE]
    # the ratio is the median of per-round ratios: load drifts between rounds cancel
    rows = [
        Row(name, 1e6 * statistics.median(t), "us",
            statistics.median(a / b for a, b in zip(t, base, strict=True)), goals.get(name, ""))
        for name, t in samples.items()
    ]  # fmt: skip
    if studies:
        rows.append(Row("circle 6.3 s, 1 kHz, RK4: rrr_pin.sim.simulation, CTC (compiled loop)",
                        _rrr_pin_circle(robot), "x RT", goal=">= 200x RT and > MuJoCo"))
        rows.append(Row("same, simulate's Python loop (fast Robot.terms per RK4 stage)",
                        _rrr_pin_circle(robot, python_loop=True), "x RT"))
        for law, kind in (("smc", "HybridSlidingMode"), ("nn", "NeuralGainTuning")):
            rows.append(Row(f"same circle, {kind} (compiled loop)",
                            _rrr_pin_circle(robot, law=law), "x RT", goal=">= 200x RT"))
            rows.append(Row(f"same {kind}, simulate's Python loop (fused law)",
                            _rrr_pin_circle(robot, python_loop=True, law=law), "x RT"))
        name = "same CTC, MuJoCo plant (MujocoPlant.step, RK4, 0.25 ms)"
        try:
            rows.append(Row(name, _mujoco_circle(robot), "x RT"))
        except (ImportError, RrrPinError) as exc:  # mujoco missing or the model rejected
            rows.append(Row(name, float("nan"), "x RT", goal=f"not run: {exc}"))
    if reproduce:
        rows.append(Row("rrr-pin reproduce (the full study)", reproduce_seconds(), "s",
                        goal="< 60 s"))
    rows.append(Row("import rrr_pin + first Robot.terms (warm cache)", import_and_first_call(),
                    "s", goal="< 1.5 s"))
    return rows


def format_table(rows: list[Row]) -> str:
    """Return the rows as a Markdown table."""
    lines = ["| case | value | ratio to constraintDynamics | goal |", "|---|---:|---:|---|"]
    for r in rows:
        value = f"{r.value:.2f} {r.unit}" if r.unit == "us" else f"{r.value:.3g} {r.unit}"
        ratio = "" if r.ratio is None else f"{r.ratio:.2f}x"
        lines.append(f"| {r.name} | {value} | {ratio} | {r.goal} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    """`python -m rrr_pin.cli.bench [--quick] [--no-studies] [--json FILE]`."""
    import argparse

    parser = argparse.ArgumentParser(prog="rrr-pin bench", description=__doc__.splitlines()[0])
    add_arguments(parser)
    return run_cli(parser.parse_args(argv))


def add_arguments(parser) -> None:
    """Declare the flags of `rrr-pin bench` on `parser`."""
    parser.add_argument("--quick", action="store_true", help="5 rounds instead of 15")
    parser.add_argument("--no-studies", action="store_true",
                        help="per-call rows only (skip the circle simulations)")
    parser.add_argument("--reproduce", action="store_true",
                        help="also time `rrr-pin reproduce` (the full study, tens of seconds)")
    parser.add_argument("--json", metavar="FILE", help="also write the rows as JSON")
    parser.add_argument("--sweep", action="store_true",
                        help="also the sweep rows of benchmarks/bench_sweep.py (1 vs 2 Dask "
                        "workers, client memory of 10,000 rollouts; minutes)")
    parser.add_argument("--warm-up", action="store_true",
                        help="only compile/load the numba kernels (CI runs it before pytest)")


def sweep_benchmark():
    """Return the benchmarks/bench_sweep.py module of this source checkout."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[3] / "benchmarks" / "bench_sweep.py"
    if not path.exists():
        raise RrrPinError(f"--sweep needs a source checkout: {path} does not exist")
    spec = importlib.util.spec_from_file_location("bench_sweep", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run_cli(args) -> int:
    """Run the benchmark for parsed `args` and print the table."""
    if args.warm_up:
        print(f"numba kernels ready in {warm_up():.2f} s")
        return 0
    rows = run(rounds=5 if args.quick else 15, studies=not args.no_studies,
               reproduce=args.reproduce)
    if getattr(args, "sweep", False):
        rows += [Row(**r) for r in sweep_benchmark().rows(args.quick)]
    print(format_table(rows))
    if args.json:
        with open(args.json, "w") as f:
            json.dump([asdict(r) for r in rows], f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
