"""One simulation case described by plain values: what the CLI, the study and sweeps run."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from ..control import CONTROLLERS
from ..model.params import PROFILES, profile
from ..model.robot import Robot
from .metrics import metrics
from .simulation import DISTURBANCES, simulate
from .trajectory import circle, line

TRAJECTORIES = {"circle": circle, "line": line}
"""Trajectory factories by their CLI name."""


@dataclass(frozen=True)
class Scenario:
    """A closed-loop case.

    Attributes:
        controller: "ctc", "smc" or "nn".
        profile: robot profile of the controller's model ("paper" or "prototype").
        trajectory: "circle" or "line".
        disturbance: "none", "gaussian", "constant" or "sinusoidal".
        seed: disturbance seed.
        model_error: the plant's masses and inertias are the model's x (1 + model_error).
        initial_error: q_a(0) - q_d(0) on every joint [rad].
        duration: simulated time [s]; None for the trajectory's own duration.
        control_rate: [Hz]. substeps: RK4 steps per control period.
        gains: keyword arguments of the controller (e.g. {"kp0": 500.0} for "nn").
        torque_limit: None, or the |tau| [N m] above which the run stops with an error.
        name: label for reports.
    """

    controller: str = "ctc"
    profile: str = "paper"
    trajectory: str = "circle"
    disturbance: str = "none"
    seed: int = 0
    model_error: float = 0.0
    initial_error: float = 0.0
    duration: float | None = None
    control_rate: float = 1000.0
    substeps: int = 1
    gains: dict = field(default_factory=dict)
    torque_limit: float | None = None
    name: str = ""

    def __post_init__(self):
        for key, allowed in (("controller", CONTROLLERS), ("profile", PROFILES),
                             ("trajectory", TRAJECTORIES), ("disturbance", DISTURBANCES)):
            if getattr(self, key) not in allowed:
                raise ValueError(f"scenario.{key} = {getattr(self, key)!r}; allowed: "
                                 f"{', '.join(allowed)}")
        for key in ("model_error", "initial_error", "control_rate"):
            value = getattr(self, key)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"scenario.{key} must be a finite number, got {value!r}")
        if self.model_error <= -1:
            raise ValueError(f"scenario.model_error must be > -1, got {self.model_error!r}")
        if self.control_rate <= 0:
            raise ValueError(f"scenario.control_rate must be > 0 Hz, got {self.control_rate!r}")
        if self.duration is not None and not (
                isinstance(self.duration, (int, float)) and 0 < self.duration < math.inf):
            raise ValueError(f"scenario.duration must be None or > 0 s, got {self.duration!r}")
        if not isinstance(self.gains, dict):
            raise ValueError(f"scenario.gains must be a table of controller arguments, "
                             f"got {self.gains!r}")

    @property
    def label(self) -> str:
        return self.name or (f"{self.trajectory}-{self.disturbance}"
                             f"-err{self.model_error:+g}-init{self.initial_error:g}")

    def to_dict(self) -> dict:
        return asdict(self)


def build(scenario: Scenario, model_params=None):
    """Return (plant, controller, trajectory) of a scenario.

    Args:
        scenario: the case.
        model_params: the controller model's `RobotParams` (e.g. from a file); default the
            scenario's profile. The plant is the model with masses and inertias x
            (1 + model_error).

    Returns:
        plant and model `Robot`s behind a `Controller`, and the pose trajectory
        (poses [m, m, rad] over its duration [s]).
    """
    model_params = profile(scenario.profile) if model_params is None else model_params
    model = Robot(model_params)
    plant = model if scenario.model_error == 0 else Robot(
        model_params.with_inertia_error(scenario.model_error))
    try:
        controller = CONTROLLERS[scenario.controller](model, **scenario.gains)
    except TypeError as exc:
        raise ValueError(f"scenario.gains for {scenario.controller!r}: {exc}") from None
    return plant, controller, TRAJECTORIES[scenario.trajectory]()


def run(scenario: Scenario, progress=None, model_params=None):
    """Simulate a scenario; return (SimulationResult, metrics dict).

    The result is sampled at the control instants (times [s], angles [rad], torques [N m],
    poses [m, m, rad]); the metrics are `rrr_pin.sim.metrics.metrics` (units in their keys).
    `model_params` as for `build`; `progress` is called with the fraction done.
    """
    plant, controller, trajectory = build(scenario, model_params)
    result = simulate(
        plant, controller, trajectory, duration=scenario.duration,
        control_rate=scenario.control_rate, substeps=scenario.substeps,
        disturbance=DISTURBANCES[scenario.disturbance], seed=scenario.seed,
        initial_error=scenario.initial_error, torque_limit=scenario.torque_limit,
        progress=progress,
    )
    return result, metrics(result, scenario=scenario.label)
