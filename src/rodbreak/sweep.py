"""Parameter sweeps: point sets (grids, lists, seeded ensembles) and a resumable runner.

A sweep runs a task, any importable module-level callable ``task(point: dict) -> dict``
(e.g. ``rodbreak.protocols:run_point``), on every point of a list of points, on a local
process pool (default), in this process (``workers=1``) or on a Dask cluster
(``scheduler=...``). Layout of ``out_dir``:

- ``sweep.json``: the manifest: the task's import path and the point list;
- ``results/<key>.json``: one record per finished point, written atomically the moment it
  finishes (key: a hash of the point's canonical JSON);
- ``results.csv`` and ``results.parquet``: the table, one row per point.

Resuming (calling ``run_sweep`` again with the same out_dir after Ctrl-C, ``kill -9``, a crash
or a lost cluster) runs only the points without a record. Finished points are never
recomputed; a point that was running when the sweep stopped is run again and ends with one
record. The same task and the same points, in any order, resume; a superset of the points
extends the sweep (only the new points run); anything else is refused with a SweepError,
so that one folder never mixes two sweeps. One run_sweep at a time may use a folder (POSIX
lock).

Limits: grid_points and ensemble_points refuse more than MAX_POINTS points before building
them; a Dask address must be 'scheme://host:port' and answer within SCHEDULER_TIMEOUT
seconds (SchedulerError, before out_dir is touched for tcp addresses).

Point keys ``index`` and ``sample`` are labels: they go into the table but are neither
passed to the task nor part of the key. ``seed`` (from ensembles) is a parameter. Keys hash
values exactly: 1 and 1.0 are different points.

Local processes are started with "spawn" (safe with threads and numba/OpenMP in the parent),
so a script that calls run_sweep needs the usual ``if __name__ == "__main__":`` guard, and the
task must live in an importable module (not __main__ or a notebook cell). Dask workers must be
able to import rodbreak and the task's module.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import hashlib
import importlib
import io
import itertools
import json
import logging
import math
import multiprocessing
import os
import signal
import socket
import threading
import time
import traceback
import uuid
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures.process import BrokenProcessPool
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .material import ParameterError

log = logging.getLogger(__name__)

META_KEYS = ("index", "sample")
STATUS_COLUMNS = ("key", "status", "error", "wall_time")
MANIFEST_NAME = "sweep.json"
RESULTS_DIR = "results"
TABLE_NAMES = ("results.csv", "results.parquet")
DISTRIBUTIONS = ("normal", "lognormal", "uniform", "fixed")
MANIFEST_FORMAT = 1
TEMPORARY_TAG = "rodbreak-partial"
#: most points one sweep may have (grid_points, ensemble_points and `rodbreak sweep` refuse more,
#: before building anything): each point costs memory, a record file and a manifest entry
MAX_POINTS = 1_000_000
#: seconds to wait for a Dask scheduler to answer before giving up
SCHEDULER_TIMEOUT = 10.0
DASK_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx", "inproc")

Task = Callable[[dict], dict]
Record = dict[str, Any]
OnRecord = Callable[[str, dict, Record], None]


class SweepError(ParameterError):
    """out_dir holds a different sweep (other task or points) or is in use by another run."""


class SchedulerError(ParameterError):
    """The Dask scheduler address is malformed or no scheduler answers there."""


def check_point_count(n_points: int, detail: str = "") -> int:
    """n_points, or ParameterError if it exceeds MAX_POINTS (detail says where the count comes from)."""
    if n_points > MAX_POINTS:
        raise ParameterError(
            f"the sweep would have {n_points:,} points{f' ({detail})' if detail else ''}, more than the "
            f"limit of {MAX_POINTS:,} points per sweep; use fewer grid values or samples, or split it "
            "into several sweeps (each with its own output folder)")
    return n_points


# --- points ---------------------------------------------------------------------------------

def plain(value: Any) -> Any:
    """The value in plain JSON types: numpy scalars become numbers, arrays and tuples lists."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


