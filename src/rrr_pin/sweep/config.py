"""Sweep configuration: a TOML file validated and expanded into a design of rollouts.

A sweep is a design (grid or random) over scenario fields x controllers x controller-gain
variants x disturbance seeds. TOML tables (``examples/sweep_small.toml`` shows them all):

- ``[sweep]``: name, design ("grid" or "random"), controllers (list of "ctc", "smc", "nn"),
  seeds (a count n for 0..n-1, or a list), torque_limit [N m] (optional: a rollout whose
  torque exceeds it stops and is recorded as failed), chunk (rollouts per Dask task, or
  "auto": about a second of physics a task, at least 4 tasks a worker), time_steps (true:
  re-time the controller for the step-time columns, and run the rollouts one by one),
  flush_rows / flush_seconds [s] (how often finished rows are written), max_rollouts (default
  100 000: a larger design is refused before it is expanded, unless --yes), rollout_timeout
  [s] (default 600: a rollout still running then ends as a row with status "timeout").
- ``[scenario]``: fixed `Scenario` fields shared by every rollout (`SCENARIO_FIELDS`).
- ``[grid]`` (design "grid"): a list of values per field; every combination is run.
- ``[random]`` (design "random"): samples, seed, and per field {uniform = [lo, hi]},
  {normal = [mean, std]} or {choice = [...]}; every controller sees the same draws.
- ``[gains.<controller>]``: fixed controller arguments; ``[gain_grid.<controller>]``: a list
  of values per argument (a value may itself be a 3-list), swept as a grid.

Every error is a `SweepConfigError` naming the field ("[grid].model_error = -2: ...").
Row key: the first 16 hex digits of the SHA-256 of the scenario dict and torque limit as
canonical JSON, so a resumed sweep recognises finished rollouts whatever their order; the
numeric fields (`FLOAT_FIELDS`, torque limit) are floats first, so 0 and 0.0 are one rollout.
"""

from __future__ import annotations

import hashlib
import inspect
import itertools
import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InvalidInput, RrrPinError, as_scalar

SCENARIO_FIELDS = ("profile", "trajectory", "disturbance", "model_error", "initial_error",
                   "duration", "control_rate", "substeps")
"""Scenario fields a sweep may fix ([scenario]) or vary ([grid] / [random])."""
SWEEP_KEYS = {"name": "", "design": "grid", "controllers": None, "seeds": 1,
              "torque_limit": None, "chunk": "auto", "flush_rows": 100, "flush_seconds": 10.0,
              "max_rollouts": 100_000, "rollout_timeout": 600.0, "time_steps": False}
"""[sweep] keys and their defaults (controllers is required; no torque limit by default)."""


class SweepConfigError(RrrPinError, ValueError):
    """A sweep configuration is invalid; the message names the field and what is allowed."""

    def __init__(self, field: str, message: str):
        self.field = field
        super().__init__(f"{field}: {message}")


@dataclass(frozen=True)
class Rollout:
    """One row of the design: `scenario` is a `Scenario.to_dict()`, `torque_limit` [N m]."""

    index: int
    key: str
    variant: str
    scenario: dict
    torque_limit: float | None


FLOAT_FIELDS = ("model_error", "initial_error", "duration", "control_rate")
"""Scenario fields held as floats, so that 0 and 0.0 give one rollout and one row key."""


def _normalise(fields_: dict) -> dict:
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


