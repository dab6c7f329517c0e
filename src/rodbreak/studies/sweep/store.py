"""Storage of a sweep in its folder: the manifest, one record per finished point, the table.

Layout of ``out_dir``:

- ``sweep.json``: the manifest: the task's import path and the point list;
- ``results/<key>.json``: one record per finished point, written atomically the moment it
  finishes (key: a hash of the point's canonical JSON);
- ``results.csv`` and ``results.parquet``: the table, one row per point (Parquet only where
  pyarrow is installed: the 'parquet' extra);
- ``.sweep.lock`` while a run uses the folder: removed when the run ends, also on an error,
  Ctrl-C or SIGTERM (which stops the run like Ctrl-C: the table so far is written, exit code
  143); only ``kill -9`` or a power cut leaves it, holding no lock then, and the next run of
  the folder removes it when it ends.

Units in the table files: every quantity is SI and its column name ends in its unit. The
parameter columns named like a point setting of rodbreak.experiments.protocols (POINT_KINDS) get the unit of
the setting's kind (twist -> twist_rad, end_distance -> end_distance_m, speed -> speed_m_s,
sigma_c -> sigma_c_pa, duration -> duration_s; io.tables.unit_column), wall_time is wall_time_s,
and a result already named like such a file column gets the prefix "result_" (the
end_distance_m a twist point's run reports beside its end_distance_m parameter is
result_end_distance_m). Results carry their units in their names themselves (run_point's
kappa_c_per_m, sigma_c_pa, ...). The table run_sweep returns and collect_results keep the
names of the points' settings, as the points were given (table["twist"]); file_table gives
the table with the file names, and read_results reads a folder's table file with them,
renaming the columns of a table written before units were in the names (its column wall_time
tells). Resuming never reads the table (only sweep.json and the records), so a sweep started
by an earlier version resumes like any other (and its table is then written with units).

Every file is written with rodbreak.output.io.atomic_write (a temporary name, fsync, os.replace).
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import math
import os
import signal
import threading
import time
from collections.abc import Iterable, Iterator
from functools import lru_cache
from pathlib import Path
from typing import Any

import pandas as pd
from filelock import FileLock, Timeout

from ...errors import ParameterError
from .points import point_key
from .tasks import Record

log = logging.getLogger("rodbreak.studies.sweep")

STATUS_COLUMNS = ("key", "status", "error", "wall_time")
MANIFEST_NAME = "sweep.json"
MANIFEST_FORMAT = 1
RESULTS_DIR = "results"
TABLE_NAMES = ("results.csv", "results.parquet")
LOCK_NAME = ".sweep.lock"
#: the tag in the names of atomic_write's temporary files
TEMPORARY_TAG = "rodbreak-partial"


#: the status column of the run time [s], and its name in the table files
WALL_TIME, WALL_TIME_FILE = "wall_time", "wall_time_s"
#: exit status of a run stopped by SIGTERM (128 + the signal number, as a shell reports it)
SIGTERM_EXIT = 128 + int(signal.SIGTERM)


class SweepError(ParameterError):
    """out_dir holds a different sweep (other task or points) or is in use by another run."""


@contextlib.contextmanager
def sigterm_raises() -> Iterator[None]:
    """While the block runs, SIGTERM raises SystemExit(SIGTERM_EXIT) instead of ending the process
    at once, so that the block's cleanup runs (only in the main thread, and only where SIGTERM
    has its default action: a handler of the application is left alone); a second SIGTERM
    ends the process as usual."""
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        yield
        return

    def stop(signum: int, frame) -> None:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        raise SystemExit(SIGTERM_EXIT)

    signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


@contextlib.contextmanager
def exclusive(out_dir: Path) -> Iterator[None]:
    """Hold out_dir/.sweep.lock (an OS file lock, freed if the process dies) or raise SweepError at
    once; the lock file is removed, while still held, when the block ends, also on an error,
    Ctrl-C or SIGTERM (sigterm_raises)."""
    path = Path(out_dir) / LOCK_NAME
    lock = FileLock(path, timeout=0)
    try:
        lock.acquire()
    except Timeout:
        raise SweepError(f"out_dir {out_dir} is in use by another run_sweep; wait for it or use another "
                         "out_dir") from None
    try:
        with sigterm_raises():
            yield
    finally:
        with contextlib.suppress(OSError):  # Windows: the lock removes its file itself on release
            path.unlink()
        lock.release()


def remove_temporaries(*folders: Path) -> None:
    """Delete the temporary files an interrupted atomic write left in folders."""
    for folder in folders:
        for temporary in folder.glob(f".*.{TEMPORARY_TAG}-*.tmp*"):
            with contextlib.suppress(OSError):
                temporary.unlink()


def record_path(results_dir: Path, key: str) -> Path:
    """Where the record of the point with key is kept."""
    return results_dir / f"{key}.json"


def read_record(path: Path) -> Record | None:
    """The finished point's record at path, or None if missing or unreadable."""
    try:
        record = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict) or record.get("status") not in ("ok", "error"):
        return None
    return record


