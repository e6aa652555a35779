"""Monte Carlo and gain sweeps: many `Scenario` rollouts on Dask, streamed to Parquet.

`run_sweep` runs a `SweepConfig` (see `rrr_pin.sweep.config` for the TOML file) serially
(``workers=0``), on a Dask `LocalCluster` started for it (default: one single-threaded worker
process a core), on an existing cluster (``scheduler="tcp://host:port"``) or on a given
`distributed.Client`; only the executor differs, every rollout goes through `run_chunk`.

Finished rows go to small Parquet part files in ``DIR/rows/`` as they arrive (the journal,
each part written to a temporary name then renamed, so a kill leaves whole parts only);
``resume=True`` skips the keys found there. At the end the journal is compacted into
``DIR/results.parquet``, one row per rollout, sorted by design index (`SCHEMA`). The client
keeps at most a few tasks in flight and one small dict per unflushed row, never per-step data.

A rollout that raises an `RrrPinError` (singularity, unreachable pose, lost assembly, torque
limit, divergence) or a `LinAlgError` becomes a row with ``ok = False``, its `status`,
`error_type` and message (`reason`); any other exception is a bug and stops the sweep (the
rows already written stay in the journal for ``resume``).
"""

from __future__ import annotations

import json
import os
import time
import uuid
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from ..atomic import write_atomic, write_text
from ..errors import RrrPinError
from .config import SweepConfig, scalar_field
from .rollout import METRIC_COLUMNS, TIMING_COLUMNS, run_rollouts

SCHEMA = pa.schema(
    [("key", pa.string()), ("index", pa.int64()), ("controller", pa.string()),
     ("variant", pa.string()), ("gains", pa.string()), ("profile", pa.string()),
     ("trajectory", pa.string()), ("disturbance", pa.string()), ("seed", pa.int64()),
     ("model_error", pa.float64()), ("initial_error", pa.float64()),
     ("duration", pa.float64()), ("control_rate", pa.float64()), ("substeps", pa.int64()),
     ("torque_limit", pa.float64()), ("ok", pa.bool_()), ("status", pa.string()),
     ("error_type", pa.string()), ("reason", pa.string()), ("failure_time_s", pa.float64())]
    + [(c, pa.float64()) for c in METRIC_COLUMNS + TIMING_COLUMNS])
"""One row per rollout: parameters (duration null = the trajectory's own), outcome, metrics."""
RESULTS_FILE, ROWS_DIR, MANIFEST_FILE = "results.parquet", "rows", "sweep.json"


SCHEDULER_TIMEOUT = 10.0
"""How long connecting to a Dask scheduler may take [s] before `SchedulerTimeout`."""


class SweepError(RrrPinError, RuntimeError):
    """A sweep cannot run in its output directory (mixing sweeps, missing --resume)."""


class SchedulerTimeout(SweepError):
    """The Dask scheduler did not answer within the deadline.

    Attributes:
        address: the scheduler's address. timeout: the deadline [s].
    """

    def __init__(self, address: str, timeout: float):
        self.address, self.timeout = address, float(timeout)
        super().__init__(f"the Dask scheduler at {address} did not answer within {timeout:g} s"
                         f" (is it a Dask scheduler, and reachable?)")


def run_chunk(rollouts: list[tuple], time_steps: bool = False) -> list[dict]:
    """Run (index, key, variant, scenario dict, torque_limit, timeout_s) tuples; return
    their rows (`rollout.run_rollouts`)."""
    return run_rollouts(rollouts, time_steps=time_steps)


def read_rows(out_dir: str | Path, columns=None) -> pa.Table:
    """Return every row in DIR's journal and results file (may hold repeats), as one table."""
    out_dir = Path(out_dir)
    files = sorted((out_dir / ROWS_DIR).glob("part-*.parquet"))
    if (out_dir / RESULTS_FILE).exists():
        files.append(out_dir / RESULTS_FILE)
    tables = [pq.read_table(f, columns=columns, schema=SCHEMA) for f in files]
    return pa.concat_tables(tables) if tables else SCHEMA.empty_table().select(
        columns or SCHEMA.names)


def load_results(out_dir: str | Path) -> pa.Table:
    """Return DIR/results.parquet (one row per rollout, sorted by design index)."""
    path = Path(out_dir) / RESULTS_FILE
    if not path.exists():
        raise SweepError(f"{path} does not exist: run the sweep into {out_dir} first (an "
                         f"interrupted one completes with resume=True / --resume)")
    return pq.read_table(path, schema=SCHEMA)


