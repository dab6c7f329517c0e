"""run_sweep: run a task on every point of a sweep not yet finished in its folder, saving each
record as it finishes, then the table; resumable after Ctrl-C, ``kill -9``, a crash or a lost
cluster. One run at a time may use a folder (an OS file lock)."""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ...errors import ParameterError
from . import store
from .cluster import SCHEDULER_TIMEOUT, check_scheduler, probe_scheduler, run_dask
from .local import default_workers, run_inline, run_local
from .points import normalise_points, point_key, task_parameters
from .tasks import Record, Task, task_path

log = logging.getLogger("rodbreak.studies.sweep")

#: memory of one local worker process besides its point's own arrays [bytes]: Python, numpy, numba and
#: the compiled kernels (about 220 MiB peak RSS measured for a default twist point in a fresh process)
WORKER_BYTES = 256 * 2 ** 20


@contextlib.contextmanager
def _progress(total: int, completed: int, enabled: bool, description: str) -> Iterator[Callable[[str], None]]:
    """A rich progress bar on stderr (shown only when enabled and on a terminal or in Jupyter); yields advance(status)."""
    from rich.console import Console
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                               TimeRemainingColumn)
    console = Console(stderr=True)
    show = enabled and (console.is_terminal or console.is_jupyter)
    errors = 0
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  TimeRemainingColumn(), console=console, disable=not show) as bar:
        task_id = bar.add_task(description, total=total, completed=completed)

        def advance(status: str) -> None:
            nonlocal errors
            errors += status != "ok"
            label = f"{description} ({errors} error{'s' * (errors != 1)})" if errors else description
            bar.update(task_id, advance=1, description=label)

        yield advance


def _check_options(workers: Any, retries: Any, retry_errors: Any) -> int:
    """workers (None: the CPUs available), or ParameterError for a bad workers, retries or retry_errors."""
    if workers is None:
        workers = default_workers()
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ParameterError(f"workers must be an integer >= 1 (or None for all CPUs), got {workers!r}")
    if isinstance(retries, bool) or not isinstance(retries, (int, np.integer)) or retries < 0:
        raise ParameterError(f"retries must be an integer >= 0, got {retries!r}")
    if not isinstance(retry_errors, (bool, np.bool_)):
        raise ParameterError(f"retry_errors must be True or False, got {retry_errors!r}")
    return int(workers)


def check_where(workers: int | None = None, scheduler: Any = None, point_bytes: float = 0.0,
                name: str | None = None) -> int | None:
    """Check where a sweep would run as run_sweep does, before any folder is made or point runs:
    a scheduler (its address probed), or the local workers that fit (workers_that_fit, the workers
    named name in messages). The workers to run (None with a scheduler); ParameterError or SchedulerError."""
    scheduler = check_scheduler(scheduler)
    if isinstance(scheduler, str):
        probe_scheduler(scheduler, SCHEDULER_TIMEOUT)
    if scheduler is not None:
        return None
    return workers_that_fit(workers, point_bytes, name)


