"""`rrr-pin simulate` (one closed-loop run) and `rrr-pin reproduce` (the paper's study)."""

from __future__ import annotations

import sys
from typing import Any

from ..atomic import write_text
from .common import Progress, add_out_option, add_profile_options, add_run_options, load_kernels


def _scenario(args):
    """The `Scenario` of the flags; the NN starts from the paper's gains for the case."""
    from ..control import CONTROLLERS, NeuralGainTuning, paper_initial_gains
    from ..sim.disturbance import DISTURBANCES
    from ..sim.scenario import Scenario

    disturbed = DISTURBANCES[args.disturbance] is not None
    neural = issubclass(CONTROLLERS[args.controller], NeuralGainTuning)
    return Scenario(controller=args.controller, profile=args.profile,
                    trajectory=args.trajectory, disturbance=args.disturbance,
                    seed=args.seed, model_error=args.model_error,
                    initial_error=args.initial_error, duration=args.duration,
                    control_rate=args.rate, substeps=args.substeps,
                    torque_limit=args.torque_limit, saturation=args.saturation,
                    measurement_noise=args.measurement_noise, encoder_bits=args.encoder_bits,
                    velocity=args.velocity, velocity_cutoff=args.velocity_cutoff,
                    gains=paper_initial_gains(disturbed) if neural else {})


def _workspace_hint(args) -> str:
    """Return a hint naming another profile that reaches the whole trajectory, or ""."""
    from ..errors import RrrPinError
    from ..model.params import PROFILES
    from ..model.robot import Robot
    from ..sim import trajectory
    from ..sim.scenario import TRAJECTORIES

    if args.params:  # a user's geometry: no profile to suggest
        return ""
    path: Any = TRAJECTORIES[args.trajectory]()
    times = trajectory.time_grid(args.duration or path.duration, args.rate)
    for name in PROFILES:
        if name == args.profile:
            continue
        try:
            trajectory.sample(Robot.from_profile(name), path, times)
        except RrrPinError:
            continue
        return (f" (the {name}'s {args.trajectory} lies in the {name} profile's workspace: "
                f"use --profile {name})")
    return ""


def _simulate(args) -> int:
    import json
    from pathlib import Path

    from ..errors import UnreachablePose
    from ..sim.scenario import run
    from ..study import plots

    scenario = _scenario(args)
    model_params = None
    if args.params:
        from ..model.params import RobotParams

        model_params = RobotParams.load(args.params)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    where = f"params {args.params!r}" if args.params else f"profile {args.profile!r}"
    print(f"simulating {scenario.label} with {args.controller.upper()} on {where} ...")
    load_kernels()
    try:
        result, metric = run(scenario, progress=Progress("simulate"), model_params=model_params)
    except UnreachablePose as exc:
        exc.args = (f"{exc}{_workspace_hint(args)}",)
        raise
    result.save(out / "result.npz")
    write_text(out / "metrics.json", json.dumps(metric, indent=2, allow_nan=False) + "\n")
    for quantity, make in plots.FIGURES.items():
        plots.save(make({args.controller: result}, f"{scenario.label}: {quantity}"),
                   out / f"{quantity}.png")
    print(f"RMS joint error {metric['rms_joint_error_rad']:.4g} rad, max "
          f"{metric['max_joint_error_rad']:.4g} rad; RMS pose error "
          f"{metric['rms_pose_error_m']:.4g} m; max |tau| {metric['max_abs_torque_Nm']:.4g} N m")
    if scenario.torque_limit is not None:
        print(f"{metric['saturated_steps']} control steps saturated at "
              f"{scenario.torque_limit:g} N m ({scenario.saturation})")
    print(f"wrote {out}/metrics.json, result.npz and {len(plots.FIGURES)} figures")
    return 0


def add_simulate(sub) -> None:
    """Declare `rrr-pin simulate`; its choices are the library's registries."""
    from ..sim.actuators import SATURATION_MODES
    from ..sim.sensors import DEFAULT_CUTOFF, VELOCITY_SOURCES

    parser = sub.add_parser(
        "simulate", help="one closed-loop run: metrics.json and figures",
        description="Simulate one controller on one trajectory (RK4 at the control rate, "
        "zero-order hold) and write DIR/metrics.json, DIR/result.npz and the figures.")
    add_profile_options(parser)
    add_run_options(parser, controller="nn", disturbance="none")
    parser.add_argument("--seed", type=int, default=0, help="disturbance seed")
    parser.add_argument("--model-error", type=float, default=0.0, metavar="FRACTION",
                        help="plant masses and inertias x (1 + FRACTION) vs the model")
    parser.add_argument("--initial-error", type=float, default=0.0, metavar="RAD",
                        help="initial joint error on every joint [rad]")
    parser.add_argument("--torque-limit", type=float, default=None, metavar="NM",
                        help="actuator torque limit [N m] (default: no limit)")
    parser.add_argument("--saturation", choices=SATURATION_MODES, default="stop",
                        help="above the limit: stop the run, or clip the torque and go on")
    parser.add_argument("--measurement-noise", type=float, default=0.0, metavar="RAD",
                        help="std of Gaussian noise on the measured joint angles [rad]")
    parser.add_argument("--encoder-bits", type=int, default=None, metavar="B",
                        help="quantise the measured angles on 2 pi / 2^B [rad]")
    parser.add_argument("--velocity", choices=VELOCITY_SOURCES, default="raw",
                        help="measured velocity: the plant's (raw), differences of the "
                             "measured angles, or those low-pass filtered")
    parser.add_argument("--velocity-cutoff", type=float, default=DEFAULT_CUTOFF, metavar="HZ",
                        help=f"cutoff of --velocity filtered [Hz] (default {DEFAULT_CUTOFF:g})")
    add_out_option(parser, "output folder", default="out")
    parser.set_defaults(handler=_simulate)


def _reproduce(args) -> int:
    from ..servo.calibration import Calibration
    from ..study.paper import reproduce

    calibration = Calibration.load()
    data = reproduce(args.out, duration=args.duration, seeds=args.seeds,
                     pulses=calibration.pulses_us)
    if data["failed"]:
        print(f"rrr-pin reproduce: {len(data['failed'])} run(s) failed (see REPORT.md): "
              + ", ".join(data["failed"][:5]), file=sys.stderr)
        return 1
    return 0


def add_reproduce(sub) -> None:
    """Declare `rrr-pin reproduce`."""
    from ..study.cases import DEFAULT_SEEDS

    parser = sub.add_parser(
        "reproduce", help="the paper's study: figures and REPORT.md",
        description="Run the paper's study (three controllers on the circle: the paper's "
        "scenarios with Monte Carlo seeds, ablations, actuators and sensors, the line "
        "experiment) and write the figures, metrics.json and REPORT.md into DIR.")
    add_out_option(parser, "output folder", default="results")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="simulated time per run [s] (default: the paper's 6.3 s)")
    parser.add_argument("--seeds", type=int, default=DEFAULT_SEEDS, metavar="N",
                        help=f"seeds per disturbed case (default {DEFAULT_SEEDS}); the "
                             "claims are judged on paired differences over them")
    parser.set_defaults(handler=_reproduce)
