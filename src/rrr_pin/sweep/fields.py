"""Sweep fields: the named error, the scenario fields a sweep may set, and the shared checks.

Row key (`rollout_key`): the first 16 hex digits of the SHA-256 of the scenario dict and
torque limit as canonical JSON, so a resumed sweep recognises finished rollouts whatever
their order; the numeric fields (`FLOAT_FIELDS`, torque limit) are floats first, so 0 and
0.0 are one rollout.
"""

from __future__ import annotations

import hashlib
import json

from ..errors import InvalidInput, RrrPinError, as_scalar

SCENARIO_FIELDS = ("profile", "trajectory", "disturbance", "model_error", "initial_error",
                   "duration", "control_rate", "substeps")
"""Scenario fields a sweep may fix ([scenario]) or vary ([grid] / [random])."""


class SweepConfigError(RrrPinError, ValueError):
    """A sweep configuration is invalid; the message names the field and what is allowed."""

    def __init__(self, field: str, message: str):
        self.field = field
        super().__init__(f"{field}: {message}")


FLOAT_FIELDS = ("model_error", "initial_error", "duration", "control_rate")
"""Scenario fields held as floats, so that 0 and 0.0 give one rollout and one row key."""


def normalise(fields_: dict) -> dict:
    """Return scenario fields with the numeric ones as float (bools and strings untouched)."""
    return {k: float(v) if k in FLOAT_FIELDS and _is_number(v) else v
            for k, v in fields_.items()}


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def scalar_field(field: str, value, **bounds):
    """`as_scalar(field, value, **bounds)` with its error as a SweepConfigError on `field`."""
    try:
        return as_scalar(field, value, **bounds)
    except InvalidInput as exc:
        raise SweepConfigError(field, f"expected {exc.expected}, got {value!r}") from None


def rollout_key(scenario: dict, torque_limit) -> str:
    """Return the row key of a rollout (16 hex digits)."""
    text = json.dumps({"scenario": scenario, "torque_limit": torque_limit}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def number_list(field, value, integer=False):
    """Return `value` if it is a non-empty list of numbers (integers), else raise."""
    kind = "integers" if integer else "numbers"
    if not isinstance(value, list) or not value or not all(
            isinstance(v, int if integer else (int, float)) and not isinstance(v, bool)
            for v in value):
        raise SweepConfigError(field, f"expected a non-empty list of {kind}, got {value!r}")
    return value


def table(field, value, allowed):
    """Return `value` if it is a table whose keys are all `allowed`, else raise."""
    if not isinstance(value, dict):
        raise SweepConfigError(field, f"expected a table, got {value!r}")
    unknown = sorted(set(value) - set(allowed))
    if unknown:
        raise SweepConfigError(f"{field}.{unknown[0]}", f"unknown key; allowed: "
                               f"{', '.join(sorted(allowed))}")
    return value


def check_scenario(field, fields_):
    """Return `Scenario(**fields_).to_dict()`, its error as a SweepConfigError on `field`."""
    from ..sim.scenario import Scenario

    try:
        return Scenario(**normalise(fields_)).to_dict()
    except InvalidInput as exc:
        raise SweepConfigError(field, str(exc)) from None