def save_record(results_dir: Path, key: str, params: dict, record: Record) -> None:
    """Write one finished point's record to results_dir/<key>.json."""
    record = {"key": key, "point": params, **record, "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    _write_bytes(record_path(results_dir, key), json.dumps(record, indent=1).encode())


def _write_bytes(path: Path, data: bytes) -> None:
    """Write bytes to path atomically (rodbreak.output.io.atomic_write)."""
    from ...output.io import atomic_write  # here, not at import: rodbreak.output.io loads h5py, which workers need not

    with atomic_write(path, "wb") as handle:
        handle.write(data)


def has_records(results_dir: Path) -> bool:
    """Whether results_dir holds any record file (temporary files aside)."""
    return any(not p.name.startswith(".") for p in results_dir.glob("*.json"))


def read_manifest(out_dir: Path) -> dict:
    """The manifest out_dir/sweep.json; SweepError if it is missing, or is not a manifest rodbreak can
    read (truncated, binary, not JSON, or without a task and its points): the file is left as it is."""
    manifest_file = Path(out_dir) / MANIFEST_NAME
    if not manifest_file.exists():
        raise SweepError(f"out_dir {out_dir} holds no sweep ({MANIFEST_NAME} is missing)")
    try:
        manifest = json.loads(manifest_file.read_bytes().decode("utf-8"))
        readable = (isinstance(manifest, dict) and isinstance(manifest.get("task"), str)
                    and isinstance(manifest.get("keys"), list) and isinstance(manifest.get("points"), list)
                    and len(manifest["keys"]) == len(manifest["points"])
                    and all(isinstance(key, str) for key in manifest["keys"])
                    and all(isinstance(point, dict) for point in manifest["points"]))
    except (ValueError, RecursionError):  # not UTF-8 or not JSON (a truncated or binary file)
        readable = False
    if not readable:
        raise SweepError(f"{manifest_file} is not a sweep record rodbreak can read (truncated, binary or "
                         "not written by rodbreak); it is left as it is: give a fresh output folder "
                         "(--out) for this sweep")
    return manifest


def check_no_foreign_results(out_dir: Path) -> None:
    """SweepError where out_dir holds no sweep.json but records or a table (results.csv or
    .parquet): files a sweep would overwrite or mix with, that no sweep of rodbreak wrote there."""
    found = [name for name in TABLE_NAMES if (Path(out_dir) / name).exists()]
    if has_records(Path(out_dir) / RESULTS_DIR):
        found.insert(0, f"{RESULTS_DIR}/*.json")
    if found:
        raise SweepError(f"out_dir {out_dir} has {' and '.join(found)} but no {MANIFEST_NAME}, so it is not a "
                         "sweep of rodbreak's and those files are left as they are; use another out_dir (--out)")


def write_manifest(out_dir: Path, path: str, points: list[dict]) -> None:
    """Create or check out_dir/sweep.json: same task, and the same points or a superset (then extend it)."""
    from ... import __version__

    manifest_file = out_dir / MANIFEST_NAME
    keys = [point_key(p) for p in points]
    now = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    created = now
    if manifest_file.exists():
        old = read_manifest(out_dir)
        if old.get("task") != path:
            raise SweepError(f"out_dir {out_dir} holds a sweep of task {old.get('task')}, not {path}; use another out_dir")
        missing = set(old["keys"]) - set(keys)
        if missing and all("seed" in p for p in points) and not any("seed" in p for p in old["points"]):
            raise SweepError(f"{manifest_file} holds a sweep whose points have no seed (an earlier rodbreak's: "
                             "their disorder was drawn anew on each run), while every point now has its own; "
                             "its results are kept there: run this sweep in another out_dir (--out)")
        if missing:
            raise SweepError(f"points differ from {manifest_file}: {len(missing)} of its {len(old['keys'])} points "
                             f"are not among the {len(keys)} given; pass the same points (any order) or a "
                             "superset, or use another out_dir")
        if old["points"] == points:
            return
        created = old.get("created", now)
        log.info("%s: extending the sweep from %d to %d points", out_dir, len(old["keys"]), len(keys))
    else:
        check_no_foreign_results(out_dir)
    manifest = {"format": MANIFEST_FORMAT, "task": path, "n_points": len(points), "created": created,
                "updated": now, "rodbreak": __version__, "keys": keys, "points": points}
    _write_bytes(manifest_file, json.dumps(manifest, indent=1).encode())


def _cell(value: Any) -> Any:
    """A table cell: lists and dicts as JSON text, everything else as is."""
    return json.dumps(value) if isinstance(value, (list, dict)) else value


def build_table(points: list[dict], results_dir: Path) -> pd.DataFrame:
    """One row per point: index, parameters, results, key, status, error, wall_time."""
    parameter_names = list(dict.fromkeys(k for p in points for k in p if k != "index"))
    reserved = {"index", *parameter_names, *STATUS_COLUMNS}
    result_names: dict[str, None] = {}
    rows = []
    for point in points:
        key = point_key(point)
        record = read_record(record_path(results_dir, key))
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
    table = pd.DataFrame(rows, columns=columns)
    table.attrs["parameters"] = parameter_names
    return table


@lru_cache(maxsize=1)
def setting_units() -> dict[str, str]:
    """SI unit of each point setting of rodbreak.experiments.protocols that is a quantity (POINT_KINDS, units.DIMENSIONS)."""
    from ...experiments.protocols import POINT_KINDS
    from ...model.units import DIMENSIONS

    return {name: DIMENSIONS[kind][0] for name, kind in POINT_KINDS.items()
            if kind in DIMENSIONS and DIMENSIONS[kind][0]}


def file_columns(columns: Iterable[str], parameters: Iterable[str]) -> dict[str, str]:
    """{column: its name in the table files} for the columns that change (module docstring):
    parameters named like a point setting get its unit, wall_time is wall_time_s, and a column
    already named like one of these gets the prefix "result_"."""
    from ...output.io.tables import unit_column

    columns, units = list(columns), setting_units()
    rename = {name: unit_column(name, units[name]) for name in parameters if name in units and name in columns}
    if WALL_TIME in columns:
        rename[WALL_TIME] = WALL_TIME_FILE
    taken = set(rename.values())
    rename.update({name: f"result_{name}" for name in columns if name in taken and name not in rename})
    return rename


def file_table(table: pd.DataFrame) -> pd.DataFrame:
    """The table as results.csv and results.parquet hold it: quantity columns named with their units
    (file_columns; the parameters are table.attrs['parameters'], as build_table sets them)."""
    renamed = table.rename(columns=file_columns(table.columns, table.attrs.get("parameters", ())))
    renamed.attrs = {}
    return renamed


def read_results(out_dir: str | os.PathLike) -> pd.DataFrame:
    """The table file of the sweep in out_dir (results.csv, else results.parquet) with the file
    column names, also for a table written before units were in the names (it has wall_time)."""
    from ...output.io.tables import read_table

    out_dir = Path(out_dir)
    path = next((out_dir / name for name in TABLE_NAMES if (out_dir / name).is_file()), None)
    if path is None:
        raise SweepError(f"out_dir {out_dir} holds no table ({' or '.join(TABLE_NAMES)})")
    table = read_table(path)
    if WALL_TIME not in table.columns:
        return table
    old_parameters = [name for name in table.columns if name in setting_units()]
    return table.rename(columns=file_columns(table.columns, old_parameters))


def collect_results(out_dir: str | os.PathLike) -> pd.DataFrame:
    """The table of the sweep in out_dir as it stands (status "pending" for unfinished points)."""
    out_dir = Path(out_dir)
    return build_table(read_manifest(out_dir)["points"], out_dir / RESULTS_DIR)


def saved_points(out_dir: str | os.PathLike) -> tuple[int, int]:
    """(points with a saved record, points) of the sweep in out_dir; (0, 0) if it holds none yet."""
    out_dir = Path(out_dir)
    try:
        keys = read_manifest(out_dir)["keys"]
    except (SweepError, OSError, ValueError, KeyError):
        return 0, 0
    return sum(record_path(out_dir / RESULTS_DIR, key).is_file() for key in keys), len(keys)


def _parquet_frame(table: pd.DataFrame) -> pd.DataFrame:
    """The table with mixed-type object columns as text, which parquet can store."""
    table = table.copy()
    for name in table.columns[table.dtypes == object]:
        present = [v for v in table[name] if v is not None and not (isinstance(v, float) and math.isnan(v))]
        if len({type(v) for v in present}) > 1:
            table[name] = [None if v is None or (isinstance(v, float) and math.isnan(v)) else str(v)
                           for v in table[name]]
    return table


def write_table(out_dir: Path, table: pd.DataFrame) -> None:
    """Write results.csv and results.parquet atomically, with the file column names (file_table);
    without pyarrow only results.csv (and a warning naming the 'parquet' extra)."""
    from ...output.io.tables import MissingExtra, require_pyarrow

    table = file_table(table)
    _write_bytes(out_dir / TABLE_NAMES[0], table.to_csv(index=False).encode())
    try:
        require_pyarrow()
    except MissingExtra as missing:
        log.warning("%s: wrote %s only: %s", out_dir, TABLE_NAMES[0], missing)
        return
    buffer = io.BytesIO()
    _parquet_frame(table).to_parquet(buffer, index=False, engine="pyarrow")
    _write_bytes(out_dir / TABLE_NAMES[1], buffer.getvalue())
