"""Sweeps: point sets, resumable runs (kill -9, Ctrl-C), local processes vs Dask, failures, manifest checks."""

import json
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rodbreak import ParameterError
from rodbreak.studies.sweep import (SweepError, collect_results, ensemble_points, grid_points, list_points,
                                    point_key, run_sweep, store, task_path)

TESTS_DIR = Path(__file__).resolve().parent
sys.path.insert(0, str(TESTS_DIR))
import sweep_tasks  # noqa: E402

ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(TESTS_DIR), os.environ.get("PYTHONPATH")]))}
SCRIPT = """
import json, signal, sys
from rodbreak.studies.sweep import list_points, run_sweep
signal.signal(signal.SIGINT, signal.default_int_handler)   # Ctrl-C raises even if started with SIGINT ignored
run_sweep("sweep_tasks:logged_square", list_points(json.loads(sys.argv[2])), sys.argv[1], workers=2, progress=False)
"""


def result_files(out_dir: Path) -> set[str]:
    """Names of the finished points' record files (not the temporary files of a write)."""
    return {p.name for p in (out_dir / "results").glob("*.json") if not p.name.startswith(".")}


def log_counts(log_file: Path) -> dict[int, int]:
    """How many completion lines each x has in the task log."""
    counts: dict[int, int] = {}
    for line in log_file.read_text().splitlines() if log_file.exists() else []:
        x = json.loads(line)["x"]
        counts[x] = counts.get(x, 0) + 1
    return counts


