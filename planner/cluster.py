"""Running many independent tasks on ``dask.distributed`` (batch libraries, palettes).

`cluster(scheduler, workers)` gives a `distributed.Client`: with no scheduler address it
starts a `distributed.LocalCluster` of ``workers`` processes (default: the CPU count), one
thread each, no dashboard, and closes it at the end of the block; with an address
(``tcp://HOST:PORT``) it connects to that cluster, whose workers need only the planner
installed. `run_tasks` submits tasks and hands each result to a callback in the client's
process as it arrives, so that the caller writes results as they come and memory does
not grow with the number of tasks: at most ``in_flight`` tasks are submitted at a time.

A task is a plain picklable callable and its argument. A task raising an exception is a
*failure* of that task: it is passed to ``on_error`` and the others go on. Dask re-runs a
task whose worker died (up to the scheduler's ``allowed-failures``); the callback is called
once per task, whatever happened on the workers, so a result is never lost or duplicated.

``dask.distributed`` is imported only when a cluster is started, so the rest of the
planner does not pay for its import.
"""

from __future__ import annotations

import contextlib
import os
import uuid
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any

from planner.errors import InputError, PlannerError

#: How many tasks per worker are kept submitted (queued or running) at a time.
IN_FLIGHT_PER_WORKER = 4


def default_workers() -> int:
    """The number of worker processes of a local cluster by default: the CPUs this
    process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def check_workers(workers: int | None) -> int:
    """``workers`` checked (an integer ≥ 1), or the default when None."""
    if workers is None:
        return default_workers()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"--workers must be an integer ≥ 1, got {workers!r}",
                         name="--workers", value=workers, valid="an integer ≥ 1")
    return workers


def check_scheduler(address: str | None) -> str | None:
    """A scheduler address checked: ``tcp://HOST:PORT`` (or another Dask protocol:
    ``tls://``, ``inproc://``, ``ucx://``); None for a local cluster."""
    if address is None:
        return None
    proto, sep, rest = address.partition("://")
    if not sep or proto not in ("tcp", "tls", "inproc", "ucx") or not rest:
        raise InputError(f"--scheduler must be an address like tcp://HOST:PORT, got "
                         f"{address!r}", name="--scheduler", value=address,
                         valid="tcp://HOST:PORT")
    return address


@contextlib.contextmanager
def cluster(scheduler: str | None = None, workers: int | None = None, *,
            timeout: float = 30.0) -> Iterator[Any]:
    """A `distributed.Client` for the block: connected to ``scheduler`` when given, else
    to a new `LocalCluster` of ``workers`` single-threaded processes (closed at the end).

    Raises:
        InputError: a malformed address or worker count.
        PlannerError: the scheduler cannot be reached within ``timeout`` s.
    """
    scheduler = check_scheduler(scheduler)
    n = check_workers(workers)
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError) as exc:
            raise PlannerError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") \
                from exc
        try:
            yield client
        finally:
            client.close()
        return
    import dask

    # Dask's nanny sets MALLOC_TRIM_THRESHOLD_=65536 in its workers, which also fixes
    # glibc's mmap threshold: numpy's large temporaries are then mapped and unmapped at
    # every call (a palette's pairs took 9 % more CPU). Left to glibc's defaults here.
    with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_":
                          None}):
        local = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                             dashboard_address=None, silence_logs=40)
    try:
        client = Client(local, timeout=timeout)
        try:
            yield client
        finally:
            client.close()
    finally:
        local.close()


@dataclass(frozen=True)
class TaskError:
    """A task that raised: its key, the exception's type name and message."""

    key: str
    kind: str
    message: str


def run_tasks(client, function: Callable[[Any], Any], tasks: Iterable[tuple[str, Any]], *,
              on_result: Callable[[str, Any], None],
              on_error: Callable[[TaskError], None] | None = None,
              in_flight: int | None = None) -> tuple[int, int]:
    """Runs ``function(argument)`` for each ``(key, argument)`` of ``tasks`` on the
    cluster of ``client`` and calls ``on_result(key, result)`` (or ``on_error``) in this
    process as each finishes, in the order they finish. Keys must be unique. At most
    ``in_flight`` tasks (default: `IN_FLIGHT_PER_WORKER` per worker) are submitted at a
    time, so ``tasks`` may be a generator of any length.

    Returns (results, errors) counts. Without ``on_error`` the first failure is raised
    (after the tasks in flight are cancelled).
    """
    from distributed import as_completed

    if in_flight is None:
        n = max(1, len(client.scheduler_info().get("workers", {})))
        in_flight = IN_FLIGHT_PER_WORKER * n
    run = uuid.uuid4().hex[:12]   # keys unique to this run on a shared scheduler
    iterator = iter(tasks)
    pending: dict[Any, str] = {}
    seen: set[str] = set()

    def submit_next() -> bool:
        try:
            key, argument = next(iterator)
        except StopIteration:
            return False
        if key in seen:
            raise ValueError(f"duplicate task key {key!r}")
        seen.add(key)
        future = client.submit(function, argument, key=f"planner-{run}-{key}", pure=False,
                               retries=0)
        pending[future] = key
        queue.add(future)
        return True

    queue = as_completed()
    for _ in range(in_flight):
        if not submit_next():
            break
    done = errors = 0
    try:
        for future in queue:
            key = pending.pop(future)
            if future.status == "finished":
                result = future.result()
                future.release()
                on_result(key, result)
                done += 1
            else:
                try:
                    exc = future.exception()
                except BaseException as cancelled:   # cancelled (its cluster went away)
                    exc = cancelled
                future.release()
                error = TaskError(key, type(exc).__name__, str(exc))
                if on_error is None:
                    raise exc
                on_error(error)
                errors += 1
            submit_next()
    finally:
        for future in list(pending):
            future.cancel()
    return done, errors


__all__ = ["IN_FLIGHT_PER_WORKER", "TaskError", "check_scheduler", "check_workers",
           "cluster", "default_workers", "run_tasks"]
