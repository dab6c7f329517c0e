"""A/B timing of two source trees in the same minutes: each benchmark run alternately with each
tree's src on PYTHONPATH, the JSON reports side by side.

    python benchmarks/ab.py BASE NEW [--rounds 3] [--bench bench_cascade,bench_dynamics]

BASE and NEW are the roots of two checkouts (e.g. `git worktree add ../base main~5` and `.`); each
runs its own benchmarks/<bench>.py --json with its own src first on the path (the scripts measure
the same runs; their imports follow each tree's layout). Prints one JSON object: for each
benchmark and tree, the reports of its rounds.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

def run(bench: str, root: str, extra: list[str]) -> dict:
    """One run of a checkout's benchmark script with its src first on the path: its JSON report."""
    env = {**os.environ, "PYTHONPATH": str(Path(root) / "src"), "OMP_NUM_THREADS": "1",
           "OPENBLAS_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, str(Path(root) / "benchmarks" / f"{bench}.py"), "--json", *extra],
                         env=env, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("base")
    parser.add_argument("new")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--bench", default="bench_cascade,bench_dynamics")
    parser.add_argument("--extra", default="", help="arguments for every benchmark, e.g. '--repeats 5'")
    args = parser.parse_args()
    report: dict = {}
    for bench in args.bench.split(","):
        report[bench] = {"base": [], "new": []}
        for _ in range(args.rounds):
            for name, root in (("base", args.base), ("new", args.new)):
                report[bench][name].append(run(bench, root, args.extra.split()))
    print(json.dumps(report))


if __name__ == "__main__":
    main()