def _key(scenario: dict, torque_limit) -> str:
    text = json.dumps({"scenario": scenario, "torque_limit": torque_limit}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _number_list(field, value, integer=False):
    kind = "integers" if integer else "numbers"
    if not isinstance(value, list) or not value or not all(
            isinstance(v, int if integer else (int, float)) and not isinstance(v, bool)
            for v in value):
        raise SweepConfigError(field, f"expected a non-empty list of {kind}, got {value!r}")
    return value


def _table(field, value, allowed):
    if not isinstance(value, dict):
        raise SweepConfigError(field, f"expected a table, got {value!r}")
    unknown = sorted(set(value) - set(allowed))
    if unknown:
        raise SweepConfigError(f"{field}.{unknown[0]}", f"unknown key; allowed: "
                               f"{', '.join(sorted(allowed))}")
    return value


@dataclass(frozen=True)
class SweepConfig:
    """A validated sweep: the raw TOML dict (`raw`) and its expanded design (`plan`)."""

    raw: dict
    plan: tuple[Rollout, ...]

    @property
    def name(self) -> str:
        return self.raw.get("sweep", {}).get("name", "")

    def option(self, key: str):
        """Return a [sweep] option, or its default (`SWEEP_KEYS`)."""
        return self.raw.get("sweep", {}).get(key, SWEEP_KEYS[key])

    @classmethod
    def load(cls, path: str | Path, max_rollouts=None) -> SweepConfig:
        """Read and validate a TOML sweep file (`max_rollouts` as in `from_dict`)."""
        try:
            with open(path, "rb") as f:
                raw = tomllib.load(f)
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise SweepConfigError(str(path), f"not valid TOML ({exc})") from None
        except RecursionError:  # tomllib recurses once a level: refuse, do not crash
            raise SweepConfigError(str(path), "nested too deeply: TOML nested at most a few "
                                   "hundred levels deep") from None
        except OSError as exc:
            raise SweepConfigError(str(path), f"cannot read the sweep file "
                                   f"({exc.strerror or exc})") from None
        return cls.from_dict(raw, max_rollouts)

    @classmethod
    def from_dict(cls, raw: dict, max_rollouts=None) -> SweepConfig:
        """Validate a sweep given as a dict of TOML tables and expand its design.

        `max_rollouts` overrides [sweep].max_rollouts (math.inf: no limit); a design with
        more rollouts is refused before it is expanded."""
        _table("config", raw, ("sweep", "scenario", "grid", "random", "gains", "gain_grid"))
        sweep = _table("[sweep]", raw.get("sweep", {}), SWEEP_KEYS)
        if max_rollouts is None:
            max_rollouts = scalar_field("[sweep].max_rollouts", sweep.get(
                "max_rollouts", SWEEP_KEYS["max_rollouts"]), minimum=1, integer=True)
        scalar_field("[sweep].rollout_timeout", sweep.get(
            "rollout_timeout", SWEEP_KEYS["rollout_timeout"]), above=0.0, unit="s")
        return cls(raw=raw, plan=tuple(_plan(raw, sweep, max_rollouts)))


def _check_scenario(field, fields_):
    from ..sim.scenario import Scenario

    try:
        return Scenario(**_normalise(fields_)).to_dict()
    except InvalidInput as exc:
        raise SweepConfigError(field, str(exc)) from None


def _points(raw, design):
    """Yield (config field of each value, scenario fields) for every design point."""
    base = _table("[scenario]", raw.get("scenario", {}), SCENARIO_FIELDS)
    _check_scenario("[scenario]", base)
    if design not in ("grid", "random"):
        raise SweepConfigError("[sweep].design", f"{design!r}; allowed: grid, random")
    other = "random" if design == "grid" else "grid"
    if other in raw:
        raise SweepConfigError(f"[{other}]", f"given but [sweep].design = {design!r}")
    if design == "grid":
        grid = _table("[grid]", raw.get("grid", {}), SCENARIO_FIELDS)
        for name, values in grid.items():
            field = f"[grid].{name}"
            if name in base:
                raise SweepConfigError(field, "also fixed in [scenario]; give it in one place")
            if not isinstance(values, list) or not values:
                raise SweepConfigError(field, f"expected a non-empty list, got {values!r}")
            if len({json.dumps(_normalise({name: v})[name]) for v in values}) != len(values):
                raise SweepConfigError(field, f"duplicate values in {values!r}")
            for value in values:
                _check_scenario(f"{field} = {value!r}", {**base, name: value})
        names = sorted(grid)
        for combo in itertools.product(*(grid[n] for n in names)):
            yield {**base, **dict(zip(names, combo, strict=True))}
        return
    spec = _table("[random]", raw.get("random", {}), SCENARIO_FIELDS + ("samples", "seed"))
    samples = scalar_field("[random].samples", spec.get("samples"), minimum=1, integer=True)
    seed = scalar_field("[random].seed", spec.get("seed", 0), minimum=0, integer=True)
    draws = {}
    names = sorted(set(spec) - {"samples", "seed"})
    for name in names:
        field = f"[random].{name}"
        if name in base:
            raise SweepConfigError(field, "also fixed in [scenario]; give it in one place")
        draws[name] = _distribution(field, spec[name])
    rng = np.random.default_rng(seed)
    for _ in range(samples):
        point = {**base}
        for name in names:
            point[name] = draws[name](rng)
            kind = next(iter(spec[name]))
            _check_scenario(f"[random].{name}.{kind} drew {point[name]!r}",
                            {**base, name: point[name]})
        yield point


def _distribution(field, spec):
    """Return draw(rng) for {uniform = [lo, hi]}, {normal = [mean, std]} or {choice = [...]}."""
    if not isinstance(spec, dict) or len(spec) != 1:
        raise SweepConfigError(field, f"expected one of {{uniform = [lo, hi]}}, {{normal = "
                               f"[mean, std]}}, {{choice = [...]}}; got {spec!r}")
    (kind, args), = spec.items()
    if kind == "choice":
        if not isinstance(args, list) or not args:
            raise SweepConfigError(f"{field}.choice", f"expected a non-empty list, got {args!r}")
        return lambda rng: args[int(rng.integers(len(args)))]
    if kind not in ("uniform", "normal"):
        raise SweepConfigError(field, f"distribution {kind!r}; allowed: uniform, normal, choice")
    if not isinstance(args, list) or len(args) != 2:
        lo, hi = None, None
    else:
        lo, hi = _number_list(f"{field}.{kind}", args)
    if lo is None or not (math.isfinite(lo) and math.isfinite(hi)) or (
            kind == "uniform" and lo > hi) or (kind == "normal" and hi < 0):
        what = "[lo, hi] with lo <= hi" if kind == "uniform" else "[mean, std] with std >= 0"
        raise SweepConfigError(f"{field}.{kind}", f"expected {what}, got {args!r}")
    if kind == "uniform":
        return lambda rng: float(rng.uniform(lo, hi))
    return lambda rng: float(rng.normal(lo, hi))


def _variants(raw, controllers, profiles):
    """Return {controller: [(label, gains dict), ...]}, each checked by building it."""
    from ..control import CONTROLLERS
    from ..model.robot import Robot

    gains = _table("[gains]", raw.get("gains", {}), CONTROLLERS)
    grids = _table("[gain_grid]", raw.get("gain_grid", {}), CONTROLLERS)
    robots = [Robot.from_profile(p) for p in sorted(profiles)]
    out = {}
    for name in controllers:
        allowed = list(inspect.signature(CONTROLLERS[name]).parameters)[1:]
        fixed = _table(f"[gains.{name}]", gains.get(name, {}), allowed)
        grid = _table(f"[gain_grid.{name}]", grids.get(name, {}), allowed)
        for key, values in grid.items():
            if key in fixed:
                raise SweepConfigError(f"[gain_grid.{name}].{key}", "also fixed in "
                                       f"[gains.{name}]; give it in one place")
            if not isinstance(values, list) or not values:
                raise SweepConfigError(f"[gain_grid.{name}].{key}",
                                       f"expected a non-empty list of values, got {values!r}")
        keys = sorted(grid)
        out[name] = []
        for combo in itertools.product(*(grid[k] for k in keys)):
            swept = dict(zip(keys, combo, strict=True))
            label = ",".join(f"{k}={v}" for k, v in swept.items()) or "default"
            for robot in robots:
                try:
                    CONTROLLERS[name](robot, **fixed, **swept)
                except (ValueError, TypeError) as exc:
                    where = f"[gain_grid.{name}] {label}" if swept else f"[gains.{name}]"
                    raise SweepConfigError(where, str(exc)) from None
            out[name].append((label, {**fixed, **swept}))
    return out


def _point_count(raw, design) -> int:
    """How many design points `_points` will yield, counted without building them."""
    if design == "random":
        samples = raw.get("random", {}).get("samples", 1)
        return samples if isinstance(samples, int) else 1
    sizes = [len(v) for v in raw.get("grid", {}).values() if isinstance(v, list)]
    return math.prod(sizes)


def _refuse_large(count: int, max_rollouts) -> None:
    if count > max_rollouts:
        raise SweepConfigError("[sweep].max_rollouts", f"the design has {count} rollouts, more "
                               f"than max_rollouts = {max_rollouts}; raise [sweep].max_rollouts "
                               f"or pass --yes to run it all")


def _plan(raw, sweep, max_rollouts=math.inf):
    from ..control import CONTROLLERS

    controllers = sweep.get("controllers")
    if (not isinstance(controllers, list) or not controllers
            or any(c not in CONTROLLERS for c in controllers)
            or len(set(controllers)) != len(controllers)):
        raise SweepConfigError("[sweep].controllers", f"expected a list of distinct names "
                               f"among {', '.join(CONTROLLERS)}; got {controllers!r}")
    seeds = sweep.get("seeds", 1)
    if isinstance(seeds, int) and not isinstance(seeds, bool) and seeds >= 1:
        seeds = list(range(seeds))
    elif not (isinstance(seeds, list) and _number_list("[sweep].seeds", seeds, integer=True)
              and len(set(seeds)) == len(seeds) and min(seeds) >= 0):
        raise SweepConfigError("[sweep].seeds", f"expected a count >= 1 or a list of distinct "
                               f"integers >= 0, got {seeds!r}")
    limit = sweep.get("torque_limit")
    if limit is not None:
        limit = scalar_field("[sweep].torque_limit", limit, above=0.0, unit="N m")
    for key in ("chunk", "flush_rows"):
        if not (key == "chunk" and sweep.get(key, SWEEP_KEYS[key]) == "auto"):
            scalar_field(f"[sweep].{key}", sweep.get(key, SWEEP_KEYS[key]), minimum=1,
                         integer=True)
    if not isinstance(sweep.get("time_steps", False), bool):
        raise SweepConfigError("[sweep].time_steps", f"expected true or false, got "
                               f"{sweep['time_steps']!r}")
    scalar_field("[sweep].flush_seconds", sweep.get("flush_seconds", SWEEP_KEYS["flush_seconds"]),
                 above=0.0, unit="s")
    _refuse_large(_point_count(raw, sweep.get("design", "grid")) * len(controllers)
                  * len(seeds), max_rollouts)
    points = list(_points(raw, sweep.get("design", "grid")))
    profiles = {p.get("profile", "paper") for p in points}
    variants = _variants(raw, controllers, profiles)
    _refuse_large(len(points) * len(seeds) * sum(len(variants[c]) for c in controllers),
                  max_rollouts)
    index, seen = 0, set()
    for point in points:
        for controller in controllers:
            for label, gains in variants[controller]:
                for seed in seeds:
                    scenario = _check_scenario("design", {**point, "controller": controller,
                                                          "seed": seed, "gains": gains})
                    key = _key(scenario, limit)
                    if key in seen:  # only a random design with choice-only fields can repeat
                        raise SweepConfigError("[random]", f"rollout {scenario} drawn twice; "
                                               f"add a continuous field or fewer samples")
                    seen.add(key)
                    yield Rollout(index, key, label, scenario, limit)
                    index += 1