class _Journal:
    """Buffers finished rows and writes them as atomic part files in DIR/rows/."""

    def __init__(self, rows_dir: Path, flush_rows: int, flush_seconds: float):
        self.rows_dir, self.flush_rows, self.flush_seconds = rows_dir, flush_rows, flush_seconds
        self.buffer: list[dict] = []
        self.flushed_at = time.monotonic()

    def add(self, rows: list[dict]) -> None:
        self.buffer.extend(rows)
        if (len(self.buffer) >= self.flush_rows
                or time.monotonic() - self.flushed_at >= self.flush_seconds):
            self.flush()

    def flush(self) -> None:
        self.flushed_at = time.monotonic()
        if not self.buffer:
            return
        table = pa.Table.from_pylist(self.buffer, schema=SCHEMA)
        name = f"part-{time.time_ns():020d}-{uuid.uuid4().hex[:8]}.parquet"
        write_atomic(self.rows_dir / name, lambda file: pq.write_table(table, file))
        self.buffer = []


def _compact(out_dir: Path) -> pa.Table:
    """Write DIR/results.parquet: journal + old results, one row per key, by index."""
    table = read_rows(out_dir)
    keys = table.column("key").to_pylist()
    first: dict = {}
    for i, key in enumerate(keys):
        first.setdefault(key, i)
    table = table.take(sorted(first.values())).sort_by("index")
    write_atomic(out_dir / RESULTS_FILE, lambda file: pq.write_table(table, file))
    return table


def _prepare(config: SweepConfig, out_dir: Path, resume: bool) -> set[str]:
    """Create DIR, check it belongs to this sweep, and return the keys already done."""
    manifest = {"name": config.name, "rollouts": len(config.plan),
                "keys_sha256": _keys_digest(config), "config": config.raw}
    path = out_dir / MANIFEST_FILE
    (out_dir / ROWS_DIR).mkdir(parents=True, exist_ok=True)
    if path.exists():
        old = json.loads(path.read_text())
        if old.get("keys_sha256") != manifest["keys_sha256"]:
            raise SweepError(f"{out_dir} holds another sweep ({old.get('name')!r}, "
                             f"{old.get('rollouts')} rollouts); choose a new output directory")
    for stale in (out_dir / ROWS_DIR).glob(".part-*.tmp"):  # a part cut short by a kill
        stale.unlink()
    done = set(read_rows(out_dir, columns=["key"]).column("key").to_pylist())
    if done and not resume:
        raise SweepError(f"{out_dir} already holds {len(done)} rows of this sweep; pass "
                         f"resume=True (--resume) to complete it, or choose a new directory")
    write_text(path, json.dumps(manifest, indent=2, sort_keys=True))
    return done


def _keys_digest(config: SweepConfig) -> str:
    import hashlib

    return hashlib.sha256("".join(r.key for r in config.plan).encode()).hexdigest()


@dataclass(frozen=True)
class SweepOutcome:
    """What `run_sweep` did: `total` rows in the results, `ran` now, `skipped` (done before),
    `failed` rows (ok = False) in the results, `elapsed_s` wall time of this call [s]."""

    out_dir: Path
    results_path: Path
    total: int
    ran: int
    skipped: int
    failed: int
    elapsed_s: float

    @property
    def rate(self) -> float:
        """Rollouts per second of this invocation [1/s]."""
        return self.ran / self.elapsed_s if self.elapsed_s > 0 else 0.0


def _serial(chunks, task=run_chunk):
    for chunk in chunks:
        yield task(chunk)


def run_distributed(client, chunks, in_flight: int, task=run_chunk):
    """Yield the rows of each chunk run on the Dask `client` by `task` (default `run_chunk`),
    with at most `in_flight` chunks submitted at once; the chunks still in flight are
    cancelled when one raises or the caller stops."""
    from distributed import as_completed

    chunks = iter(chunks)
    outstanding = [client.submit(task, c, pure=False) for c in
                   (next(chunks, None) for _ in range(in_flight)) if c is not None]
    pending = as_completed(outstanding)
    try:
        for future in pending:
            outstanding.remove(future)
            rows = future.result()
            future.release()
            nxt = next(chunks, None)
            if nxt is not None:
                outstanding.append(client.submit(task, nxt, pure=False))
                pending.add(outstanding[-1])
            yield rows
    finally:  # a chunk raised (or the caller stopped): the chunks in flight are not wanted
        if outstanding:
            client.cancel(outstanding)


