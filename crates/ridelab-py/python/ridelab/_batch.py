"""ridelab.batch and ridelab.montecarlo: one batch file, run on this machine's threads
(backend="local") or as Ray tasks on a cluster (backend="ray"); the same rows either way.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

from . import _ridelab

BACKENDS = ("local", "ray")


def batch(
    path,
    journal=None,
    threads: Optional[int] = None,
    *,
    backend: str = "local",
    chunk_size: Optional[int] = None,
    threads_per_task: int = 1,
    max_retries: int = 3,
    task: Optional[Callable[[str, list, int], bytes]] = None,
    on_progress: Optional[Callable[[int, int], None]] = None,
) -> "_ridelab.BatchResult":
    """Runs the batch file at `path` (docs/scenarios.md, "Batches and Monte Carlo") and
    returns its BatchResult: one row per run in run order, failed runs as rows.

    journal: a file recording every finished run; a later call with the same batch
        continues from it (a journal of another batch is refused).
    backend: "local" runs on this machine's threads (`threads`, default one per core);
        "ray" runs chunks of `chunk_size` runs (default about four per CPU of the
        cluster, at most 1000) as Ray tasks on the cluster `ray.init()` connects to,
        each on `threads_per_task` threads, retried up to `max_retries` times when a
        worker dies; `task(payload, runs, threads) -> bytes` replaces what a task calls
        (default ridelab.run_chunk), e.g. to log or inject faults.
    on_progress(finished, total): called as rows arrive (Ray backend).

    The rows depend only on the batch file: not on the backend, the thread or worker
    count, the chunking, or interruptions. Ctrl-C stops cleanly (runs under way are
    journaled) and raises KeyboardInterrupt.
    """
    if backend == "local":
        if chunk_size is not None or task is not None:
            raise ValueError("chunk_size and task are options of backend='ray'")
        return _ridelab.batch(path, journal, threads)
    if backend == "ray":
        if threads is not None:
            raise ValueError("threads is an option of backend='local'; use threads_per_task")
        from ._ray import batch_on_ray

        return batch_on_ray(
            path,
            journal,
            chunk_size=chunk_size,
            threads_per_task=threads_per_task,
            max_retries=max_retries,
            task=task,
            on_progress=on_progress,
        )
    raise ValueError(f"backend: {backend!r} is not a backend; allowed: {', '.join(BACKENDS)}")


@dataclass(frozen=True)
class MonteCarloResult:
    """A Monte Carlo batch: `batch` (the BatchResult, one row per run) and `statistics`
    ({metric: {"unit", "n", "mean", "std", "sem", "mean_ci95", "min", "max",
    "percentiles"}}, as montecarlo.json of `ridelab montecarlo`)."""

    batch: "_ridelab.BatchResult"
    statistics: dict

    def to_pandas(self):
        """The statistics as a DataFrame, one row per metric (percentiles as p1..p99)."""
        import pandas as pd

        rows = {}
        for name, s in self.statistics.items():
            row = {k: v for k, v in s.items() if k not in ("mean_ci95", "percentiles")}
            row["mean_ci95_low"], row["mean_ci95_high"] = s["mean_ci95"]
            row.update(s["percentiles"])
            rows[name] = row
        return pd.DataFrame.from_dict(rows, orient="index")


def montecarlo(path, journal=None, threads: Optional[int] = None, **options) -> MonteCarloResult:
    """ridelab.batch(path, ...) with the Monte Carlo statistics of every kept metric
    (mean with its 95 % Student-t interval, std, percentiles), the numbers
    `ridelab montecarlo` writes. Takes batch()'s options (backend="ray" included)."""
    b = batch(path, journal, threads, **options)
    return MonteCarloResult(batch=b, statistics=b.statistics())


def optimize(
    path,
    journal=None,
    threads: Optional[int] = None,
    *,
    backend: str = "local",
    chunk_size: Optional[int] = None,
    threads_per_task: int = 1,
    max_retries: int = 3,
    task: Optional[Callable[[str, list, int], bytes]] = None,
) -> "_ridelab.OptimizeResult":
    """Runs the optimisation file at `path` (docs/scenarios.md, "Optimisation") as
    `ridelab optimize` does and returns its OptimizeResult (best, baseline, front,
    evaluations, objectives, best_scenario()).

    journal: a file recording every evaluation; a later call continues by replay.
    backend: "local" evaluates each generation on this machine's threads (`threads`);
        "ray" evaluates it as Ray tasks (chunk_size, threads_per_task, max_retries and
        task as for batch(); `task(payload, asks, threads) -> bytes` defaults to
        ridelab.run_chunk_at).

    The result depends only on the file: not on the backend or thread count.
    """
    if backend == "local":
        if chunk_size is not None or task is not None:
            raise ValueError("chunk_size and task are options of backend='ray'")
        return _ridelab.optimize(path, journal, threads, None)
    if backend == "ray":
        if threads is not None:
            raise ValueError("threads is an option of backend='local'; use threads_per_task")
        from ._ray import ray_evaluator

        evaluate = ray_evaluator(
            chunk_size=chunk_size,
            threads_per_task=threads_per_task,
            max_retries=max_retries,
            task=task,
        )
        return _ridelab.optimize(path, journal, None, evaluate)
    raise ValueError(f"backend: {backend!r} is not a backend; allowed: {', '.join(BACKENDS)}")
