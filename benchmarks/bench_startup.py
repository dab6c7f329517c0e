"""Start-up cost of the `rodbreak` command and the package, each in a fresh process.

    python benchmarks/bench_startup.py [--json] [--repeats 5] [--no-cold]

help_s: `rodbreak --help` (the console script beside this Python, else `python -m rodbreak`).
import_s: `python -c "import rodbreak"`; python_s: `python -c pass`, the floor under both.
warm_run_s: `rodbreak run --end-distance 18cm --fracture-model paper --elements 50 --json` with
the kernels already in numba's cache (after one run that fills it).
first_run_cold_s: the same run with an empty numba cache (NUMBA_CACHE_DIR a new folder, the run
in another new folder as its working directory), then first_run_warm_s: the same again, from a
third folder, with the cache that run left (every kernel found again from another process and
directory). Each figure is the median wall time [s] of its repeats (the cold run: one).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: the run the warm and cold figures time: the paper's settings (statics, first fracture, 2 ms cascade)
RUN_ARGS = ("run", "--end-distance", "18cm", "--fracture-model", "paper", "--elements", "50", "--json")


def command() -> list[str]:
    """The `rodbreak` command as a user runs it: the console script beside this Python, else -m."""
    script = Path(sys.executable).with_name("rodbreak")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "rodbreak"]


def wall_time(args: list[str], cwd: str | None = None, env: dict | None = None) -> float:
    """Wall time [s] of one process running args to completion (its exit code must be 0)."""
    t0 = time.perf_counter()
    subprocess.run(args, cwd=cwd, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    return time.perf_counter() - t0


def median_wall_time(args: list[str], repeats: int, cwd: str | None = None, env: dict | None = None) -> float:
    """Median wall time [s] of repeats runs of args, after one unmeasured run (the OS's file cache)."""
    wall_time(args, cwd, env)
    return statistics.median(wall_time(args, cwd, env) for _ in range(repeats))


def cold_and_warm_first_run(repeats: int) -> tuple[float, float]:
    """Wall times [s] of the run with an empty numba cache, then (median) with the cache it left,
    each from a new working directory."""
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as cold_cwd, \
            tempfile.TemporaryDirectory() as warm_cwd:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        cold = wall_time(command() + list(RUN_ARGS), cold_cwd, env)
        warm = statistics.median(wall_time(command() + list(RUN_ARGS), warm_cwd, env) for _ in range(repeats))
    return cold, warm


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-cold", action="store_true", help="skip the empty-cache run (it compiles every kernel)")
    args = parser.parse_args()
    report = {"python_s": median_wall_time([sys.executable, "-c", "pass"], args.repeats),
              "import_s": median_wall_time([sys.executable, "-c", "import rodbreak"], args.repeats),
              "help_s": median_wall_time(command() + ["--help"], args.repeats)}
    with tempfile.TemporaryDirectory() as cwd:
        report["warm_run_s"] = median_wall_time(command() + list(RUN_ARGS), args.repeats, cwd)
    if not args.no_cold:
        report["first_run_cold_s"], report["first_run_warm_s"] = cold_and_warm_first_run(args.repeats)
    if args.json:
        print(json.dumps(report))
    else:
        for key, value in report.items():
            print(f"{key:>18}: {value:.3f}")


if __name__ == "__main__":
    main()
