"""`simulate_batch`: many rollouts of one controller and trajectory, stacked.

The rollouts are the grid seeds x model errors x initial errors, in that nesting order
(seed slowest). Each is exactly `simulate(plant_e, controller, trajectory, seed=s,
initial_error=i, time_steps=False, ...)` with plant_e the plant's `RobotParams` with masses
and inertias x (1 + e) (`RobotParams.with_inertia_error`, the `Scenario` convention), so a
batch gives the numbers of a loop of `simulate`; the batch builds each perturbed plant once
and keeps only the arrays asked for (1000 rollouts of the 6.3 s circle hold 150 MB per
kept (N, 3) array).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import product

import numpy as np

from ..errors import InvalidInput, RrrPinError, as_scalar
from ..model.robot import Robot
from .metrics import metrics
from .simulation import simulate

KEEPABLE = ("q_a", "dq_a", "tau", "pose")
"""The per-step arrays of `SimulationResult` a batch can keep, each (R, N, 3)."""


@dataclass(frozen=True)
class BatchResult:
    """R rollouts on one time grid.

    Attributes:
        time: control instants (N,) [s] (of the first rollout that ran).
        seed, model_error, initial_error: (R,) the grid point of each rollout (initial error
            [rad] on every joint).
        ok: (R,) bool; status: (R,) "ok" or the reason a rollout stopped ("diverged",
            "torque_limit", "singularity", ...); failure_time: (R,) [s], NaN when ok.
        arrays: name -> (R, N, 3) for each kept name of `KEEPABLE` (NaN rows for failed
            rollouts) [rad, rad/s, N m, m/m/rad].
        rows: one dict per rollout: the grid point, outcome and `sim.metrics.metrics`.
    """

    time: np.ndarray
    seed: np.ndarray
    model_error: np.ndarray
    initial_error: np.ndarray
    ok: np.ndarray
    status: np.ndarray
    failure_time: np.ndarray
    arrays: dict = field(default_factory=dict)
    rows: list = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.seed)

    def to_pandas(self):
        """Return `rows` as a pandas DataFrame (one row per rollout)."""
        import pandas as pd

        return pd.DataFrame(self.rows)


def _grid(name, values, **limits):
    values = np.atleast_1d(np.asarray(values, dtype=object))
    if values.ndim != 1 or len(values) == 0:
        raise InvalidInput(name, values, "a non-empty sequence of numbers")
    return [as_scalar(f"{name}[{i}]", v, **limits) for i, v in enumerate(values)]


def simulate_batch(plant: Robot, controller, trajectory, *, seeds=(0,), model_errors=(0.0,),
                   initial_errors=(0.0,), keep=("q_a", "tau"), progress=None,
                   **simulate_options) -> BatchResult:
    """Run the grid of rollouts and return them stacked (see the module docstring).

    Args:
        plant: the nominal plant `Robot`.
        controller: as for `simulate` (reset before each rollout; its model never changes).
        trajectory: as for `simulate`.
        seeds: disturbance seeds (integers >= 0).
        model_errors: plant inertia errors e > -1 (plant masses and inertias x (1 + e)).
        initial_errors: q_a(0) - q_d(0) on every joint [rad].
        keep: names of `KEEPABLE` to stack; () keeps the metrics only.
        progress: None or callable(fraction), after each rollout.
        **simulate_options: the other keywords of `simulate` (duration, control_rate,
            substeps, disturbance, torque_limit, compiled, zero_order_hold).

    Raises:
        InvalidInput: an empty or non-numeric grid, an unknown `keep` name, or an option
            `simulate` refuses (raised before any rollout runs, by the first one).
    """
    seeds = [int(s) for s in _grid("seeds", seeds, minimum=0, integer=True)]
    errors = _grid("model_errors", model_errors, above=-1.0)
    initial = _grid("initial_errors", initial_errors, unit="rad")
    keep = tuple(keep)
    unknown = [k for k in keep if k not in KEEPABLE]
    if unknown:
        raise InvalidInput("keep", keep, f"names among {', '.join(KEEPABLE)}")
    for name in ("seed", "initial_error", "time_steps", "progress"):
        if name in simulate_options:
            raise InvalidInput(name, simulate_options[name], "not an option of simulate_batch "
                               "(the grid sets seed and initial_error)")
    plants = {e: plant if e == 0 else Robot(plant.params.with_inertia_error(e)) for e in errors}
    grid = list(product(seeds, errors, initial))
    outcomes = []
    for r, (seed, error, init) in enumerate(grid):
        outcomes.append(_rollout(plants[error], controller, trajectory, seed, init,
                                 simulate_options, first=(r == 0)))
        if progress is not None:
            progress((r + 1) / len(grid))
    return _stack(grid, outcomes, keep)


def _rollout(plant, controller, trajectory, seed, init, options, first):
    """(result or None, status, failure time, metrics) of one rollout; the first one's
    errors propagate (a bad option is the caller's mistake, not a rollout outcome)."""
    try:
        result = simulate(plant, controller, trajectory, seed=seed, initial_error=init,
                          time_steps=False, **options)
    except (RrrPinError, np.linalg.LinAlgError) as exc:
        if first and isinstance(exc, InvalidInput):
            raise
        status = getattr(exc, "reason", None) or type(exc).__name__
        return None, status, getattr(exc, "time", float("nan")), {}
    return result, "ok", float("nan"), metrics(result)


def _stack(grid, outcomes, keep) -> BatchResult:
    done = next((res for res, *_ in outcomes if res is not None), None)
    time = np.zeros(0) if done is None else done.time
    arrays = {name: np.full((len(grid), len(time), 3), np.nan) for name in keep}
    rows = []
    for r, ((seed, error, init), (res, status, t_fail, values)) in enumerate(
            zip(grid, outcomes, strict=True)):
        if res is not None:
            for name in keep:
                arrays[name][r] = getattr(res, name)
        rows.append({"seed": seed, "model_error": error, "initial_error": init,
                     "ok": res is not None, "status": status, "failure_time_s": t_fail,
                     **{k: v for k, v in values.items() if np.isscalar(v)}})
    return BatchResult(
        time=time, seed=np.array([g[0] for g in grid]),
        model_error=np.array([g[1] for g in grid], dtype=float),
        initial_error=np.array([g[2] for g in grid], dtype=float),
        ok=np.array([o[0] is not None for o in outcomes]),
        status=np.array([o[1] for o in outcomes]),
        failure_time=np.array([o[2] if o[2] is not None else np.nan for o in outcomes],
                              dtype=float),
        arrays=arrays, rows=rows)
