"""The Ray backend of ridelab.batch / ridelab.montecarlo (docs/distributed.md).

The driver opens a BatchSession (it owns the journal), splits the runs the journal lacks
into chunks, and submits one Ray task per chunk. Each task calls ridelab.run_chunk on the
session's payload (the batch spec and base scenario as one JSON text, put in Ray's object
store once), which runs the chunk in Rust and returns its rows as an Arrow table (IPC
stream bytes). As tasks finish, in whatever order, the driver places their rows into the
session, which journals them at once: a driver killed at any moment loses only the
chunks under way, and the same call continues from the journal. The rows are sorted by
run index at the end, so the result is the local backend's, bit for bit.
"""

from __future__ import annotations

import math
from typing import Callable, Optional

from . import _ridelab

#: Largest default chunk: about a second of quarter-car runs on one core.
MAX_CHUNK = 1000


def run_task(payload: str, runs: list, threads: int) -> bytes:
    """What one Ray task does: ridelab.run_chunk(payload, runs, threads)."""
    return _ridelab.run_chunk(payload, runs, threads)


def run_task_at(payload: str, asks: list, threads: int) -> bytes:
    """What one Ray task of an optimiser's generation does: ridelab.run_chunk_at."""
    return _ridelab.run_chunk_at(payload, asks, threads)


def default_chunk_size(pending: int, slots: int) -> int:
    """About four chunks per task slot of the cluster (so that a slow node or a retried
    task delays the end little), at most MAX_CHUNK runs, at least one."""
    return max(1, min(MAX_CHUNK, math.ceil(pending / (4 * max(1, slots)))))


def batch_on_ray(
    path,
    journal=None,
    *,
    chunk_size: Optional[int] = None,
    threads_per_task: int = 1,
    max_retries: int = 3,
    task: Optional[Callable[[str, list, int], bytes]] = None,
    on_progress: Optional[Callable[[int, int], None]] = None,
):
    try:
        import ray
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "backend='ray' needs Ray on the driver and every node: pip install 'ray>=2.40'"
        ) from e
    if chunk_size is not None and chunk_size < 1:
        raise ValueError("chunk_size: allowed: 1 or more")
    if threads_per_task < 1:
        raise ValueError("threads_per_task: allowed: 1 or more")
    if max_retries < 0:
        raise ValueError("max_retries: allowed: 0 or more")
    session = _ridelab.BatchSession(path, journal)
    pending = session.pending()
    total = session.total
    if on_progress is not None:
        on_progress(session.finished, total)
    if len(pending) == 0:
        return session.finish()
    if not ray.is_initialized():
        ray.init()
    cpus = int(ray.cluster_resources().get("CPU", 1))
    size = chunk_size or default_chunk_size(len(pending), cpus // threads_per_task)
    remote = ray.remote(task or run_task).options(
        num_cpus=threads_per_task, max_retries=max_retries
    )
    payload = ray.put(session.payload)
    refs = {}
    for start in range(0, len(pending), size):
        runs = pending[start : start + size].tolist()
        refs[remote.remote(payload, runs, threads_per_task)] = runs
    try:
        while refs:
            done, _ = ray.wait(list(refs), num_returns=1)
            for ref in done:
                runs = refs.pop(ref)
                try:
                    table = ray.get(ref)
                except Exception as e:
                    # A task's own exception arrives wrapped (RayTaskError, with Ray's
                    # traceback); name the original.
                    cause = getattr(e, "cause", None) or e
                    raise _ridelab.Error(
                        f"{path}: the chunk of runs {runs[0]} to {runs[-1]} failed on Ray: "
                        f"{type(cause).__name__}: {cause} (a worker that dies is retried "
                        f"up to {max_retries} times, an error the task raises is not); the "
                        f"finished runs are in the journal and the same call continues "
                        f"from it"
                    ) from e
                session.add(table)
                if on_progress is not None:
                    on_progress(session.finished, total)
    except BaseException:
        for ref in refs:
            ray.cancel(ref)
        session.sync()
        raise
    return session.finish()


def ray_evaluator(
    *,
    chunk_size: Optional[int] = None,
    threads_per_task: int = 1,
    max_retries: int = 3,
    task: Optional[Callable[[str, list, int], bytes]] = None,
):
    """An `evaluate(payload, asks) -> [bytes]` for ridelab.optimize that runs each
    generation's evaluations as Ray tasks (chunks of `chunk_size`, default about four
    per task slot) and returns their Arrow tables once all have finished. A task whose
    worker dies is retried by Ray; an error a task raises ends the optimisation (the
    journal keeps what finished)."""
    import ray

    if chunk_size is not None and chunk_size < 1:
        raise ValueError("chunk_size: allowed: 1 or more")
    if threads_per_task < 1:
        raise ValueError("threads_per_task: allowed: 1 or more")
    if max_retries < 0:
        raise ValueError("max_retries: allowed: 0 or more")
    if not ray.is_initialized():
        ray.init()
    remote = ray.remote(task or run_task_at).options(
        num_cpus=threads_per_task, max_retries=max_retries
    )
    state = {}

    def evaluate(payload, asks):
        if state.get("payload") != payload:
            state["payload"], state["ref"] = payload, ray.put(payload)
        cpus = int(ray.cluster_resources().get("CPU", 1))
        size = chunk_size or default_chunk_size(len(asks), cpus // threads_per_task)
        chunks = [asks[i : i + size] for i in range(0, len(asks), size)]
        refs = [remote.remote(state["ref"], c, threads_per_task) for c in chunks]
        try:
            return ray.get(refs)
        except BaseException:
            for r in refs:
                ray.cancel(r)
            raise

    return evaluate
