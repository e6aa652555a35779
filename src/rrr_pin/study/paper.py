"""The paper's simulation study, reproduced and extended: scenarios x controllers ->
figures (analogues of the paper's figures 4-11) and a REPORT.md table.

Scenarios: the paper's two (no disturbance; Gaussian disturbance |D| <= 1 N m) and three it
skipped (plant masses and inertias +20 % and -20 % off the model; 0.01 rad initial error on
every joint). The NN controller starts from the paper's gains: K_p = 800, K_v = 50, or
K_p = 500, K_v = 50 in the disturbed case.
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..atomic import write_text
from ..errors import RrrPinError
from ..sim.scenario import Scenario, run
from ..sim.simulation import TIMED_STEPS
from . import plots

PAPER_FIGURES = {
    ("nominal", "xy"): 4, ("nominal", "errors"): 5, ("nominal", "gains"): 6,
    ("nominal", "torques"): 7, ("gaussian", "xy"): 8, ("gaussian", "errors"): 9,
    ("gaussian", "gains"): 10, ("gaussian", "torques"): 11,
}
"""Which paper figure each of our figures reproduces."""

CONTROLLER_ORDER = ("ctc", "smc", "nn")


def scenarios(duration: float | None = None) -> dict[str, list[Scenario]]:
    """Return the study's scenarios by name, one Scenario per controller."""
    cases = {
        "nominal": Scenario(),
        "gaussian": Scenario(disturbance="gaussian", seed=0),
        "model_error_+20": Scenario(model_error=0.2),
        "model_error_-20": Scenario(model_error=-0.2),
        "initial_error": Scenario(initial_error=0.01),
    }
    out = {}
    for name, base in cases.items():
        runs = []
        for controller in CONTROLLER_ORDER:
            gains = {}
            if controller == "nn":
                gains = {"kp0": 500.0 if base.disturbance != "none" else 800.0, "kv0": 50.0}
            runs.append(replace(base, controller=controller, gains=gains, duration=duration,
                                name=name))
        out[name] = runs
    return out


def _ranking(rows: dict, key: str, tolerance: float = 0.01) -> str:
    """Controllers by a metric, smallest first, '=' joining those within `tolerance`."""
    ordered = sorted((c for c in rows if rows[c].get(key) is not None), key=lambda c: rows[c][key])
    if not ordered:
        return "none (every run failed)"
    text = ordered[0].upper()
    for previous, current in zip(ordered, ordered[1:], strict=False):
        a, b = rows[previous][key], rows[current][key]
        text += (" = " if b <= a * (1 + tolerance) + 1e-300 else " < ") + current.upper()
    return text


def _verdict(holds: list[bool]) -> str:
    return "supported" if all(holds) else "contradicted" if not any(holds) else "partly"


def _ok(table: dict) -> dict:
    """The table without the runs that failed (rows with an "error")."""
    return {name: {c: m for c, m in rows.items() if "error" not in m}
            for name, rows in table.items()}


def _worst(m: dict, key: str, default=None):
    """The largest of a per-joint metric, ignoring joints where it is undefined (None)."""
    values = [v for v in m.get(key) or [] if v is not None]
    return max(values) if values else default


def claims(table: dict) -> list[str]:
    """The paper's four claims checked against the metrics, with the numbers behind them;
    runs that failed are left out (claims 2 and 3 need all three controllers)."""
    failed = sorted(f"{name}/{c}" for name, rows in table.items() for c, m in rows.items()
                    if "error" in m)
    table = {name: rows for name, rows in _ok(table).items() if rows}
    smallest = {name: _ranking(rows, "rms_joint_error_rad") for name, rows in table.items()}
    nn_best = [order.startswith("NN <") for order in smallest.values()]
    lines = [f"1. *The proposed (NN) controller has the smallest tracking error* — "
             f"**{_verdict(nn_best)}**. RMS joint error, smallest first: "
             + "; ".join(f"{name}: {order}" for name, order in smallest.items()) + "."]
    complete = {name for name, rows in table.items() if set(CONTROLLER_ORDER) <= set(rows)}
    if "initial_error" in complete:
        rows = table["initial_error"]
        order = _ranking(rows, "convergence_time_s")
        times = ", ".join(f"{c.upper()} {1e3 * m['convergence_time_s']:.0f} ms"
                          for c, m in rows.items())
        beats = [rows["nn"]["convergence_time_s"] < rows[c]["convergence_time_s"]
                 for c in ("ctc", "smc")]
        lines.append(f"2. *Quicker convergence than CTC and SMC* — **{_verdict(beats)}** "
                     f"(0.01 rad initial error; time until the error stays below 5 % of its "
                     f"peak: {times}; order {order}).")
    if "gaussian" in complete:
        rows = table["gaussian"]
        order = _ranking(rows, "max_abs_torque_first_500ms_Nm")
        peaks = ", ".join(f"{c.upper()} {m['max_abs_torque_first_500ms_Nm']:.3g} N m"
                          for c, m in rows.items())
        key = "max_abs_torque_first_500ms_Nm"
        beats = [rows["nn"][key] < rows[c][key] for c in ("ctc", "smc")]
        lines.append(f"3. *Lower peak torques than CTC and SMC under disturbance* — "
                     f"**{_verdict(beats)}** (max |tau| over the first "
                     f"0.5 s: {peaks}; order {order}).")
    percent = {name: _worst(rows["nn"], "average_percentage_error", float("nan"))
               for name, rows in table.items() if "nn" in rows}
    of_range = {name: _worst(rows["nn"], "average_percentage_error_of_range", float("nan"))
                for name, rows in table.items() if "nn" in rows}
    lines.append(f"4. *NN average percentage error below 1 %* — "
                 f"**{_verdict([p < 1 for p in percent.values()])}**, with the error taken "
                 f"as 100 mean|e_i| / mean|q_d,i| (max over joints: "
                 + ", ".join(f"{name} {p:.3g} %" for name, p in percent.items())
                 + "). That reading depends on where theta = 0 is; against the range "
                 "swept, 100 mean|e_i| / (max q_d,i - min q_d,i): "
                 + ", ".join(f"{name} {p:.3g} %" for name, p in of_range.items()) + ".")
    if failed:
        lines.append("Runs that failed are left out of these checks: " + ", ".join(failed)
                     + ".")
    return lines


