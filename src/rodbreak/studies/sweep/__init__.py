"""Parameter sweeps: point sets (grids, lists, seeded ensembles) and a resumable runner.

A sweep runs a task, any importable module-level callable ``task(point: dict) -> dict``
(e.g. ``rodbreak.experiments.protocols:run_point``), on every point of a list of points, on a local
process pool (default), in this process (``workers=1``) or on a Dask cluster
(``scheduler=...``). Each finished point's record is saved in ``out_dir`` the moment it
finishes (the layout: rodbreak.studies.sweep.store).

Resuming (calling ``run_sweep`` again with the same out_dir after Ctrl-C, ``kill -9``, a crash
or a lost cluster) runs only the points without a record. Finished points are never
recomputed; a point that was running when the sweep stopped is run again and ends with one
record. The same task and the same points, in any order, resume; a superset of the points
extends the sweep (only the new points run); anything else is refused with a SweepError,
so that one folder never mixes two sweeps. One run_sweep at a time may use a folder (an OS
file lock, freed if the process dies).

Limits: grid_points and ensemble_points refuse more than MAX_POINTS points before building
them; a Dask address must be 'scheme://host:port' and answer within SCHEDULER_TIMEOUT
seconds (SchedulerError, before out_dir is touched for tcp addresses).

The modules: points (point sets and keys), tasks (import paths, one point's run and record),
store (the folder), local and cluster (where points run), runner (run_sweep) and config (a TOML
sweep config as points, for ``rodbreak sweep``; imported on its own, as it needs pint).
"""

from .cluster import SCHEDULER_TIMEOUT, SchedulerError, check_scheduler
from .points import DISTRIBUTIONS, MAX_POINTS, check_point_count, ensemble_points, grid_points, list_points, point_key
from .runner import check_where, run_sweep
from .store import SweepError, collect_results, saved_points
from .tasks import execute, load_task, task_path

__all__ = ["grid_points", "list_points", "ensemble_points", "run_sweep", "collect_results", "point_key",
           "task_path", "load_task", "execute", "SweepError", "SchedulerError", "DISTRIBUTIONS",
           "MAX_POINTS", "SCHEDULER_TIMEOUT", "check_point_count", "check_scheduler", "check_where", "saved_points"]
