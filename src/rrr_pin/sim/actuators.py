"""Actuators with a torque limit: what a saturated command does to the run.

"clip" is what a real drive does: it delivers sign(tau) min(|tau|, limit) on each joint and
the run goes on; "stop" ends the run with `SimulationError("torque_limit")` at the first
command above the limit (a test rig's safety stop).
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInput
from .result import SimulationError

SATURATION_MODES = ("stop", "clip")
"""What a command above the torque limit does (see the module docstring)."""


def check_saturation(saturation: str, torque_limit) -> None:
    """Raise InvalidInput unless `saturation` is one of `SATURATION_MODES` (and "clip" has a
    `torque_limit` to clip at)."""
    if saturation not in SATURATION_MODES:
        raise InvalidInput("saturation", saturation, f"one of {', '.join(SATURATION_MODES)}")
    if saturation == "clip" and torque_limit is None:
        raise InvalidInput("torque_limit", None, "a positive torque [N m] to clip at "
                           "(saturation='clip')")


def apply_limit(tau: np.ndarray, torque_limit, saturation: str, t: float
                ) -> tuple[np.ndarray, bool]:
    """Return (the torque the actuators deliver [N m], whether the command saturated).

    Raises:
        SimulationError: saturation "stop" and |tau| above `torque_limit` [N m] at time t [s].
    """
    if torque_limit is None or np.max(np.abs(tau)) <= torque_limit:
        return tau, False
    if saturation == "stop":
        raise SimulationError(f"torque {np.round(tau, 3)} N m exceeds the limit "
                              f"{torque_limit:g} N m", t, "torque_limit")
    return np.clip(tau, -torque_limit, torque_limit), True