def canonical_json(value: Any) -> str:
    """Canonical JSON text (sorted keys, no spaces, no NaN) of plain(value)."""
    return json.dumps(plain(value), sort_keys=True, separators=(",", ":"), allow_nan=False)


def task_parameters(point: Mapping) -> dict:
    """The point without its labels (META_KEYS): what the task receives and the key hashes."""
    return {k: v for k, v in point.items() if k not in META_KEYS}


def point_key(point: Mapping) -> str:
    """Stable key of a point: 20 hex digits of the SHA-256 of its parameters' canonical JSON."""
    return hashlib.sha256(canonical_json(task_parameters(point)).encode()).hexdigest()[:20]


def grid_points(**axes: Iterable) -> list[dict]:
    """Cartesian product of named value lists, last axis fastest: [{"index": i, name: value}]."""
    if not axes:
        raise ParameterError("grid_points needs at least one axis, e.g. grid_points(twist=[0.0, 3.14])")
    values = {}
    for name, axis in axes.items():
        if name in META_KEYS:
            raise ParameterError(f"grid axis name must not be one of the labels {META_KEYS}, got {name!r}")
        try:
            if isinstance(axis, (str, bytes, Mapping)):
                raise TypeError
            values[name] = [plain(v) for v in axis]
        except TypeError:
            raise ParameterError(f"grid axis {name} must be a list of values, got {axis!r}") from None
        if not values[name]:
            raise ParameterError(f"grid axis {name} must hold at least one value, got none")
    check_point_count(math.prod(len(v) for v in values.values()),
                      " x ".join(f"{len(v)} {name}" for name, v in values.items()))
    combos = itertools.product(*values.values())
    return [{"index": i, **dict(zip(values, combo))} for i, combo in enumerate(combos)]


def list_points(records: Iterable[Mapping] | pd.DataFrame) -> list[dict]:
    """Points from mappings or DataFrame rows (one point each), each with its index."""
    if isinstance(records, pd.DataFrame):
        records = records.to_dict(orient="records")
    points = []
    for i, record in enumerate(records):
        if not isinstance(record, Mapping):
            raise ParameterError(f"records must be mappings of parameter name to value; "
                                 f"record {i} is a {type(record).__name__}")
        points.append({"index": i, **{str(k): plain(v) for k, v in record.items() if k != "index"}})
    return points


def _check_distribution(name: str, spec: Any) -> None:
    """Raise ParameterError unless spec is a valid distribution spec for parameter name."""
    forms = {"normal": "('normal', mean, sd) with sd >= 0",
             "lognormal": "('lognormal', median, sigma) with median > 0, sigma >= 0",
             "uniform": "('uniform', low, high) with low <= high",
             "fixed": "('fixed', value)"}
    if name in META_KEYS or name == "seed":
        raise ParameterError(f"distributions must not set the labels {META_KEYS} or 'seed', got {name!r}")
    if not isinstance(spec, (tuple, list)) or not spec or spec[0] not in forms:
        raise ParameterError(f"distribution for {name} must be one of {'; '.join(forms.values())}, got {spec!r}")
    kind, args = spec[0], spec[1:]
    if kind == "fixed":
        ok = len(args) == 1
    else:
        ok = (len(args) == 2 and all(isinstance(a, (int, float, np.number)) and not isinstance(a, bool)
                                     and math.isfinite(a) for a in args))
        if ok:
            a, b = args
            ok = {"normal": b >= 0, "lognormal": a > 0 and b >= 0, "uniform": a <= b}[kind]
    if not ok:
        raise ParameterError(f"distribution for {name} must be {forms[kind]}, got {spec!r}")


def _draw(rng: np.random.Generator, spec: Sequence) -> Any:
    """One value from a checked distribution spec."""
    kind, args = spec[0], spec[1:]
    if kind == "normal":
        return float(rng.normal(args[0], args[1]))
    if kind == "lognormal":
        return float(rng.lognormal(math.log(args[0]), args[1]))
    if kind == "uniform":
        return float(rng.uniform(args[0], args[1]))
    return plain(args[0])


