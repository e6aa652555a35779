"""What several `rrr-pin` subcommands share: the robot options and the progress line."""

from __future__ import annotations

import argparse
import sys


def add_profile_options(parser: argparse.ArgumentParser, default: str = "paper") -> None:
    """Declare `--profile` (one of `rrr_pin.model.params.PROFILES`) and `--params FILE`."""
    from ..model.params import PROFILES

    parser.add_argument("--profile", choices=PROFILES, default=default,
                        help=f"parameter profile (default: {default})")
    parser.add_argument("--params", metavar="FILE",
                        help="parameters from a TOML/JSON file (overrides --profile)")


def robot_from_args(args):
    """Return the `Robot` of `--params FILE` if given, else of `--profile`."""
    from ..model.params import RobotParams
    from ..model.robot import Robot

    if getattr(args, "params", None):
        return Robot(RobotParams.load(args.params))
    return Robot.from_profile(args.profile)


def progress_printer():
    """Return a callable(fraction) that redraws "  42.0 %" on stderr, ending the line at 1."""

    def show(fraction: float) -> None:
        sys.stderr.write(f"\r  {100 * fraction:5.1f} %")
        if fraction >= 1.0:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return show