def workers_that_fit(workers: int | None, point_bytes: float = 0.0, name: str | None = None) -> int:
    """The local workers to run (None: the CPUs available, fewer where their memory would not fit),
    each a process of WORKER_BYTES running a point that needs point_bytes: ParameterError where the
    workers given would need more than resources.MEMORY_FRACTION of this machine (one, in this
    process, always runs: its point's own plan was checked), naming name (default: inside a
    command its option, resources.option_label)."""
    from ...solvers.resources import MEMORY_FRACTION, current_command, gib, machine_memory, option_label

    count = _check_options(workers, 0, False)
    each, limit = WORKER_BYTES + float(point_bytes), MEMORY_FRACTION * machine_memory()
    fit = max(1, int(limit // each))
    if count == 1 or count <= fit:
        return count
    if workers is None:
        log.info("running %d worker processes, not %d: each may need %s", fit, count, gib(each))
        return fit
    name = name or (option_label("workers") if current_command() is not None else None) or "workers"
    raise ParameterError(f"{name}: {count} worker processes would need {gib(count * each)} of memory (about "
                         f"{gib(each)} each: the process and its point), more than {MEMORY_FRACTION:.0%} of "
                         f"this machine's {gib(limit / MEMORY_FRACTION)}: use at most {fit}")


def _todo(points: list[dict], results_dir: Path, retry_errors: bool) -> tuple[list[tuple[str, dict]], int]:
    """([(key, task parameters)] of the points to run, how many are finished) from the records."""
    keys = [point_key(p) for p in points]
    records = {key: store.read_record(store.record_path(results_dir, key)) for key in keys}
    finished = {key for key, r in records.items() if r and not (retry_errors and r["status"] == "error")}
    todo = [(key, task_parameters(p)) for key, p in zip(keys, points) if key not in finished]
    return todo, len(finished)


def run_sweep(task: str | Task, points: Iterable[Mapping] | pd.DataFrame, out_dir: str | os.PathLike, *,
              workers: int | None = None, scheduler: Any = None, progress: bool = True, retries: int = 0,
              retry_errors: bool = False) -> pd.DataFrame:
    """Run task on every point not yet finished in out_dir, saving each result as it finishes; the table.

    task: module-level callable or "package.module:function", called as task(point) -> dict.
    workers: local processes (default: the CPUs available; 1 runs in this process);
    scheduler: Dask address, Client or cluster (then workers is unused); it needs dask.distributed
    (the ``distributed`` extra), imported only then: without it, DistributedMissingError (a
    SchedulerError naming the extra) before out_dir is touched.
    retries: further tries of a point whose task raises before it is recorded with status
    "error". Points running when a local worker process dies are re-run one at a time, each
    in a process of its own, up to retries + 1 times (on Dask, the scheduler's
    allowed-failures decides: KilledWorker). retry_errors=True re-runs only the points recorded
    as errors (the finished ones are kept). A scheduler address must be 'scheme://host:port'
    and answer within SCHEDULER_TIMEOUT seconds (else SchedulerError, before any point runs).
    workers=1 runs in this process, so a task that crashes the process ends the sweep there.
    Returns (and writes to out_dir/results.csv and .parquet) one row per point: index,
    parameters, results (a result named like a parameter gets the prefix "result_"), key,
    status ("ok" or "error"), error (the exception's type and message), wall_time [s].
    """
    path = task_path(task)
    scheduler = check_scheduler(scheduler)
    if isinstance(scheduler, str):  # fail fast, before out_dir is touched, if nothing listens there
        probe_scheduler(scheduler, SCHEDULER_TIMEOUT)
    points = normalise_points(points)
    _check_options(workers, retries, retry_errors)
    workers = workers_that_fit(workers) if scheduler is None else int(workers or 1)
    out_dir = Path(out_dir)
    if (out_dir / store.MANIFEST_NAME).exists():  # an unreadable one is refused before anything is written
        store.read_manifest(out_dir)
    else:
        store.check_no_foreign_results(out_dir)
    results_dir = out_dir / store.RESULTS_DIR
    results_dir.mkdir(parents=True, exist_ok=True)
    with store.exclusive(out_dir):
        store.remove_temporaries(out_dir, results_dir)
        store.write_manifest(out_dir, path, points)
        todo, n_finished = _todo(points, results_dir, retry_errors)
        if n_finished:
            log.info("%s: %d of %d points already done, %d to run", out_dir, n_finished, len(points), len(todo))
        with _progress(len(points), n_finished, progress, path) as advance:

            def on_record(key: str, params: dict, record: Record) -> None:
                store.save_record(results_dir, key, params, record)
                advance(record["status"])

            try:
                if not todo:
                    pass
                elif scheduler is not None:
                    run_dask(todo, path, scheduler, int(retries), on_record)
                elif workers == 1:
                    run_inline(todo, path, int(retries), on_record)
                else:
                    run_local(todo, path, workers, int(retries), on_record)
            except BaseException:  # Ctrl-C, lost cluster, ...: the table so far, then stop
                with contextlib.suppress(Exception):
                    store.write_table(out_dir, store.build_table(points, results_dir))
                raise
        table = store.build_table(points, results_dir)
        store.write_table(out_dir, table)
    return table