def _integer_seed(sequence: np.random.SeedSequence) -> int:
    """A 63-bit integer seed (fits int64 columns) from a SeedSequence."""
    return int(sequence.generate_state(1, np.uint64)[0] >> np.uint64(1))


def ensemble_points(base: Mapping | Sequence[Mapping], n_samples: int, seed: int,
                    distributions: Mapping[str, Sequence] | None = None) -> list[dict]:
    """n_samples points per base point (a dict, or a list of dicts such as a grid) with drawn parameters and their own seed.

    distributions maps a parameter to ("normal", mean, sd), ("lognormal", median, sigma),
    ("uniform", low, high) or ("fixed", value); drawn values replace the base's. Sample i of
    base point b uses SeedSequence(seed).spawn(n_samples)[i] (single dict) or
    SeedSequence(seed).spawn(len(base))[b].spawn(n_samples)[i] (list), split in two: one
    stream draws the parameters (in sorted name order), the other gives the point's integer
    "seed". So more samples or more base points keep the earlier ones unchanged.
    """
    if isinstance(n_samples, bool) or not isinstance(n_samples, (int, np.integer)) or n_samples < 1:
        raise ParameterError(f"n_samples must be an integer >= 1, got {n_samples!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ParameterError(f"seed must be an integer >= 0, got {seed!r}")
    distributions = dict(distributions or {})
    for name, spec in distributions.items():
        _check_distribution(name, spec)
    root = np.random.SeedSequence(int(seed))
    single = isinstance(base, Mapping)
    bases = [base] if single else list(base)
    if not bases:
        raise ParameterError("base must be a dict or a non-empty list of dicts, got an empty list")
    check_point_count(len(bases) * int(n_samples), f"{len(bases)} base point(s) x {int(n_samples)} samples")
    sequences = [root] if single else root.spawn(len(bases))
    points = []
    for base_point, base_sequence in zip(bases, sequences):
        params = {str(k): plain(v) for k, v in task_parameters(base_point).items()}
        if "seed" in params:
            raise ParameterError("base points must not have a 'seed'; ensemble_points gives each sample its own")
        for sample, sample_sequence in enumerate(base_sequence.spawn(int(n_samples))):
            draw_sequence, seed_sequence = sample_sequence.spawn(2)
            rng = np.random.default_rng(draw_sequence)
            drawn = {name: _draw(rng, distributions[name]) for name in sorted(distributions)}
            points.append({"index": len(points), "sample": sample, **params, **drawn,
                           "seed": _integer_seed(seed_sequence)})
    return points


def _normalise_points(points: Iterable[Mapping] | pd.DataFrame) -> list[dict]:
    """Points as plain-JSON dicts with index = position; ParameterError for bad or repeated points."""
    if isinstance(points, pd.DataFrame):
        points = list_points(points)
    normalised, seen = [], {}
    for i, point in enumerate(points):
        if not isinstance(point, Mapping):
            raise ParameterError(f"points must be dicts of parameters; point {i} is a {type(point).__name__}")
        point = {"index": i, **{str(k): plain(v) for k, v in point.items() if k != "index"}}
        try:
            key = point_key(point)
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"point {i} must hold plain JSON values (numbers, strings, lists; "
                                 f"no NaN or inf): {exc}") from None
        if key in seen:
            raise ParameterError(f"points {seen[key]} and {i} have the same parameters; each point must be unique")
        seen[key] = i
        normalised.append(point)
    if not normalised:
        raise ParameterError("points must hold at least one point, got none")
    return normalised


# --- tasks ----------------------------------------------------------------------------------

@lru_cache(maxsize=None)
def load_task(path: str) -> Task:
    """The callable at an import path "package.module:function"."""
    module_name, _, qualname = path.partition(":")
    if not module_name or not qualname:
        raise ParameterError(f"task must be an import path 'package.module:function', got {path!r}")
    try:
        obj = importlib.import_module(module_name)
    except ImportError as exc:
        raise ParameterError(f"task module {module_name!r} cannot be imported: {exc}") from None
    for attr in qualname.split("."):
        if not hasattr(obj, attr):
            raise ParameterError(f"task {path!r}: {module_name} has no attribute {qualname!r}")
        obj = getattr(obj, attr)
    if not callable(obj):
        raise ParameterError(f"task {path!r} is not callable")
    return obj


