"""`rrr-pin` command line: parses flags, calls the library, prints results.

Each command family is a module of this package (model, simulate, view, sweep, servo, bench)
with an `add_<name>(subparsers)` function per subcommand that declares its flags and sets
`handler`; `build_parser` registers them all.
"""

from __future__ import annotations

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of `rrr-pin`."""
    parser = argparse.ArgumentParser(
        prog="rrr-pin",
        description="3-RRR planar parallel manipulator: model, control study, viewer, servos",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in _subcommands():
        add(sub)
    return parser


def _subcommands() -> tuple:
    """The `add_<name>(subparsers)` functions, in the order `rrr-pin --help` lists them."""
    # imported on use: `import rrr_pin.cli` stays light, and `python -m rrr_pin.cli.bench`
    # does not find its module already imported
    from . import analysis, bench, model, servo, simulate, sweep, view

    return (model.add_info, model.add_urdf, simulate.add_simulate, simulate.add_reproduce,
            view.add_view, analysis.add_workspace, analysis.add_modes, model.add_mjcf,
            model.add_check_urdf, sweep.add_sweep, servo.add_servo, bench.add_bench)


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
