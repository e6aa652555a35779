"""The REPORT's "distance from trouble" section against independent checks."""

import numpy as np
import pytest
from scipy.optimize import brentq

from rrr_pin.analysis import trace_type2_locus
from rrr_pin.model import kinematics
from rrr_pin.sim.trajectory import circle
from rrr_pin.study.margins import margins_section, task_margins


def _det_a(params, pose):
    """det A at `pose` on the params' working mode (A dX = B dtheta, kinematics' convention),
    and the smallest |sin beta_i| (0 on the Type I locus, where the branch itself changes)."""
    q_active = kinematics.inverse_kinematics(params, pose)
    beta = kinematics.passive_angles(params, q_active, pose)
    det = np.linalg.det(kinematics.velocity_jacobians(params, q_active, pose)[0])
    return det, np.abs(np.sin(beta)).min()


@pytest.fixture(scope="module")
def rows():
    return task_margins(samples=16)


def test_the_section_prints_the_margins_it_computed(rows):
    lines = margins_section(samples=16)
    table = [line for line in lines if line.startswith("| circle") or line.startswith("| line")]
    assert len(table) == 2
    for line, (_, _, margins) in zip(table, rows, strict=True):
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert float(cells[5]) == pytest.approx(1e3 * margins.type2_distance.min(), abs=0.05)
        assert float(cells[6]) == pytest.approx(margins.condition.max(), abs=0.005)


def test_the_nearest_type2_singularity_is_where_the_section_says(rows, paper_robot):
    """Walking from the closest sample of the circle straight towards the nearest point of
    the traced locus, det A first vanishes (brentq, independent of the tracer) at the
    distance the section reports, with the limbs far from a Type I (serial) configuration."""
    params = paper_robot.params
    _, _, margins = rows[0]
    path = circle()
    poses = np.asarray(path(np.linspace(0.0, path.duration, 16))[0])
    k = int(np.argmin(margins.type2_distance))
    d = margins.type2_distance[k]
    points = np.vstack(trace_type2_locus(paper_robot, 0.0, "+++").curves)
    target = points[np.argmin(np.linalg.norm(points - poses[k][:2], axis=1))]
    direction = np.append((target - poses[k][:2]) / np.linalg.norm(target - poses[k][:2]), 0.0)

    def det_along(radius):
        return _det_a(params, poses[k] + radius * direction)[0]

    radii = np.linspace(0.0, 1.02 * d, 400)
    signs = np.sign([det_along(r) for r in radii])
    first = int(np.argmax(signs != signs[0]))
    assert first > 0  # it does change sign on the way
    root = brentq(det_along, radii[first - 1], radii[first], xtol=1e-12)
    assert root == pytest.approx(d, rel=1e-3)
    assert _det_a(params, poses[k] + root * direction)[1] > 0.03  # not a serial singularity
    assert 0.02 < d < 0.05  # [m]: the paper's circle keeps a few centimetres of margin