def task_path(task: str | Task) -> str:
    """The import path "module:qualname" of a task given as a module-level callable or a path string."""
    if isinstance(task, str):
        path = task.strip()
        if ":" not in path:
            module, _, name = path.rpartition(".")
            path = f"{module}:{name}"
        load_task(path)
        return path
    module, qualname = getattr(task, "__module__", None), getattr(task, "__qualname__", None)
    if not callable(task) or not module or not qualname or "<" in qualname:
        raise ParameterError(f"task must be a module-level function or 'package.module:function', got {task!r}")
    if module == "__main__":
        raise ParameterError(f"task {qualname} is defined in __main__, which worker processes and a resumed "
                             "sweep cannot import; move it into a module and pass it or 'module:function'")
    path = f"{module}:{qualname}"
    if load_task(path) is not task:
        raise ParameterError(f"task {path} does not import back as the same object; pass a module-level function")
    return path


def _worker_name() -> str:
    """host:pid of this process."""
    return f"{socket.gethostname()}:{os.getpid()}"


def _plain_result(result: Any) -> dict:
    """The task's result as a dict of plain JSON values (NaN and inf as null: strict JSON), or TypeError."""
    from .io import json_ready

    if not isinstance(result, Mapping):
        raise TypeError(f"task must return a dict, got {type(result).__name__}")
    return json.loads(json.dumps(json_ready(plain(result)), allow_nan=False))


def execute(params: dict, path: str, retries: int = 0) -> Record:
    """Run the task at path on one point here; an exception is retried `retries` times, then recorded."""
    task = load_task(path)
    wall_time, error, trace = 0.0, None, None
    for attempt in range(1, retries + 2):
        start = time.perf_counter()
        try:
            result = _plain_result(task(dict(params)))
        except Exception as exc:
            wall_time += time.perf_counter() - start
            error, trace = f"{type(exc).__name__}: {exc}", traceback.format_exc()
            continue
        wall_time += time.perf_counter() - start
        return {"status": "ok", "result": result, "error": None, "wall_time": wall_time,
                "attempts": attempt, "worker": _worker_name()}
    return {"status": "error", "result": None, "error": error, "traceback": trace,
            "wall_time": wall_time, "attempts": retries + 1, "worker": _worker_name()}


def _crash_record(message: str, attempts: int) -> Record:
    """Error record for a point whose worker process died."""
    return {"status": "error", "result": None, "error": message, "wall_time": None, "attempts": attempts}


# --- files ----------------------------------------------------------------------------------

def write_atomic(path: Path, data: bytes) -> None:
    """Write bytes to path atomically: temporary file in the same folder, flush, fsync, os.replace."""
    path = Path(path)
    temporary = path.with_name(f".{path.name}.{TEMPORARY_TAG}-{os.getpid()}-{uuid.uuid4().hex[:8]}.tmp")
    try:
        with open(temporary, "xb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise
    with contextlib.suppress(OSError, AttributeError):
        folder = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(folder)
        finally:
            os.close(folder)


def _remove_temporaries(*folders: Path) -> None:
    """Delete temporary files left by an interrupted write_atomic."""
    for folder in folders:
        for temporary in folder.glob(f".*.{TEMPORARY_TAG}-*.tmp"):
            with contextlib.suppress(OSError):
                temporary.unlink()


def _read_record(path: Path) -> Record | None:
    """The finished point's record at path, or None if missing or unreadable."""
    try:
        record = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict) or record.get("status") not in ("ok", "error"):
        return None
    return record


