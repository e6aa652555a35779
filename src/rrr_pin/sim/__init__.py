"""Closed-loop simulation: trajectories, disturbances, the simulator, results, metrics."""

from .scenario import TRAJECTORIES, Scenario
from .simulation import (
    DISTURBANCES,
    ConstantDisturbance,
    GaussianDisturbance,
    SimulationError,
    SimulationResult,
    SinusoidalDisturbance,
    simulate,
)
from .trajectory import circle, line

__all__ = [
    "DISTURBANCES",
    "TRAJECTORIES",
    "ConstantDisturbance",
    "GaussianDisturbance",
    "Scenario",
    "SimulationError",
    "SimulationResult",
    "SinusoidalDisturbance",
    "circle",
    "line",
    "simulate",
]