def start_sweep(out_dir: Path, records: list[dict], log_file: Path) -> subprocess.Popen:
    """The sweep of logged_square over records in a child Python process."""
    return subprocess.Popen([sys.executable, "-c", SCRIPT, str(out_dir), json.dumps(records)],
                            env={**ENV, sweep_tasks.LOG_ENV: str(log_file)},
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def wait_for_results(out_dir: Path, proc: subprocess.Popen, n: int, timeout: float = 30.0) -> None:
    """Wait until n result files exist (or fail if the process ends or time runs out)."""
    deadline = time.monotonic() + timeout
    while not (out_dir / "results").exists() or len(result_files(out_dir)) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the sweep wrote no results in time"
        time.sleep(0.01)


def alive(pid: int) -> bool:
    """Whether process pid runs (Linux /proc; zombies count as ended)."""
    try:
        return "\nState:\tZ" not in Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False


def without_wall_time(table: pd.DataFrame) -> pd.DataFrame:
    """The table without the wall_time column (the only one that differs between runs)."""
    return table.drop(columns="wall_time")


# --- point sets -----------------------------------------------------------------------------

def test_grid_points_cartesian_product_last_axis_fastest():
    points = grid_points(twist=[0.0, 1.5], speed=np.array([1e-3, 2e-3, 3e-3]))
    assert len(points) == 6
    assert [p["index"] for p in points] == list(range(6))
    assert points[1] == {"index": 1, "twist": 0.0, "speed": 2e-3}
    assert points[5] == {"index": 5, "twist": 1.5, "speed": 3e-3}
    assert type(points[0]["speed"]) is float          # numpy scalars become plain floats
    with pytest.raises(ParameterError, match="speed"):
        grid_points(speed=[])
    with pytest.raises(ParameterError, match="twist"):
        grid_points(twist=3.0)


def test_list_points_from_records_and_dataframe():
    records = [{"twist": 0.0, "speed": np.float64(1e-3)}, {"twist": 2.0, "speed": 1e-3}]
    assert list_points(records) == list_points(pd.DataFrame(records)) == [
        {"index": 0, "twist": 0.0, "speed": 1e-3}, {"index": 1, "twist": 2.0, "speed": 1e-3}]
    with pytest.raises(ParameterError, match="record 1"):
        list_points([{"x": 1}, 5])


def test_point_key_ignores_labels_and_order_but_not_values():
    a = point_key({"index": 0, "x": 1.0, "y": "a"})
    assert a == point_key({"y": "a", "x": 1.0, "index": 7, "sample": 3})
    assert a != point_key({"x": 2.0, "y": "a"})
    assert len(a) == 20


def test_ensemble_shapes_seeds_and_reproducibility():
    base = {"protocol": "twist", "twist": 1.0, "radius": 7e-4}
    dists = {"radius": ("normal", 7e-4, 2e-5), "critical_stress": ("lognormal", 1.9e7, 0.1),
             "min_fragment_length": ("uniform", 0.02, 0.04), "material": ("fixed", "spaghetti")}
    points = ensemble_points(base, 50, seed=42, distributions=dists)
    assert len(points) == 50 and [p["sample"] for p in points] == list(range(50))
    assert all(p["protocol"] == "twist" and p["twist"] == 1.0 and p["material"] == "spaghetti" for p in points)
    assert len({p["seed"] for p in points}) == 50 and all(0 <= p["seed"] < 2**63 for p in points)
    assert len({p["radius"] for p in points}) == 50                   # drawn values replace the base's
    assert ensemble_points(base, 50, seed=42, distributions=dict(reversed(dists.items()))) == points
    assert ensemble_points(base, 80, seed=42, distributions=dists)[:50] == points   # more samples, same first ones
    other = ensemble_points(base, 50, seed=43, distributions=dists)
    assert {p["seed"] for p in other}.isdisjoint(p["seed"] for p in points)
    assert len({point_key(p) for p in points}) == 50


def test_ensemble_distribution_moments():
    dists = {"a": ("normal", 2.0, 0.5), "b": ("lognormal", 3.0, 0.2), "c": ("uniform", -1.0, 3.0)}
    points = ensemble_points({}, 8000, seed=1, distributions=dists)   # tolerances >= 2.3 standard errors
    a, b, c = (np.array([p[k] for p in points]) for k in "abc")
    assert a.mean() == pytest.approx(2.0, abs=0.02) and a.std() == pytest.approx(0.5, rel=0.03)
    assert np.median(b) == pytest.approx(3.0, rel=0.01) and np.log(b).std() == pytest.approx(0.2, rel=0.03)
    assert c.min() >= -1.0 and c.max() <= 3.0
    assert c.mean() == pytest.approx(1.0, abs=0.03) and c.var() == pytest.approx(16 / 12, rel=0.03)
    assert abs(np.corrcoef(a, c)[0, 1]) < 0.03


def test_ensemble_on_a_grid_gives_independent_samples_per_grid_point():
    grid = grid_points(twist=[0.0, 1.0, 2.0])
    points = ensemble_points(grid, 4, seed=7, distributions={"radius": ("normal", 7e-4, 1e-5)})
    assert len(points) == 12 and [p["index"] for p in points] == list(range(12))
    assert [p["twist"] for p in points] == [0.0] * 4 + [1.0] * 4 + [2.0] * 4
    assert [p["sample"] for p in points] == [0, 1, 2, 3] * 3
    assert len({p["seed"] for p in points}) == 12 and len({p["radius"] for p in points}) == 12
    longer_grid = ensemble_points(grid + [{"twist": 3.0}], 4, seed=7, distributions={"radius": ("normal", 7e-4, 1e-5)})
    assert longer_grid[:12] == points


@pytest.mark.parametrize("spec", [("normal", 1.0, -1.0), ("lognormal", 0.0, 0.1), ("uniform", 2.0, 1.0),
                                  ("gauss", 1.0, 1.0), ("normal", 1.0), ("fixed",), 3.0])
def test_ensemble_rejects_bad_distributions_naming_the_parameter(spec):
    with pytest.raises(ParameterError, match="radius"):
        ensemble_points({}, 3, seed=0, distributions={"radius": spec})


def test_ensemble_rejects_bad_counts_and_seeds():
    with pytest.raises(ParameterError, match="n_samples"):
        ensemble_points({}, 0, seed=0)
    with pytest.raises(ParameterError, match="seed"):
        ensemble_points({}, 2, seed=-1)
    with pytest.raises(ParameterError, match="seed"):
        ensemble_points({"seed": 3}, 2, seed=1)


# --- tasks ----------------------------------------------------------------------------------

def test_task_path_for_functions_and_strings():
    assert task_path(sweep_tasks.square) == "sweep_tasks:square"
    assert task_path("sweep_tasks.square") == task_path("sweep_tasks:square") == "sweep_tasks:square"
    with pytest.raises(ParameterError, match="module-level"):
        task_path(lambda point: point)
    with pytest.raises(ParameterError, match="no attribute"):
        task_path("sweep_tasks:missing")
    with pytest.raises(ParameterError, match="cannot be imported"):
        task_path("no_such_module_here:f")


# --- runs -----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def local_failing_sweep(tmp_path_factory):
    """failing_square over x = 0..7 on two local processes: (out_dir, table)."""
    out_dir = tmp_path_factory.mktemp("local")
    return out_dir, run_sweep(sweep_tasks.failing_square, grid_points(x=range(8), sleep=[0.02]), out_dir,
                              workers=2, progress=False)


def test_failing_point_is_recorded_and_the_others_finish(local_failing_sweep):
    out_dir, table = local_failing_sweep
    assert list(table["x"]) == list(range(8))
    failed = table[table["status"] == "error"]
    assert list(failed["x"]) == [sweep_tasks.FAIL_AT]
    assert failed["error"].iloc[0] == f"ValueError: x = {sweep_tasks.FAIL_AT} is cursed"
    ok = table[table["status"] == "ok"]
    assert list(ok["square"]) == [x * x for x in ok["x"]] and ok["error"].isna().all()
    assert (ok["wall_time"] >= 0.02).all()
    record = json.loads((out_dir / "results" / f"{failed['key'].iloc[0]}.json").read_text())
    assert "cursed" in record["traceback"]
    # the files hold the table with units in the column names (wall_time_s)
    pd.testing.assert_frame_equal(pd.read_parquet(out_dir / "results.parquet"), store.file_table(table),
                                  check_dtype=False)
    assert len(pd.read_csv(out_dir / "results.csv")) == 8


@pytest.mark.slow  # starts a local Dask cluster (3 s)
@pytest.mark.filterwarnings("ignore:Port 8787 is already in use")
def test_dask_cluster_gives_the_same_table_as_local_processes(local_failing_sweep, tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    monkeypatch.setenv("PYTHONPATH", ENV["PYTHONPATH"])
    points = grid_points(x=range(8), sleep=[0.02])
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        by_cluster = run_sweep(sweep_tasks.failing_square, points, tmp_path / "a", scheduler=cluster, progress=False)
        with distributed.Client(cluster) as client:
            by_address = run_sweep("sweep_tasks:failing_square", points, tmp_path / "b",
                                   scheduler=cluster.scheduler_address, progress=False)
            dask_pids = set(client.run(os.getpid).values())
    local = without_wall_time(local_failing_sweep[1])
    pd.testing.assert_frame_equal(without_wall_time(by_cluster), local)
    pd.testing.assert_frame_equal(without_wall_time(by_address), local)
    records = [json.loads(p.read_text()) for p in (tmp_path / "a" / "results").glob("*.json")]
    assert {int(r["worker"].rsplit(":", 1)[1]) for r in records} <= dask_pids     # ran on the Dask workers


def test_a_worker_whose_sweep_died_while_it_started_exits(monkeypatch):
    # a spawned worker still importing when the sweep is killed has been handed to another parent
    # by the time its initializer runs: it must compare with the sweep's pid, not its own parent's
    import threading

    from rodbreak.studies.sweep import local

    exited = threading.Event()
    codes = []
    monkeypatch.setattr(local.os, "_exit", lambda code: (codes.append(code), exited.set()))
    monkeypatch.setattr(local.signal, "signal", lambda *args: None)
    local._worker_init(os.getppid() + 10 ** 7)   # not this process's parent: the sweep is gone
    assert exited.wait(2.0) and codes == [1]


def test_sweep_killed_with_sigkill_resumes_computing_each_finished_point_once(tmp_path, monkeypatch):
    records = [{"x": x, "sleep": 0.08} for x in range(16)]
    out_dir, log_file = tmp_path / "sweep", tmp_path / "completions.log"
    proc = start_sweep(out_dir, records, log_file)
    wait_for_results(out_dir, proc, 4)
    proc.kill()                                       # SIGKILL to the sweep process only, like a crash
    proc.wait(timeout=10)
    finished_before = result_files(out_dir)
    assert 4 <= len(finished_before) < len(records)
    worker_pids = {json.loads(line)["pid"] for line in log_file.read_text().splitlines()}
    deadline = time.monotonic() + 5                  # orphaned workers notice and exit
    while sys.platform == "linux" and any(map(alive, worker_pids)) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert time.monotonic() < deadline, "worker processes outlived the killed sweep"

    monkeypatch.setenv(sweep_tasks.LOG_ENV, str(log_file))
    resumed = run_sweep(sweep_tasks.logged_square, records, out_dir, workers=1, progress=False)
    monkeypatch.delenv(sweep_tasks.LOG_ENV)
    reference = run_sweep(sweep_tasks.logged_square, records, tmp_path / "reference", workers=1, progress=False)

    counts = log_counts(log_file)
    finished_x = {json.loads((out_dir / "results" / name).read_text())["point"]["x"] for name in finished_before}
    assert all(counts[x] == 1 for x in finished_x)                 # finished points never recomputed
    assert set(counts) == set(range(16)) and max(counts.values()) <= 2   # in-flight ones at most once more
    assert len(result_files(out_dir)) == 16 and not list(out_dir.rglob("*.tmp*"))
    assert not (out_dir / ".sweep.lock").exists()
    assert (resumed["status"] == "ok").all()
    pd.testing.assert_frame_equal(without_wall_time(resumed), without_wall_time(reference))
    pd.testing.assert_frame_equal(pd.read_parquet(out_dir / "results.parquet"), store.file_table(resumed),
                                  check_dtype=False)


@pytest.mark.slow  # a pool stopped mid-sweep (6 s); the SIGKILL test above covers resuming in the default set
def test_ctrl_c_stops_running_points_at_once_and_writes_the_partial_table(tmp_path):
    records = [{"x": 0, "sleep": 0.0}, {"x": 1, "sleep": 0.0}] + [{"x": x, "sleep": 30.0} for x in range(2, 6)]
    out_dir = tmp_path / "sweep"
    proc = start_sweep(out_dir, records, tmp_path / "log")
    wait_for_results(out_dir, proc, 2)
    time.sleep(0.3)                                    # the long points are running now
    start = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=15)
    assert time.monotonic() - start < 10, "Ctrl-C waited for the running points"
    assert b"KeyboardInterrupt" in stderr
    table = pd.read_csv(out_dir / "results.csv")
    assert list(table["status"]) == ["ok", "ok"] + ["pending"] * 4
    assert collect_results(out_dir)["status"].tolist() == table["status"].tolist()


@pytest.mark.slow  # a worker pool is killed and rebuilt (8 s)
def test_dead_worker_process_is_an_error_for_its_point_only(tmp_path):
    table = run_sweep(sweep_tasks.crashing_square, grid_points(x=range(4), sleep=[0.05]), tmp_path,
                      workers=2, progress=False)
    assert table.set_index("x")["status"].to_dict() == {0: "ok", 1: "ok", 2: "error", 3: "ok"}
    assert table.loc[2, "error"].startswith("WorkerDied")
    assert list(table["square"].dropna()) == [0, 1, 9]


def test_retries_rerun_a_raising_point(tmp_path):
    points = list_points([{"x": 10, "failures": 2}, {"x": 11, "failures": 0}])
    table = run_sweep(sweep_tasks.flaky_square, points, tmp_path / "a", workers=1, retries=2, progress=False)
    assert list(table["status"]) == ["ok", "ok"]
    assert json.loads((tmp_path / "a" / "results" / f"{table['key'][0]}.json").read_text())["attempts"] == 3
    points = list_points([{"x": 12, "failures": 2}])
    table = run_sweep(sweep_tasks.flaky_square, points, tmp_path / "b", workers=1, retries=1, progress=False)
    assert table["error"][0] == "RuntimeError: flaky failure 2 for x = 12"
    table = run_sweep(sweep_tasks.flaky_square, points, tmp_path / "b", workers=1, progress=False)
    assert table["status"][0] == "error"                        # errors are final on resume ...
    table = run_sweep(sweep_tasks.flaky_square, points, tmp_path / "b", workers=1, progress=False, retry_errors=True)
    assert table["status"][0] == "ok"                           # ... unless asked to retry them


def test_results_are_made_plain_and_bad_results_are_errors(tmp_path):
    table = run_sweep(sweep_tasks.numpy_result, grid_points(x=[2, 3]), tmp_path / "a", workers=1, progress=False)
    assert list(table["cube"]) == [8, 27] and table["root"][1] == pytest.approx(3 ** 0.5)
    assert list(table["digits"]) == ["[0, 1]", "[0, 1, 2]"]
    table = run_sweep(sweep_tasks.not_a_dict, grid_points(x=[1]), tmp_path / "b", workers=1, progress=False)
    assert table["error"][0] == "TypeError: task must return a dict, got list"


def test_resume_refuses_other_points_or_task_and_extends_to_a_superset(tmp_path, monkeypatch):
    log_file = tmp_path / "log"
    monkeypatch.setenv(sweep_tasks.LOG_ENV, str(log_file))
    run_sweep(sweep_tasks.logged_square, grid_points(x=range(4)), tmp_path / "s", workers=1, progress=False)
    with pytest.raises(SweepError, match="points differ") as refused:
        run_sweep(sweep_tasks.logged_square, grid_points(x=[0, 1, 2, 9]), tmp_path / "s", workers=1)
    assert "1 of its 4 points" in str(refused.value)
    with pytest.raises(SweepError, match="task sweep_tasks:logged_square, not sweep_tasks:square"):
        run_sweep(sweep_tasks.square, grid_points(x=range(4)), tmp_path / "s", workers=1)
    table = run_sweep(sweep_tasks.logged_square, grid_points(x=[5, 3, 2, 1, 0, 4]), tmp_path / "s",
                      workers=1, progress=False)
    assert log_counts(log_file) == {0: 1, 1: 1, 2: 1, 3: 1, 4: 1, 5: 1}       # only 4 and 5 ran now
    assert list(table["x"]) == [5, 3, 2, 1, 0, 4] and list(table["index"]) == list(range(6))
    assert json.loads((tmp_path / "s" / "sweep.json").read_text())["n_points"] == 6


def test_resume_recomputes_unreadable_records_and_removes_temporaries(tmp_path):
    points = grid_points(x=range(3))
    table = run_sweep(sweep_tasks.square, points, tmp_path, workers=1, progress=False)
    broken = tmp_path / "results" / f"{table['key'][1]}.json"
    broken.write_text('{"key": "trunc')
    (tmp_path / "results" / f".{table['key'][2]}.json.rodbreak-partial-123-abcdef12.tmp").write_text("partial")
    (tmp_path / "results" / f".{table['key'][0]}.json.rodbreak-partial-k2x9a1.tmp.json").write_text("partial")
    (tmp_path / ".results.csv.rodbreak-partial-q7w3e5.tmp.csv").write_text("partial")
    (tmp_path / "results" / "notes.tmp").write_text("the user's own file")
    again = run_sweep(sweep_tasks.square, points, tmp_path, workers=1, progress=False)
    assert (again["status"] == "ok").all() and json.loads(broken.read_text())["result"]["square"] == 1
    assert [p.name for p in tmp_path.rglob("*.tmp*")] == ["notes.tmp"]


def test_a_folder_in_use_is_refused_and_no_lock_file_is_left(tmp_path):
    from rodbreak.studies.sweep import store

    run_sweep(sweep_tasks.square, grid_points(x=[1]), tmp_path, workers=1, progress=False)
    assert not (tmp_path / ".sweep.lock").exists()
    with store.exclusive(tmp_path):                      # another run holds the folder
        with pytest.raises(SweepError, match="in use by another run_sweep"):
            run_sweep(sweep_tasks.square, grid_points(x=[1]), tmp_path, workers=1, progress=False)
    with pytest.raises(ZeroDivisionError):               # a run that fails lets go of the folder too
        with store.exclusive(tmp_path):
            1 / 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results", "results.csv", "results.parquet",
                                                          "sweep.json"]
    assert run_sweep(sweep_tasks.square, grid_points(x=[1]), tmp_path, workers=1, progress=False)["square"][0] == 1