def run_sweep(config: SweepConfig | str | Path, out_dir: str | Path, *, workers=None,
              scheduler: str | None = None, client=None, resume: bool = False,
              progress: bool = True, scheduler_timeout: float = SCHEDULER_TIMEOUT
              ) -> SweepOutcome:
    """Run a sweep's missing rollouts and write DIR/results.parquet.

    Args:
        config: a `SweepConfig` or the path of its TOML file.
        out_dir: output directory DIR (created); it must be new unless `resume`.
        workers: LocalCluster worker processes (default: os.cpu_count()); 0 runs serially
            in this process without Dask.
        scheduler: address of an existing Dask scheduler ("tcp://host:port").
        client: an existing `distributed.Client` (wins over `scheduler` and `workers`).
        resume: skip the rollouts whose rows DIR already holds.
        progress: show a tqdm bar (rate, ETA) on stderr.
        scheduler_timeout: deadline for connecting to `scheduler` [s].

    Raises:
        SweepConfigError: the configuration is invalid (message names the field).
        SweepError: DIR holds another sweep, or rows of this one without `resume`.
        SchedulerTimeout: `scheduler` did not answer within `scheduler_timeout`.

    Local workers are started with the "spawn" method: a script that calls `run_sweep`
    must do so under ``if __name__ == "__main__":``.
    """
    if not isinstance(config, SweepConfig):
        config = SweepConfig.load(config)
    if workers is not None:
        workers = scalar_field("workers", workers, minimum=0, integer=True)
    out_dir = Path(out_dir)
    started = time.perf_counter()
    done = _prepare(config, out_dir, resume)
    todo = [r for r in config.plan if r.key not in done]
    timeout_s = config.option("rollout_timeout")
    task = partial(run_chunk, time_steps=config.option("time_steps"))
    journal = _Journal(out_dir / ROWS_DIR, config.option("flush_rows"),
                       config.option("flush_seconds"))
    owned = []  # cluster and client this call started, closed at the end
    try:
        if todo and client is None and (scheduler is not None or workers != 0):
            owned = _start_client(scheduler, workers, scheduler_timeout)
            client = owned[0]
        n_workers = 1 if client is None else max(
            1, len(client.scheduler_info().get("workers", {})))
        chunk = chunk_size(config, len(todo), n_workers)
        chunks = ([(r.index, r.key, r.variant, r.scenario, r.torque_limit, timeout_s)
                   for r in todo[i:i + chunk]] for i in range(0, len(todo), chunk))
        results = (_serial(chunks, task) if client is None
                   else run_distributed(client, chunks, 2 * n_workers, task))
        _consume(results, journal, len(config.plan), len(done), progress)
    finally:
        journal.flush()
        for thing in owned:
            thing.close()
    table = _compact(out_dir)
    failed = table.num_rows - sum(table.column("ok").to_pylist())
    return SweepOutcome(out_dir, out_dir / RESULTS_FILE, table.num_rows, len(todo),
                        len(done), failed, time.perf_counter() - started)


TASK_STEPS = 500_000
"""RK4 steps a Dask task aims at with [sweep].chunk = "auto" (about a second of physics):
enough that Dask's few milliseconds a task do not count, few enough for a steady bar."""


def chunk_size(config: SweepConfig, rollouts: int, workers: int) -> int:
    """Rollouts per task: [sweep].chunk, or for "auto" about `TASK_STEPS` RK4 steps of the
    first rollout's kind, and at most a quarter of each worker's share (load balance)."""
    chunk = config.option("chunk")
    if chunk != "auto":
        return int(chunk)
    if not rollouts:
        return 1
    from ..sim.scenario import TRAJECTORIES, Scenario

    spec = Scenario(**next(iter(config.plan)).scenario)
    duration = spec.duration or TRAJECTORIES[spec.trajectory]().duration
    steps = (duration * spec.control_rate + 1) * spec.substeps
    return max(1, min(int(TASK_STEPS // steps), -(-rollouts // (4 * workers))))


def _start_client(scheduler: str | None, workers: int | None,
                  timeout: float = SCHEDULER_TIMEOUT) -> list:
    """Return [client, cluster] of a LocalCluster started here (`workers` processes, default
    one a core), or [client] of the scheduler at `scheduler`."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        return [_connect(Client, scheduler, timeout)]
    cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                           processes=True, dashboard_address=None)
    try:
        return [Client(cluster), cluster]
    except BaseException:
        cluster.close()
        raise


def _connect(client_class, address: str, timeout: float):
    """`client_class(address)` or SchedulerTimeout after `timeout` [s]: Dask's own timeout
    does not bound a scheduler that accepts the connection and never answers, so the
    client is built in a daemon thread and abandoned if it does not finish in time."""
    import threading

    box: dict = {}

    def build():
        try:
            box["client"] = client_class(address, timeout=timeout)
        except BaseException as exc:  # handed to the caller below
            box["error"] = exc

    thread = threading.Thread(target=build, name="dask-connect", daemon=True)
    thread.start()
    thread.join(timeout)
    if thread.is_alive():
        raise SchedulerTimeout(address, timeout)
    if "error" in box:
        if isinstance(box["error"], (OSError, TimeoutError)):
            raise SchedulerTimeout(address, timeout) from box["error"]
        raise box["error"]
    return box["client"]


def _consume(results, journal: _Journal, total: int, done: int, progress: bool) -> None:
    from tqdm import tqdm

    failed = 0
    with tqdm(total=total, initial=done, unit="rollout", disable=not progress,
              smoothing=0.1, dynamic_ncols=True) as bar:
        for rows in results:
            journal.add(rows)
            failed += sum(not r["ok"] for r in rows)
            bar.update(len(rows))
            bar.set_postfix(failed=failed, refresh=False)
