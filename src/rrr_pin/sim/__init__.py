"""Closed-loop simulation: trajectories, disturbances, the simulator, results, metrics."""

from .batch import BatchResult, simulate_batch, simulate_many
from .disturbance import (
    DISTURBANCES,
    ConstantDisturbance,
    GaussianDisturbance,
    SinusoidalDisturbance,
)
from .result import SimulationError, SimulationResult
from .scenario import TRAJECTORIES, Scenario
from .simulation import CompiledLoopUnavailable, simulate
from .trajectory import circle, line

__all__ = [
    "BatchResult",
    "DISTURBANCES",
    "CompiledLoopUnavailable",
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
    "simulate_batch",
    "simulate_many",
]