def test_records_manifest_and_table_are_written_fsynced(tmp_path, monkeypatch):
    synced = []
    real_fsync = os.fsync

    def fsync(fd):
        synced.append(os.fstat(fd).st_mode)
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    run_sweep(sweep_tasks.square, grid_points(x=[1, 2]), tmp_path, workers=1, progress=False)
    files = sum(1 for mode in synced if stat.S_ISREG(mode))
    folders = sum(1 for mode in synced if stat.S_ISDIR(mode))
    # 2 records, the manifest, results.csv and .parquet; and their folders where the OS allows
    assert files == 5 and folders == (5 if os.name == "posix" else 0)


def test_bad_arguments_are_parameter_errors(tmp_path):
    with pytest.raises(ParameterError, match="workers"):
        run_sweep(sweep_tasks.square, grid_points(x=[1]), tmp_path, workers=0)
    with pytest.raises(ParameterError, match="retries"):
        run_sweep(sweep_tasks.square, grid_points(x=[1]), tmp_path, retries=-1)
    with pytest.raises(ParameterError, match="same parameters"):
        run_sweep(sweep_tasks.square, [{"x": 1}, {"x": 1}], tmp_path)
    with pytest.raises(ParameterError, match="point 0"):
        run_sweep(sweep_tasks.square, [{"x": float("nan")}], tmp_path)
    with pytest.raises(ParameterError, match="scheduler"):
        run_sweep(sweep_tasks.square, grid_points(x=[1]), tmp_path, scheduler=42)
