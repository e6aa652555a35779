"""The study's "distance from trouble" section: how far the paper's tasks stay from a second
assembly mode and from the parallel singularity, with the worst conditioning on the way."""

from __future__ import annotations

import numpy as np

from ..analysis import margins_report, trajectory_margins
from ..model.robot import Robot
from ..sim.trajectory import circle, line

SAMPLES = 64
"""Poses sampled along each task (the direct kinematics is solved in closed form at each)."""


def task_margins(samples: int = SAMPLES) -> list:
    """Return (task, profile, `TrajectoryMargins`) for the paper's circle (23) on the paper
    profile and the straight line P1 -> P2 on the prototype."""
    rows = []
    for task, profile, path in (("circle (23)", "paper", circle()),
                                ("line P1 -> P2", "prototype", line())):
        poses = np.asarray(path(np.linspace(0.0, path.duration, samples))[0])
        rows.append((task, profile, trajectory_margins(Robot.from_profile(profile), poses)))
    return rows


def margins_section(samples: int = SAMPLES) -> list[str]:
    """Return the Markdown lines of the section for REPORT.md."""
    return margins_report(task_margins(samples))
