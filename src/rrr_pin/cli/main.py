"""`rrr-pin` command line: parses flags, calls the library, prints results.

Each subcommand is one `_add_<name>(subparsers)` function that declares its flags and sets
`handler`; `main` registers them all in `_SUBCOMMANDS`.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np


def _robot(args):
    from ..model.params import RobotParams
    from ..model.robot import Robot

    if getattr(args, "params", None):
        return Robot(RobotParams.load(args.params))
    return Robot.from_profile(args.profile)


def _add_profile(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--profile", choices=("paper", "prototype"), default="paper",
                        help="parameter profile (default: paper, Table 1)")
    parser.add_argument("--params", metavar="FILE",
                        help="parameters from a TOML/JSON file (overrides --profile)")


# info -----------------------------------------------------------------------------------
def _info(args) -> int:
    robot = _robot(args)
    p = robot.params
    pose = p.nominal_pose if args.pose is None else np.array(args.pose, dtype=float)
    q_active = robot.inverse_kinematics(pose)
    M_hat = robot.mass_matrix(q_active, pose)
    measure = robot.singularity(q_active, pose)
    np.set_printoptions(precision=6, suppress=False)
    print(f"rrr_pin model '{p.name}': 3-RRR planar parallel manipulator")
    print(f"  base side {p.base_side:g} m; active link {p.active.length:g} m, "
          f"{p.active.mass:g} kg, Iz {p.active.inertia_z:.4g} kg m^2")
    print(f"  distal link {p.distal.length:g} m, {p.distal.mass:g} kg, "
          f"Iz {p.distal.inertia_z:.4g} kg m^2")
    print(f"  platform circumradius {p.platform.circumradius:g} m, {p.platform.mass:g} kg, "
          f"Iz {p.platform.inertia_z:.4g} kg m^2; working mode {p.working_mode}")
    print(f"  Pinocchio tree: {robot.model.nq} joints "
          f"({', '.join(robot.model.names[1:])}), 3 loop closures (6 equations)")
    print(f"pose (x, y, phi) = {pose} [m, m, rad]")
    print(f"  IK theta = {np.degrees(q_active).round(2)} deg")
    print(f"  singularity measures: serial {measure.serial:.3f}, parallel {measure.parallel:.3f} "
          f"(singular below {measure.threshold:g})")
    print("  M_hat [kg m^2] =")
    print("   " + str(M_hat).replace("\n", "\n   "))
    print(f"  eigenvalues {np.linalg.eigvalsh(M_hat)}")
    return 0


def _add_info(sub) -> None:
    parser = sub.add_parser("info", help="model summary, nominal-pose IK and M_hat")
    _add_profile(parser)
    parser.add_argument("--pose", type=float, nargs=3, metavar=("X", "Y", "PHI"),
                        help="pose [m m rad] (default: the profile's nominal pose)")
    parser.set_defaults(handler=_info)


# urdf / mjcf ----------------------------------------------------------------------------
def _write_model(args) -> int:
    if args.format == "urdf":
        from ..model.urdf import urdf_string as to_text
    else:
        from ..interop.mjcf import mjcf_string as to_text

    text = to_text(_robot(args).params)
    if args.output in (None, "-"):
        sys.stdout.write(text)
    else:
        with open(args.output, "w") as f:
            f.write(text)
        print(f"wrote {args.output}", file=sys.stderr)
    return 0


def _add_model_file(sub, name: str, help: str) -> None:
    parser = sub.add_parser(name, help=help)
    _add_profile(parser)
    parser.add_argument("-o", "--output", metavar="FILE", help="output file (default: stdout)")
    parser.set_defaults(handler=_write_model, format=name)


def _add_urdf(sub) -> None:
    _add_model_file(sub, "urdf", "write the URDF of a profile")


def _add_mjcf(sub) -> None:
    _add_model_file(sub, "mjcf", "write the MJCF (MuJoCo) of a profile, loops closed")


# view -----------------------------------------------------------------------------------
def _view_motion(args, robot):
    """The motion `rrr-pin view` plays: a saved result, a simulation, or the reference."""
    from ..sim import trajectory
    from ..viewer.playback import Playback

    if args.result is not None:
        return Playback.load(args.result)
    path = getattr(trajectory, args.trajectory)()
    if args.controller is None:  # the desired motion itself, through the IK
        times = trajectory.time_grid(path.duration, 60.0)
        return Playback.from_reference(trajectory.sample(robot, path, times))
    from ..control import CONTROLLERS
    from ..sim.simulation import simulate

    print(f"simulating {args.controller} on the {args.trajectory} at {args.rate:g} Hz ...",
          file=sys.stderr, flush=True)
    result = simulate(robot, CONTROLLERS[args.controller](robot), path,
                      control_rate=args.rate)
    return Playback.from_result(result)


def _view(args) -> int:
    import time
    import webbrowser

    from ..viewer.viewer import Viewer, _positive

    # refused before a server is started (and before a simulation is run)
    _positive("speed", args.speed)
    if args.duration is not None:
        _positive("duration", args.duration, allow_zero=True)
    robot = _robot(args)
    # a simulation takes a while: the page can be opened meanwhile
    motion = None if args.controller else _view_motion(args, robot)
    with Viewer(robot, host=args.host, port=args.port) as viewer:
        print(viewer.url, flush=True)
        if motion is None:
            motion = _view_motion(args, robot)
        viewer.record(motion, speed=args.speed, play=False)  # scrub it in the browser
        if args.html is not None:
            viewer.static_html(args.html)
            print(f"wrote {args.html}", file=sys.stderr)
        if args.open:
            webbrowser.open(viewer.url, new=2)
        until = "Ctrl-C" if args.duration is None else f"{args.duration:g} s or Ctrl-C"
        print(f"playing {motion.duration:g} s of motion in a loop until {until}",
              file=sys.stderr, flush=True)
        start = time.monotonic()
        viewer.play(motion, speed=args.speed, loop=True, duration=args.duration)
        print(f"stopped after {time.monotonic() - start:.1f} s", file=sys.stderr)
    return 0


def _add_view(sub) -> None:
    parser = sub.add_parser(
        "view", help="show the robot moving in the Meshcat web viewer",
        description="Serve the Meshcat viewer on 127.0.0.1 (unless --host), print its URL on "
        "its own line, play the motion in a loop until Ctrl-C or --duration, then stop the "
        "server. Without --result or --controller it plays the reference trajectory.")
    _add_profile(parser)
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--result", metavar="FILE",
                        help="a saved simulation result (.npz: time, q_a, pose, pose_desired)")
    source.add_argument("--controller", choices=("ctc", "smc", "nn"),
                        help="simulate this controller on --trajectory")
    parser.add_argument("--trajectory", choices=("circle", "line"), default="circle",
                        help="trajectory to simulate or show (default: the paper's circle)")
    parser.add_argument("--rate", type=float, default=1000.0, metavar="HZ",
                        help="control rate of the simulation (default 1000 Hz, the paper's)")
    parser.add_argument("--duration", type=float, metavar="S",
                        help="stop after S seconds of wall-clock time (default: until Ctrl-C)")
    parser.add_argument("--speed", type=float, default=1.0, help="playback speed (default 1)")
    parser.add_argument("--html", metavar="FILE",
                        help="also write the scene and its animation as a static HTML file")
    parser.add_argument("--open", action="store_true", help="open the page in a web browser")
    parser.add_argument("--host", default="127.0.0.1",
                        help="address to serve the page on (default 127.0.0.1: this machine "
                        "only; 0.0.0.0 serves the network)")
    parser.add_argument("--port", type=int, help="web port (default: first free from 7000)")
    parser.set_defaults(handler=_view)


# check-urdf -----------------------------------------------------------------------------
def _check_urdf(args) -> int:
    from ..interop.urdf_lint import check_urdf

    findings = check_urdf(args.file)
    for finding in findings:
        print(f"{args.file}: {finding}")
    if findings:
        print(f"{len(findings)} finding(s)", file=sys.stderr)
        return 1
    print(f"{args.file}: no findings", file=sys.stderr)
    return 0


def _add_check_urdf(sub) -> None:
    parser = sub.add_parser(
        "check-urdf", help="lint a URDF for what breaks other tools (exit 1 with findings)")
    parser.add_argument("file", metavar="FILE", help="the URDF file")
    parser.set_defaults(handler=_check_urdf)


# simulate / reproduce ---------------------------------------------------------------
def _simulate(args) -> int:
    import json
    from pathlib import Path

    from ..errors import UnreachablePose
    from ..sim.scenario import Scenario, run
    from ..study import plots

    gains = {"kp0": 500.0, "kv0": 50.0} if (args.controller == "nn"
                                           and args.disturbance != "none") else {}
    scenario = Scenario(controller=args.controller, profile=args.profile,
                        trajectory=args.trajectory, disturbance=args.disturbance,
                        seed=args.seed, model_error=args.model_error,
                        initial_error=args.initial_error, duration=args.duration,
                        control_rate=args.rate, substeps=args.substeps,
                        torque_limit=args.torque_limit, gains=gains)
    model_params = None
    if args.params:
        from ..model.params import RobotParams

        model_params = RobotParams.load(args.params)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    where = f"params {args.params!r}" if args.params else f"profile {args.profile!r}"
    print(f"simulating {scenario.label} with {args.controller.upper()} on {where} ...")
    try:
        result, metric = run(scenario, progress=_progress_printer(), model_params=model_params)
    except UnreachablePose as exc:
        if not args.params and args.trajectory == "line" and args.profile != "prototype":
            exc.args = (f"{exc} (the line P1 -> P2 lies in the prototype's workspace: use "
                        "--profile prototype)",)
        if not args.params and args.trajectory == "circle" and args.profile != "paper":
            exc.args = (f"{exc} (the paper's circle lies in the paper profile's workspace: "
                        "use --profile paper)",)
        raise
    result.save(out / "result.npz")
    (out / "metrics.json").write_text(json.dumps(metric, indent=2, allow_nan=False) + "\n")
    for quantity, make in plots.FIGURES.items():
        plots.save(make({args.controller: result}, f"{scenario.label}: {quantity}"),
                   out / f"{quantity}.png")
    print(f"RMS joint error {metric['rms_joint_error_rad']:.4g} rad, max "
          f"{metric['max_joint_error_rad']:.4g} rad; RMS pose error "
          f"{metric['rms_pose_error_m']:.4g} m; max |tau| {metric['max_abs_torque_Nm']:.4g} N m")
    print(f"wrote {out}/metrics.json, result.npz and {len(plots.FIGURES)} figures")
    return 0


def _progress_printer():
    def show(fraction):
        sys.stderr.write(f"\r  {100 * fraction:5.1f} %")
        if fraction >= 1.0:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return show


def _add_simulate(sub) -> None:
    from ..control import CONTROLLERS
    from ..sim.scenario import TRAJECTORIES
    from ..sim.simulation import DISTURBANCES

    parser = sub.add_parser("simulate", help="one closed-loop run: metrics.json and figures")
    _add_profile(parser)
    parser.add_argument("--controller", choices=tuple(CONTROLLERS), default="nn")
    parser.add_argument("--trajectory", choices=tuple(TRAJECTORIES), default="circle")
    parser.add_argument("--disturbance", choices=tuple(DISTURBANCES), default="none")
    parser.add_argument("--seed", type=int, default=0, help="disturbance seed")
    parser.add_argument("--model-error", type=float, default=0.0, metavar="FRACTION",
                        help="plant masses and inertias x (1 + FRACTION) vs the model")
    parser.add_argument("--initial-error", type=float, default=0.0, metavar="RAD",
                        help="initial joint error on every joint [rad]")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="simulated time [s] (default: the trajectory's)")
    parser.add_argument("--rate", type=float, default=1000.0, metavar="HZ",
                        help="control rate [Hz]")
    parser.add_argument("--substeps", type=int, default=1, metavar="N",
                        help="RK4 steps per control period (default 1)")
    parser.add_argument("--torque-limit", type=float, default=None, metavar="NM",
                        help="stop the run when |tau| exceeds this [N m] (default: no limit)")
    parser.add_argument("--out", default="out", metavar="DIR", help="output folder")
    parser.set_defaults(handler=_simulate)


def _reproduce(args) -> int:
    from ..study.paper import reproduce

    reproduce(args.out, duration=args.duration)
    return 0


def _add_reproduce(sub) -> None:
    parser = sub.add_parser("reproduce", help="the paper's study: figures and REPORT.md")
    parser.add_argument("--out", default="results", metavar="DIR", help="output folder")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="simulated time per run [s] (default: the paper's 6.3 s)")
    parser.set_defaults(handler=_reproduce)


# sweep ----------------------------------------------------------------------------------
def _sweep(args) -> int:
    from ..sweep.config import SweepConfig
    from ..sweep.report import write_report
    from ..sweep.run import run_sweep

    config = SweepConfig.load(args.config)
    where = args.scheduler or ("this process" if args.workers == 0 else
                               f"a local Dask cluster of {args.workers or 'all'} workers")
    print(f"sweep {config.name!r}: {len(config.plan)} rollouts on {where} -> {args.out}",
          file=sys.stderr, flush=True)
    outcome = run_sweep(config, args.out, workers=args.workers, scheduler=args.scheduler,
                        resume=args.resume, progress=not args.no_progress)
    print(f"{outcome.ran} rollouts run ({outcome.skipped} already done) in "
          f"{outcome.elapsed_s:.1f} s, {outcome.rate:.2f} rollouts/s; {outcome.failed} of "
          f"{outcome.total} failed; wrote {outcome.results_path}", file=sys.stderr)
    if not args.no_report:
        print(f"wrote {write_report(args.out, config.name)}", file=sys.stderr)
    return 0


def _add_sweep(sub) -> None:
    parser = sub.add_parser(
        "sweep", help="Monte Carlo / gain sweep of rollouts on Dask, results to Parquet",
        description="Run every rollout of a sweep file (design x controllers x gains x "
        "seeds) on all local cores, or on an existing Dask cluster with --scheduler; rows "
        "stream to DIR/rows/ and DIR/results.parquet, then DIR/SWEEP.md summarises them.")
    parser.add_argument("--config", required=True, metavar="FILE",
                        help="sweep TOML file (see examples/sweep_small.toml)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="local worker processes (default: one a core; 0: serial, "
                        "no Dask)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="existing Dask scheduler, e.g. tcp://host:8786 (its workers "
                        "need rrr_pin installed)")
    parser.add_argument("--resume", action="store_true",
                        help="complete an interrupted sweep in DIR without redoing its rows")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-report", action="store_true",
                        help="skip summary.csv, the plots and SWEEP.md")
    parser.set_defaults(handler=_sweep)


# servo ----------------------------------------------------------------------------------
def _servo(args) -> int:
    from contextlib import ExitStack

    from ..servo.calibration import DEFAULT_CALIBRATION, Calibration
    from ..servo.link import ServoLink
    from ..servo.mirror import mirror, plan_mirroring
    from ..sim import trajectory

    if args.port is None and not args.dry_run:
        raise ValueError("--port PORT is needed (e.g. /dev/ttyACM0), or --dry-run")
    if not 0 <= args.watchdog <= 60000:
        raise ValueError(f"--watchdog must be 0 (off) to 60000 ms, got {args.watchdog}")
    for flag, value in (("--settle", args.settle), ("--boot-wait", args.boot_wait)):
        if not (np.isfinite(value) and value >= 0):  # before the port is opened
            raise ValueError(f"{flag} must be a finite number of seconds >= 0, got {value:g}")
    if not (np.isfinite(args.timeout) and args.timeout > 0):
        raise ValueError(f"--timeout must be a finite number of seconds > 0, "
                         f"got {args.timeout:g}")
    robot = _robot(args)
    calibration = Calibration.load(args.calibration or DEFAULT_CALIBRATION)
    if calibration.profile != robot.params.name:
        print(f"warning: the calibration is for profile {calibration.profile!r}, the robot is "
              f"{robot.params.name!r}", file=sys.stderr)
    plan = plan_mirroring(robot, getattr(trajectory, args.trajectory)(), calibration,
                          rate_hz=args.rate, speed_deg_s=args.max_speed)
    print(f"{args.trajectory}: {len(plan.time)} samples over {plan.duration:g} s at "
          f"{plan.rate_hz:g} Hz; peak joint speed {plan.peak_speed_deg_s.max():.3g} deg/s "
          f"(board limit {plan.speed_deg_s:g} deg/s)", file=sys.stderr, flush=True)
    with ExitStack() as stack:
        viewer = None
        if args.view:
            from ..viewer.viewer import Viewer

            viewer = stack.enter_context(Viewer(robot))
            print(viewer.url, flush=True)
        link = None
        if not args.dry_run:
            link = stack.enter_context(ServoLink.open(args.port, timeout=args.timeout,
                                                      boot_wait=args.boot_wait))
            print(f"{args.port}: {link.firmware}", file=sys.stderr, flush=True)
        record = mirror(plan, link, viewer=viewer, log_path=args.log,
                        progress=None if args.dry_run else _progress_printer(),
                        echo=print if args.dry_run else None, settle_s=args.settle,
                        watchdog_ms=args.watchdog)
    end_deg = np.degrees(plan.q_active[-1]).round(2)
    if record.final is None:
        print(f"dry run: {len(plan.time)} commands, ending at theta = {end_deg} deg",
              file=sys.stderr)
    else:
        reached = np.degrees(calibration.joint_angles(record.final.outputs_us)).round(2)
        print(f"servos at {record.final.outputs_us} us = {reached} deg (commanded {end_deg} "
              f"deg); {record.late} samples late", file=sys.stderr)
    if args.log:
        print(f"wrote {args.log}", file=sys.stderr)
    return 0


def _add_servo(sub) -> None:
    parser = sub.add_parser(
        "servo", help="mirror a trajectory onto the prototype's three servos (Arduino UNO)",
        description="Stream the IK of a trajectory to the rrr_servo firmware (firmware/) at a "
        "fixed rate, one command in flight; every sample is checked against the calibration "
        "before anything is sent. Ctrl-C holds the servos where they are.")
    parser.add_argument("--profile", choices=("paper", "prototype"), default="prototype",
                        help="parameter profile (default: prototype, Table 1 x 0.7)")
    parser.add_argument("--params", metavar="FILE",
                        help="parameters from a TOML/JSON file (overrides --profile)")
    parser.add_argument("--port", metavar="PORT", help="serial port of the UNO, e.g. "
                        "/dev/ttyACM0 (or the PTY printed by firmware/sim's rrr_sim)")
    parser.add_argument("--trajectory", choices=("line", "circle"), default="line",
                        help="trajectory to mirror (default: the prototype's line P1 -> P2)")
    parser.add_argument("--dry-run", action="store_true",
                        help="print the commands instead of sending them (no port needed)")
    parser.add_argument("--view", action="store_true",
                        help="play the same motion in the Meshcat viewer, in step")
    parser.add_argument("--calibration", metavar="FILE",
                        help="servo calibration TOML (default: the shipped prototype one)")
    parser.add_argument("--rate", type=float, default=50.0, metavar="HZ",
                        help="samples per second (default 50, one per 20 ms servo frame)")
    parser.add_argument("--max-speed", type=float, default=60.0, metavar="DEG_S",
                        help="the board's rate limit (default 60 deg/s = 10 rpm)")
    parser.add_argument("--watchdog", type=int, default=1000, metavar="MS",
                        help="the board holds the servos after MS without a command "
                        "(default 1000; 0: never)")
    parser.add_argument("--log", metavar="FILE", default="servo_log.csv",
                        help="CSV of commanded vs acknowledged angles (default servo_log.csv)")
    parser.add_argument("--timeout", type=float, default=0.5, metavar="S",
                        help="reply timeout (default 0.5 s)")
    parser.add_argument("--boot-wait", type=float, default=2.0, metavar="S",
                        help="wait after opening the port: a UNO resets then (default 2 s)")
    parser.add_argument("--settle", type=float, default=1.0, metavar="S",
                        help="pause at the start pose before streaming (default 1 s)")
    parser.set_defaults(handler=_servo)


# bench ----------------------------------------------------------------------------------
def _bench(args) -> int:
    from .bench import run_cli

    return run_cli(args)


def _add_bench(sub) -> None:
    from .bench import add_arguments

    parser = sub.add_parser("bench", help="timings as ratios to pin.constraintDynamics (issue 6)")
    add_arguments(parser)
    parser.set_defaults(handler=_bench)


_SUBCOMMANDS = [_add_info, _add_urdf, _add_simulate, _add_reproduce, _add_view, _add_mjcf,
                _add_check_urdf, _add_sweep, _add_servo, _add_bench]


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of `rrr-pin`."""
    parser = argparse.ArgumentParser(
        prog="rrr-pin",
        description="3-RRR planar parallel manipulator: model, control study, viewer, servos",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in _SUBCOMMANDS:
        add(sub)
    return parser


def main(argv=None) -> int:
    """Entry point of `rrr-pin`; returns the exit status."""
    from ..errors import RrrPinError

    args = build_parser().parse_args(argv)
    try:
        return args.handler(args) or 0
    except (RrrPinError, ValueError, OSError) as exc:
        print(f"rrr-pin {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"rrr-pin {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
