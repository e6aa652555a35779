"""One simulation case described by plain values: what the CLI, the study and sweeps run."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from ..control import CONTROLLERS
from ..errors import InvalidInput, InvalidType, as_scalar
from ..model.params import MAX_INERTIA_ERROR, PROFILES, profile
from ..model.robot import Robot
from .actuators import SATURATION_MODES
from .disturbance import DISTURBANCES
from .metrics import metrics
from .sensors import DEFAULT_CUTOFF, SensorModel
from .simulation import simulate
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
        torque_limit: None, or the actuators' limit on |tau| [N m].
        saturation: "stop" (a command above the limit ends the run with an error) or
            "clip" (the actuators deliver the clipped torque and the run goes on).
        measurement_noise, encoder_bits, velocity, velocity_cutoff: the joint sensors
            (`rrr_pin.sim.sensors.SensorModel`: noise [rad], bits, "raw" / "difference" /
            "filtered", cutoff [Hz]).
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
    saturation: str = "stop"
    measurement_noise: float = 0.0
    encoder_bits: int | None = None
    velocity: str = "raw"
    velocity_cutoff: float = DEFAULT_CUTOFF
    name: str = ""

    def __post_init__(self):
        for key, allowed in (("controller", CONTROLLERS), ("profile", PROFILES),
                             ("trajectory", TRAJECTORIES), ("disturbance", DISTURBANCES)):
            value = getattr(self, key)
            if not (isinstance(value, str) and value in allowed):
                raise InvalidInput(f"scenario.{key}", value, f"one of {', '.join(allowed)}")
        as_scalar("scenario.seed", self.seed, minimum=0, integer=True)
        as_scalar("scenario.model_error", self.model_error, above=-1.0,
                  maximum=MAX_INERTIA_ERROR)
        as_scalar("scenario.initial_error", self.initial_error, unit="rad")
        as_scalar("scenario.control_rate", self.control_rate, above=0.0, unit="Hz")
        as_scalar("scenario.substeps", self.substeps, minimum=1, integer=True)
        if self.duration is not None:
            as_scalar("scenario.duration", self.duration, above=0.0, unit="s")
        if self.torque_limit is not None:
            as_scalar("scenario.torque_limit", self.torque_limit, above=0.0, unit="N m")
        if self.saturation not in SATURATION_MODES:
            raise InvalidInput("scenario.saturation", self.saturation,
                               f"one of {', '.join(SATURATION_MODES)}")
        self.sensors  # noqa: B018 (checks the sensor fields)
        if not isinstance(self.gains, dict):
            raise InvalidType("scenario.gains", self.gains, "a table of controller arguments")

    @property
    def label(self) -> str:
        """The name, or a label made of the trajectory, disturbance and errors."""
        return self.name or (f"{self.trajectory}-{self.disturbance}"
                             f"-err{self.model_error:+g}-init{self.initial_error:g}")

    @property
    def rk4_steps(self) -> int:
        """RK4 steps of the run: its control periods (duration, or the trajectory's own,
        x control rate) x substeps."""
        if self.duration is not None:
            return round(self.duration * self.control_rate) * self.substeps
        path: Any = TRAJECTORIES[self.trajectory]()
        return round(path.duration * self.control_rate) * self.substeps

    @property
    def sensors(self) -> SensorModel | None:
        """The joint sensors of the case; None when the controller sees the plant's state."""
        model = SensorModel(self.measurement_noise, self.encoder_bits, self.velocity,
                            self.velocity_cutoff)
        return None if model.ideal else model

    def simulate_options(self) -> dict:
        """Return the keywords of `simulate` this case sets (all but plant, controller and
        trajectory)."""
        return {"duration": self.duration, "control_rate": self.control_rate,
                "substeps": self.substeps, "disturbance": DISTURBANCES[self.disturbance],
                "seed": self.seed, "initial_error": self.initial_error,
                "torque_limit": self.torque_limit, "saturation": self.saturation,
                "sensors": self.sensors}

    def to_dict(self) -> dict:
        """Return the fields as a plain dict (TOML/JSON friendly)."""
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
    except TypeError as exc:  # an argument the controller does not take
        raise InvalidType(f"scenario.gains for {scenario.controller!r}", scenario.gains,
                          f"arguments the controller takes ({exc})") from None
    return plant, controller, TRAJECTORIES[scenario.trajectory]()


def run(scenario: Scenario, progress=None, model_params=None):
    """Simulate a scenario; return (SimulationResult, metrics dict).

    The result is sampled at the control instants (times [s], angles [rad], torques [N m],
    poses [m, m, rad]); the metrics are `rrr_pin.sim.metrics.metrics` (units in their keys).
    `model_params` as for `build`; `progress` is called with the fraction done.
    """
    plant, controller, trajectory = build(scenario, model_params)
    result = simulate(plant, controller, trajectory, progress=progress,
                      **scenario.simulate_options())
    return result, metrics(result, scenario=scenario.label)