def _number(value, scale=1.0, spec=".4g") -> str:
    return "-" if value is None else format(scale * value, spec)


def _report(table: dict, figures: dict, seconds: float) -> str:
    head = ("| scenario | controller | RMS e [mrad] | max e [mrad] | max e after 1 s [mrad] | "
            "avg % error (max joint) | RMS pose err [um] | max |tau| [N m] | RMS tau [N m] | "
            "controller step median / p99 [us] |")
    lines = ["# rrr_pin: the paper's study, reproduced", "",
             "Produced by `rrr-pin reproduce`; every number comes from the simulations of this "
             f"run ({seconds:.1f} s). The controller's model is the paper profile (Table 1); "
             "the plant is too, except in the model_error rows, where the plant's masses "
             "and inertias are 20 % above or below the model's. 1 kHz control with "
             "zero-order hold, RK4. Errors e = q_d - q_a. Controller step: one `compute` "
             f"call (model terms + law), re-timed at up to {TIMED_STEPS} recorded states of "
             "each run.", "",
             head, "|" + "---|" * 10]
    for scenario, rows in table.items():
        for controller, m in rows.items():
            if "error" in m:
                lines.append(f"| {scenario} | {controller.upper()} | failed: "
                             f"{m['error'].replace('|', '/')} |" + " |" * 7)
                continue
            lines.append(
                f"| {scenario} | {controller.upper()} | {1e3 * m['rms_joint_error_rad']:.4g} | "
                f"{1e3 * m['max_joint_error_rad']:.4g} | "
                f"{1e3 * m['max_joint_error_after_settling_rad']:.4g} | "
                f"{_number(_worst(m, 'average_percentage_error'), spec='.3g')} | "
                f"{1e6 * m['rms_pose_error_m']:.4g} | "
                f"{m['max_abs_torque_Nm']:.4g} | {m['rms_torque_Nm']:.4g} | "
                f"{_number(m['step_time_median_us'], spec='.1f')} / "
                f"{_number(m['step_time_p99_us'], spec='.1f')} |")
    lines += ["", "## The paper's claims against these numbers", ""] + claims(table)
    lines += ["", "## Figures", ""]
    for (scenario, quantity), path in figures.items():
        paper = PAPER_FIGURES.get((scenario, quantity))
        note = f" (paper figure {paper})" if paper else ""
        lines.append(f"- {scenario} / {quantity}{note}: ![]({path.name})")
    return "\n".join(lines) + "\n"


def reproduce(out_dir: str | Path, duration: float | None = None, log=print) -> dict:
    """Run the whole study; write figures, metrics.json and REPORT.md into `out_dir`.

    Args:
        out_dir: output folder (created).
        duration: simulated time per run [s]; None for the paper's 6.3 s.
        log: progress printer (None for silence).

    Returns:
        metrics by scenario then controller; a run that failed (`RrrPinError`) has
        {"controller", "scenario", "error"} instead, and its row in REPORT.md says why.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    log = log or (lambda *_: None)
    cases = scenarios(duration)
    total = sum(len(runs) for runs in cases.values())
    started = time.perf_counter()
    table, figures, done = {}, {}, 0
    for name, runs in cases.items():
        results, table[name] = {}, {}
        for scenario in runs:
            done += 1
            t0 = time.perf_counter()
            try:
                result, metric = run(scenario)
            except RrrPinError as exc:  # one failing run must not abort the study
                table[name][scenario.controller] = {
                    "controller": scenario.controller, "scenario": name, "error": str(exc)}
                log(f"[{done:2d}/{total}] {name:16s} {scenario.controller:3s}  failed: {exc}")
                continue
            results[scenario.controller] = result
            table[name][scenario.controller] = metric
            log(f"[{done:2d}/{total}] {name:16s} {scenario.controller:3s}  "
                f"RMS e {1e3 * metric['rms_joint_error_rad']:.4f} mrad  "
                f"max |tau| {metric['max_abs_torque_Nm']:.3f} N m  "
                f"({time.perf_counter() - t0:.1f} s)")
        for quantity, make in plots.FIGURES.items() if results else ():
            path = out / f"{name}_{quantity}.png"
            figures[(name, quantity)] = plots.save(make(results, f"{name}: {quantity}"), path)
    seconds = time.perf_counter() - started
    write_text(out / "metrics.json", json.dumps(table, indent=2, allow_nan=False) + "\n")
    write_text(out / "REPORT.md", _report(table, figures, seconds))
    log(f"wrote {out / 'REPORT.md'}, metrics.json and {len(figures)} figures in {seconds:.1f} s")
    return table


def finite_metrics(table: dict) -> bool:
    """True when every run succeeded and every number in its metrics is finite (None, an
    undefined metric, counts as not finite)."""
    if any("error" in m for rows in table.values() for m in rows.values()):
        return False
    values = [v for rows in table.values() for m in rows.values() for v in m.values()
              if v is None or isinstance(v, (int, float, list))]
    flat = [x for v in values for x in (v if isinstance(v, list) else [v])]
    return all(x is not None and np.isfinite(x) for x in flat)
