"""`rrr-pin` command line: parses flags, calls the library, prints results.

Each subcommand is one `_add_<name>(subparsers)` function that declares its flags and sets
`handler`; `main` registers them all in `_SUBCOMMANDS`.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np


def _robot(args):
    from .params import RobotParams
    from .robot import Robot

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


# urdf -----------------------------------------------------------------------------------
def _urdf(args) -> int:
    from .urdf import urdf_string

    text = urdf_string(_robot(args).params)
    if args.output in (None, "-"):
        sys.stdout.write(text)
    else:
        with open(args.output, "w") as f:
            f.write(text)
        print(f"wrote {args.output}", file=sys.stderr)
    return 0


def _add_urdf(sub) -> None:
    parser = sub.add_parser("urdf", help="write the URDF of a profile")
    _add_profile(parser)
    parser.add_argument("-o", "--output", metavar="FILE", help="output file (default: stdout)")
    parser.set_defaults(handler=_urdf)


_SUBCOMMANDS = [_add_info, _add_urdf]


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
    from .errors import RrrPinError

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
