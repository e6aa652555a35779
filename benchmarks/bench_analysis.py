"""Mechanism-analysis benchmark: closed-form assembly modes and grid maps.

    .venv/bin/python benchmarks/bench_analysis.py [--quick] [--json FILE]

prints a Markdown table. Per-call rows are medians over interleaved rounds
(`rrr_pin.cli.bench.interleaved_samples`) and quoted as the median of per-round ratios to one
`pin.constraintDynamics` call on the closed 3-RRR at the nominal state, timed in the same
rounds, as `rrr-pin bench` does. `rows(quick)` returns the rows as dicts with the fields of
`rrr_pin.cli.bench.Row`, so that `rrr-pin bench` can append them.

The maps run on an explicit 200 x 200 grid over the reachable box at phi = 0 (40,000 poses).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys

import numpy as np

from rrr_pin import Robot
from rrr_pin.analysis import assembly_modes, index_map, trace_type2_locus, working_modes
from rrr_pin.analysis.grid import PlaneGrid, plane_grid
from rrr_pin.analysis.indices import INDICES
from rrr_pin.cli.bench import BASELINE, Row, format_table, interleaved_samples


def _grid_200(params) -> PlaneGrid:
    box = plane_grid(params, 0.0, 200)
    return PlaneGrid(np.linspace(box.x[0], box.x[-1], 200), np.linspace(box.y[0], box.y[-1], 200))


def cases(robot: Robot) -> dict:
    """The zero-argument callables to time, the baseline first."""
    pose = robot.params.nominal_pose
    q_active = robot.inverse_kinematics(pose)
    q = robot.configuration(q_active, pose)
    v = robot.velocity(q_active, np.array([0.5, -0.3, 0.2]), pose)
    solve, tau = robot.closures.constraint_dynamics(), np.zeros(robot.model.nv)
    # angles with 6 and with 2 assembly modes, a little off the nominal pose so that the
    # Newton run that names the nominal mode iterates
    six = robot.inverse_kinematics(pose + [0.02, 0.0, -0.2])
    two = robot.inverse_kinematics(pose + [0.01, -0.01, 0.1])
    grid = _grid_200(robot.params)
    table = {
        BASELINE: lambda: solve(q, v, tau),
        "Robot.assembly_modes, 6 modes (nominal one by the compiled FK)": lambda: (
            robot.assembly_modes(six)),
        "analysis.assembly_modes(params), same angles (nominal one by the numpy FK)": lambda: (
            assembly_modes(robot.params, six)),
        "Robot.assembly_modes, 2 modes": lambda: robot.assembly_modes(two),
        "Robot.working_modes (8 IK branches)": lambda: working_modes(robot, pose),
    }
    for name in INDICES:
        table[f"index map '{name}', 200 x 200 grid"] = (
            lambda name=name: index_map(robot, 0.0, name, grid=grid))
    table["Type II locus traced and refined, resolution 300"] = lambda: trace_type2_locus(
        robot, 0.0, resolution=300)
    return table


def rows(quick: bool = False) -> list[dict]:
    """Return the table rows as dicts (name, value [us], unit, ratio, goal)."""
    robot = Robot.from_profile("paper")
    robot.forward_kinematics(robot.inverse_kinematics(robot.params.nominal_pose))  # numba cache
    samples = interleaved_samples(cases(robot), rounds=5 if quick else 15)
    base = samples[BASELINE]
    out = []
    for name, times in samples.items():
        ratio = statistics.median(a / b for a, b in zip(times, base, strict=True))
        goal = "well under 1 s" if name.startswith("index map") else ""
        out.append(dict(name=name, value=1e6 * statistics.median(times), unit="us",
                        ratio=ratio, goal=goal))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="5 rounds instead of 15")
    parser.add_argument("--json", help="also write the rows to this JSON file")
    args = parser.parse_args(argv)
    table = rows(args.quick)
    print(format_table([Row(**r) for r in table]))
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(table, handle, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
