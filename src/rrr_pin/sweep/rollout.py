"""One sweep rollout: a `Scenario` dict in, one row of metrics out, with a wall-clock limit.

A worker keeps its `Robot`s per (profile, model error) in `cached_robot`, and `simulate` keeps
the sampled references, so that a rollout costs little more than its compiled loop.
"""

from __future__ import annotations

import json
import time

import numpy as np

from ..errors import RrrPinError

METRIC_COLUMNS = ("rms_joint_error_rad", "max_joint_error_rad",
                  "max_joint_error_after_settling_rad", "rms_pose_error_m", "max_pose_error_m",
                  "max_orientation_error_rad", "max_abs_torque_Nm", "rms_torque_Nm")
"""Metrics of `rrr_pin.sim.metrics.metrics` kept per row (null when the rollout failed)."""
TIMING_COLUMNS = ("step_time_median_us", "step_time_p99_us", "wall_time_s")
"""Wall-clock columns: the only ones that differ between two runs of the same rollout."""

class RolloutTimeout(RrrPinError, RuntimeError):
    """A rollout ran past [sweep].rollout_timeout; its row gets status "timeout".

    Attributes:
        time: simulated time reached [s]. reason: "timeout".
    """

    reason = "timeout"

    def __init__(self, limit_s: float, fraction: float):
        self.limit_s, self.time = float(limit_s), None
        super().__init__(f"the rollout ran past its time limit of {limit_s:g} s (wall clock) "
                         f"at {100 * fraction:.0f} % of its run")


def _deadline(limit_s: float):
    """A `progress` callback that raises RolloutTimeout once `limit_s` [s] of wall time pass."""
    end = time.monotonic() + limit_s

    def check(fraction: float) -> None:
        if time.monotonic() > end:
            raise RolloutTimeout(limit_s, fraction)

    return check


def _status(exc) -> str:
    from ..errors import ForwardKinematicsError, SingularConfiguration, UnreachablePose

    for kind, status in ((SingularConfiguration, "singularity"),
                         (UnreachablePose, "unreachable"),
                         (ForwardKinematicsError, "fk_failed")):
        if isinstance(exc, kind):
            return status
    return getattr(exc, "reason", None) or ("linalg" if isinstance(exc, np.linalg.LinAlgError)
                                            else "error")


_ROBOTS: dict = {}
"""This process's `Robot`s by (profile, model error): a worker builds each plant and model
once (URDF -> Pinocchio -> geometry costs ~7 ms), not twice a rollout."""


def cached_robot(profile_name: str, model_error: float = 0.0):
    """Return the process's `Robot` of `profile_name` with masses and inertias x
    (1 + model_error), built on first use (robots hold no state between calls)."""
    from ..model.params import profile
    from ..model.robot import Robot

    key = (profile_name, float(model_error))
    if key not in _ROBOTS:
        params = profile(profile_name)
        _ROBOTS[key] = Robot(params if model_error == 0 else
                             params.with_inertia_error(model_error))
    return _ROBOTS[key]


def _simulate_scenario(spec, cache: bool, time_steps: bool, progress=None) -> dict:
    """The metrics of one `Scenario`, its robots from the process cache when `cache`;
    `progress` is simulate's (the rollout deadline)."""
    from ..sim.disturbance import DISTURBANCES
    from ..sim.metrics import metrics
    from ..sim.scenario import TRAJECTORIES, build
    from ..sim.simulation import simulate

    if not cache:
        plant, controller, trajectory = build(spec)
    else:
        plant = cached_robot(spec.profile, spec.model_error)
        controller = _controller(spec, cached_robot(spec.profile))
        trajectory = TRAJECTORIES[spec.trajectory]()
    result = simulate(plant, controller, trajectory, duration=spec.duration,
                      control_rate=spec.control_rate, substeps=spec.substeps,
                      disturbance=DISTURBANCES[spec.disturbance], seed=spec.seed,
                      initial_error=spec.initial_error, torque_limit=spec.torque_limit,
                      time_steps=time_steps, progress=progress)
    return metrics(result, scenario=spec.label)


def _controller(spec, model):
    from ..control import CONTROLLERS
    from ..errors import InvalidType

    try:
        return CONTROLLERS[spec.controller](model, **spec.gains)
    except TypeError as exc:  # an argument the controller does not take
        raise InvalidType(f"scenario.gains for {spec.controller!r}", spec.gains,
                          f"arguments the controller takes ({exc})") from None


def run_rollout(index: int, key: str, variant: str, scenario: dict, torque_limit,
                timeout_s: float = 600.0, *, cache: bool = True,
                time_steps: bool = False) -> dict:
    """Simulate one scenario dict and return its row (`SCHEMA` columns); a rollout that runs
    past `timeout_s` [s] of wall time stops at its next progress report (status "timeout").

    `cache` takes the robots from this process's cache (`cached_robot`); `time_steps`
    re-times the controller after a compiled run (the step-time columns are null without).
    """
    from ..sim.scenario import Scenario

    spec = Scenario(**{**scenario, "torque_limit": torque_limit})
    row = {"key": key, "index": index, "variant": variant, "gains": json.dumps(spec.gains,
           sort_keys=True), "torque_limit": torque_limit, "ok": True, "status": "ok"}
    row.update({k: scenario[k] for k in ("controller", "profile", "trajectory", "disturbance",
                                         "seed", "model_error", "initial_error", "duration",
                                         "control_rate", "substeps")})
    started = time.perf_counter()
    try:
        values = _simulate_scenario(spec, cache, time_steps, progress=_deadline(timeout_s))
    except (RrrPinError, np.linalg.LinAlgError) as exc:
        row.update(ok=False, status=_status(exc), error_type=type(exc).__name__,
                   reason=str(exc), failure_time_s=getattr(exc, "time", None))
    else:
        row.update({k: values[k] for k in METRIC_COLUMNS + TIMING_COLUMNS[:2]})
    row["wall_time_s"] = time.perf_counter() - started
    return row