def _save_record(results_dir: Path, key: str, params: dict, record: Record) -> None:
    """Write one finished point's record to results_dir/<key>.json."""
    record = {"key": key, "point": params, **record, "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    write_atomic(results_dir / f"{key}.json", json.dumps(record, indent=1).encode())


@contextlib.contextmanager
def _exclusive(out_dir: Path) -> Iterator[None]:
    """Hold an exclusive lock on out_dir (POSIX flock, freed when the process dies) or raise SweepError."""
    try:
        import fcntl
    except ImportError:  # Windows: no lock
        yield
        return
    with open(out_dir / ".sweep.lock", "a") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise SweepError(f"out_dir {out_dir} is in use by another run_sweep; wait for it or use another out_dir") from None
        yield


def _read_manifest(out_dir: Path) -> dict:
    """The manifest out_dir/sweep.json."""
    manifest_file = Path(out_dir) / MANIFEST_NAME
    if not manifest_file.exists():
        raise SweepError(f"out_dir {out_dir} holds no sweep ({MANIFEST_NAME} is missing)")
    return json.loads(manifest_file.read_text())


def _write_manifest(out_dir: Path, path: str, points: list[dict]) -> None:
    """Create or check out_dir/sweep.json: same task, and the same points or a superset (then extend it)."""
    manifest_file = out_dir / MANIFEST_NAME
    keys = [point_key(p) for p in points]
    now = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    created = now
    if manifest_file.exists():
        old = _read_manifest(out_dir)
        if old.get("task") != path:
            raise SweepError(f"out_dir {out_dir} holds a sweep of task {old.get('task')}, not {path}; use another out_dir")
        missing = set(old["keys"]) - set(keys)
        if missing:
            raise SweepError(f"points differ from {manifest_file}: {len(missing)} of its {len(old['keys'])} points "
                             f"are not among the {len(keys)} given; pass the same points (any order) or a "
                             "superset, or use another out_dir")
        if old["points"] == points:
            return
        created = old.get("created", now)
        log.info("%s: extending the sweep from %d to %d points", out_dir, len(old["keys"]), len(keys))
    elif any((out_dir / RESULTS_DIR).glob("*.json")):
        raise SweepError(f"out_dir {out_dir} has results but no {MANIFEST_NAME}; use another out_dir")
    from . import __version__
    manifest = {"format": MANIFEST_FORMAT, "task": path, "n_points": len(points), "created": created,
                "updated": now, "rodbreak": __version__, "keys": keys, "points": points}
    write_atomic(manifest_file, json.dumps(manifest, indent=1).encode())


# --- table ----------------------------------------------------------------------------------

def _cell(value: Any) -> Any:
    """A table cell: lists and dicts as JSON text, everything else as is."""
    return json.dumps(value) if isinstance(value, (list, dict)) else value


def _table(points: list[dict], results_dir: Path) -> pd.DataFrame:
    """One row per point: index, parameters, results, key, status, error, wall_time."""
    parameter_names = list(dict.fromkeys(k for p in points for k in p if k != "index"))
    reserved = {"index", *parameter_names, *STATUS_COLUMNS}
    result_names: dict[str, None] = {}
    rows = []
    for point in points:
        key = point_key(point)
        record = _read_record(results_dir / f"{key}.json")
        row = {name: _cell(value) for name, value in point.items()}
        for name, value in ((record or {}).get("result") or {}).items():
            name = f"result_{name}" if name in reserved else name
            result_names[name] = None
            row[name] = _cell(value)
        row.update(key=key, status=record["status"] if record else "pending",
                   error=record.get("error") if record else None,
                   wall_time=record.get("wall_time") if record else None)
        rows.append(row)
    columns = ["index", *parameter_names, *result_names, *STATUS_COLUMNS]
    return pd.DataFrame(rows, columns=columns)


def collect_results(out_dir: str | os.PathLike) -> pd.DataFrame:
    """The table of the sweep in out_dir as it stands (status "pending" for unfinished points)."""
    out_dir = Path(out_dir)
    return _table(_read_manifest(out_dir)["points"], out_dir / RESULTS_DIR)


def saved_points(out_dir: str | os.PathLike) -> tuple[int, int]:
    """(points with a saved record, points) of the sweep in out_dir; (0, 0) if it holds none yet."""
    out_dir = Path(out_dir)
    try:
        keys = _read_manifest(out_dir)["keys"]
    except (SweepError, OSError, ValueError, KeyError):
        return 0, 0
    return sum((out_dir / RESULTS_DIR / f"{key}.json").is_file() for key in keys), len(keys)


def _parquet_frame(table: pd.DataFrame) -> pd.DataFrame:
    """The table with mixed-type object columns as text, which parquet can store."""
    table = table.copy()
    for name in table.columns[table.dtypes == object]:
        present = [v for v in table[name] if v is not None and not (isinstance(v, float) and math.isnan(v))]
        if len({type(v) for v in present}) > 1:
            table[name] = [None if v is None or (isinstance(v, float) and math.isnan(v)) else str(v)
                           for v in table[name]]
    return table


def _write_table(out_dir: Path, table: pd.DataFrame) -> None:
    """Write results.csv and results.parquet atomically."""
    write_atomic(out_dir / TABLE_NAMES[0], table.to_csv(index=False).encode())
    buffer = io.BytesIO()
    _parquet_frame(table).to_parquet(buffer, index=False)
    write_atomic(out_dir / TABLE_NAMES[1], buffer.getvalue())


# --- runners --------------------------------------------------------------------------------

def _run_inline(todo: list[tuple[str, dict]], path: str, retries: int, on_record: OnRecord) -> None:
    """Run the points one after the other in this process."""
    for key, params in todo:
        on_record(key, params, execute(params, path, retries))


def _worker_init() -> None:
    """Worker start: ignore Ctrl-C (the sweep stops the workers) and exit if the sweep process dies."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()

    def exit_when_orphaned() -> None:
        while os.getppid() == parent:
            time.sleep(0.25)
        os._exit(1)

    threading.Thread(target=exit_when_orphaned, name="rodbreak-sweep-orphan-watch", daemon=True).start()


def _new_pool(workers: int) -> cf.ProcessPoolExecutor:
    """A pool of spawned worker processes (no fork: safe with threads and numba/OpenMP in the parent)."""
    return cf.ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                                  initializer=_worker_init)


def _stop_pool(pool: cf.ProcessPoolExecutor) -> None:
    """Cancel queued points and end the worker processes now, without waiting for running points."""
    if hasattr(pool, "terminate_workers"):  # Python >= 3.14
        with contextlib.suppress(Exception):
            pool.terminate_workers()
        return
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        with contextlib.suppress(Exception):
            process.terminate()


def _drain_pool(queue: deque, path: str, workers: int, retries: int, on_record: OnRecord) -> list[tuple[str, dict]]:
    """Run queued points on one pool, at most one per worker at a time; the points running when a worker died."""
    pool = _new_pool(workers)
    running: dict[cf.Future, tuple[str, dict]] = {}
    suspects: list[tuple[str, dict]] = []
    try:
        while queue or running:
            with contextlib.suppress(BrokenProcessPool):  # a worker died: the running futures tell which points
                while queue and len(running) < workers:
                    running[pool.submit(execute, queue[0][1], path, retries)] = queue[0]
                    queue.popleft()
            if not running:  # broke with nothing running: go on with a new pool
                break
            done, _ = cf.wait(running, return_when=cf.FIRST_COMPLETED)
            if any(isinstance(future.exception(), BrokenProcessPool) for future in done):
                cf.wait(running)
            for future in [f for f in running if f.done()]:
                if isinstance(future.exception(), BrokenProcessPool):
                    suspects.append(running.pop(future))
                else:
                    on_record(*running.pop(future), future.result())
            if suspects:
                log.warning("a worker process died; re-running %d point(s) one at a time", len(suspects))
                break
    except BaseException:
        _stop_pool(pool)
        raise
    pool.shutdown()
    return suspects


def _run_isolated(key: str, params: dict, path: str, retries: int, on_record: OnRecord) -> None:
    """Run a point in a process of its own; record an error if it kills that process retries + 1 times."""
    for attempt in range(1, retries + 2):
        pool = _new_pool(1)
        try:
            record = pool.submit(execute, params, path, retries).result()
        except BrokenProcessPool:
            pool.shutdown()
            continue
        except BaseException:
            _stop_pool(pool)
            raise
        pool.shutdown()
        on_record(key, params, record)
        return
    on_record(key, params, _crash_record(
        f"WorkerDied: the worker process died while running this point ({retries + 1} time(s) "
        "in a process of its own), e.g. a segfault, os._exit or the memory limit", retries + 1))


def _run_local(todo: list[tuple[str, dict]], path: str, workers: int, retries: int, on_record: OnRecord) -> None:
    """Run the points on local worker processes; points running when a worker dies are re-run alone."""
    queue, suspects = deque(todo), []
    while queue:
        suspects += _drain_pool(queue, path, min(workers, len(queue)), retries, on_record)
    for key, params in suspects:
        _run_isolated(key, params, path, retries, on_record)


def _split_address(address: str) -> tuple[str, str, int | None]:
    """(scheme, host, port) of a scheduler address 'scheme://host:port' (scheme tcp if left out)."""
    scheme, sep, location = address.partition("://")
    if not sep:
        scheme, location = "tcp", address
    if scheme in ("inproc", "ucx"):
        return scheme, location, None
    host, colon, port = location.rpartition(":")
    host = host[1:-1] if host.startswith("[") and host.endswith("]") else host  # [IPv6]
    if not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError("host:port")
    return scheme, host, int(port)


def check_scheduler(scheduler: Any) -> Any:
    """The scheduler as run_sweep takes it (an address string is stripped and its form checked),
    or SchedulerError for an address that is not 'scheme://host:port' with a Dask scheme."""
    if scheduler is None:
        return None
    if not isinstance(scheduler, str):
        from distributed import Client
        if isinstance(scheduler, Client) or hasattr(scheduler, "scheduler_address"):
            return scheduler
        raise SchedulerError(f"scheduler must be an address like 'tcp://host:8786', a dask.distributed "
                             f"Client or a cluster object, got {scheduler!r}")
    address = scheduler.strip()
    scheme = address.partition("://")[0] if "://" in address else "tcp"
    try:
        if scheme not in DASK_SCHEMES:
            raise ValueError("scheme")
        _split_address(address)
    except ValueError:
        raise SchedulerError(f"scheduler must be a Dask address like 'tcp://host:8786' (schemes: "
                             f"{', '.join(DASK_SCHEMES)}), got {scheduler!r}") from None
    return address


def _probe_scheduler(address: str, timeout: float) -> None:
    """SchedulerError at once if nothing listens at a tcp address (refused, unknown host) or after timeout."""
    scheme, host, port = _split_address(address)
    if scheme != "tcp":
        return
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as exc:
        reason = f"no answer within {timeout:g} s" if isinstance(exc, TimeoutError) else (exc.strerror or str(exc))
        raise SchedulerError(f"cannot reach the Dask scheduler at {address}: {reason}; check the address "
                             "and that the scheduler is running") from None


def _abandon_client(exc: BaseException) -> None:
    """Mark the Client whose constructor raised exc as closed, so that its __del__ does not wait
    (twice the timeout) and print a traceback at exit."""
    from distributed import Client
    tb = exc.__traceback__
    while tb is not None:
        client = tb.tb_frame.f_locals.get("self")
        if isinstance(client, Client):
            with contextlib.suppress(Exception):
                client._loop_runner.stop()
            with contextlib.suppress(Exception):
                client.status = "closed"
            return
        tb = tb.tb_next


@contextlib.contextmanager
def _dask_client(scheduler: Any) -> Iterator[Any]:
    """A dask.distributed Client for an address, a cluster object or a Client (used as is)."""
    from distributed import Client
    scheduler = check_scheduler(scheduler)
    if isinstance(scheduler, Client):
        yield scheduler
        return
    address = scheduler if isinstance(scheduler, str) else scheduler.scheduler_address
    try:
        client = Client(scheduler, set_as_default=False, timeout=SCHEDULER_TIMEOUT)
    except (OSError, ValueError, TypeError) as exc:  # TimeoutError is an OSError
        _abandon_client(exc)
        raise SchedulerError(f"cannot connect to the Dask scheduler at {address}: "
                             f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None
    with client:
        yield client


def _run_dask(todo: list[tuple[str, dict]], path: str, scheduler: Any, retries: int, on_record: OnRecord) -> None:
    """Run the points on a Dask cluster (client.map + as_completed); a point that kills workers is an error."""
    from distributed import KilledWorker, as_completed
    run_id = uuid.uuid4().hex[:8]
    with _dask_client(scheduler) as client:
        keys = [f"rodbreak-sweep-{key}-{run_id}" for key, _ in todo]
        futures = client.map(execute, [params for _, params in todo], [path] * len(todo),
                             [retries] * len(todo), key=keys, pure=False)
        points = dict(zip(keys, todo))
        try:
            for future in as_completed(futures, loop=client.loop):
                key, params = points[future.key]
                try:
                    record = future.result()
                except KilledWorker as exc:
                    record = _crash_record(f"KilledWorker: {exc}", 1)
                on_record(key, params, record)
        except BaseException:
            client.cancel(futures)
            raise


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


def _default_workers() -> int:
    """CPUs this process may use (its affinity where the OS tells it, else os.cpu_count())."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


def run_sweep(task: str | Task, points: Iterable[Mapping] | pd.DataFrame, out_dir: str | os.PathLike, *,
              workers: int | None = None, scheduler: Any = None, progress: bool = True, retries: int = 0,
              retry_errors: bool = False) -> pd.DataFrame:
    """Run task on every point not yet finished in out_dir, saving each result as it finishes; the table.

    task: module-level callable or "package.module:function", called as task(point) -> dict.
    workers: local processes (default: the CPUs available; 1 runs in this process);
    scheduler: Dask address, Client or cluster (then workers is unused).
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
        _probe_scheduler(scheduler, SCHEDULER_TIMEOUT)
    points = _normalise_points(points)
    if workers is None:
        workers = _default_workers()
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ParameterError(f"workers must be an integer >= 1 (or None for all CPUs), got {workers!r}")
    if isinstance(retries, bool) or not isinstance(retries, (int, np.integer)) or retries < 0:
        raise ParameterError(f"retries must be an integer >= 0, got {retries!r}")
    if not isinstance(retry_errors, (bool, np.bool_)):
        raise ParameterError(f"retry_errors must be True or False, got {retry_errors!r}")
    out_dir = Path(out_dir)
    results_dir = out_dir / RESULTS_DIR
    results_dir.mkdir(parents=True, exist_ok=True)
    with _exclusive(out_dir):
        _remove_temporaries(out_dir, results_dir)
        _write_manifest(out_dir, path, points)
        keys = [point_key(p) for p in points]
        records = {key: _read_record(results_dir / f"{key}.json") for key in keys}
        finished = {key for key, r in records.items() if r and not (retry_errors and r["status"] == "error")}
        todo = [(key, task_parameters(p)) for key, p in zip(keys, points) if key not in finished]
        if finished:
            log.info("%s: %d of %d points already done, %d to run", out_dir, len(finished), len(points), len(todo))
        with _progress(len(points), len(finished), progress, path) as advance:

            def on_record(key: str, params: dict, record: Record) -> None:
                _save_record(results_dir, key, params, record)
                advance(record["status"])

            try:
                if not todo:
                    pass
                elif scheduler is not None:
                    _run_dask(todo, path, scheduler, int(retries), on_record)
                elif workers == 1:
                    _run_inline(todo, path, int(retries), on_record)
                else:
                    _run_local(todo, path, int(workers), int(retries), on_record)
            except BaseException:  # Ctrl-C, lost cluster, ...: the table so far, then stop
                with contextlib.suppress(Exception):
                    _write_table(out_dir, _table(points, results_dir))
                raise
        table = _table(points, results_dir)
        _write_table(out_dir, table)
    return table


__all__ = ["grid_points", "list_points", "ensemble_points", "run_sweep", "collect_results", "point_key",
           "task_path", "load_task", "execute", "write_atomic", "SweepError", "SchedulerError", "DISTRIBUTIONS",
           "MAX_POINTS", "SCHEDULER_TIMEOUT", "check_point_count", "check_scheduler", "saved_points"]
