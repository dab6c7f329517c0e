"""What the commands show while they work, always on stderr (stdout carries the results and
--json): rich progress bars when stderr is a terminal, else plain lines such as
``rodbreak: phase diagram 12/64 points (40 s elapsed)``, at most one every PLAIN_INTERVAL seconds
per task, plus the last one and, after HEARTBEAT seconds of silence, a repeat. --quiet (-q)
shows none of them, and with --json there are no plain lines (stderr then carries only notes,
warnings and errors, for the program that reads the JSON; a terminal still shows the bars).

A sweep is followed through its folder (the records of its finished points, rodbreak.studies.sweep.store),
so any sweep, local or on Dask, shows its progress; a run shows its stages once it has taken
RUN_DELAY seconds.
The first run after an install or an edit of the kernels says that numba compiles them
(kernels_cached).
"""

from __future__ import annotations

import json
import os
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import typer

#: seconds between two plain lines of one task (its last line is always shown)
PLAIN_INTERVAL = 5.0
#: seconds without a plain line after which the current stage is shown again
HEARTBEAT = 30.0
#: seconds between two looks at the folders of running sweeps (and at the delay)
POLL_INTERVAL = 0.5
#: seconds a run takes before it shows its stages
RUN_DELAY = 1.0
#: the line shown when the kernels are not in numba's cache yet
COMPILING = "compiling kernels (first run only, ~20 s)"
#: seconds a command with a cold cache runs before COMPILING is shown: a refusal before any work
#: (milliseconds) stays one line
COMPILING_DELAY = 1.0
#: the compiled kernels a run calls from Python (the others are compiled with them)
KERNEL_ENTRY_POINTS = ("internal_forces", "joint_measures", "update_frames", "assemble_hessian")


def kernel_entry_points() -> list:
    """The compiled functions a run calls from Python: the default rod model's loop (integrate)
    and its kernels named in KERNEL_ENTRY_POINTS."""
    from ..rods.der import kernels
    from ..rods import rod_model

    return [rod_model().compiled().integrate, *(getattr(kernels, name) for name in KERNEL_ENTRY_POINTS)]


def kernels_cached() -> bool:
    """Whether numba's on-disk cache holds the kernels of a run for their current sources (its
    index files, where numba itself looks: NUMBA_CACHE_DIR or __pycache__); False: the first
    call compiles them (~20 s). True where the cache cannot be inspected."""
    for function in kernel_entry_points():
        cache = getattr(function, "_cache", None)
        load_index = getattr(getattr(cache, "_cache_file", None), "_load_index", None)
        if load_index is None:  # caching off or another numba: nothing to tell
            continue
        try:
            if not load_index():  # no index, or one of an older source (numba recompiles)
                return False
        except Exception:  # an unreadable index: numba recompiles as well
            return False
    return True


def elapsed_text(seconds: float) -> str:
    """A duration [s] as '12 s' or '3 min 05 s'."""
    if seconds < 60:
        return f"{seconds:.0f} s"
    minutes, rest = divmod(int(round(seconds)), 60)
    return f"{minutes} min {rest:02d} s"


def time_text(seconds: float) -> str:
    """A simulated time [s] in ms, e.g. '1.2 ms'."""
    return f"{seconds * 1e3:.3g} ms"


class Feedback:
    """The progress of one command on stderr: a stage (what it is doing) and counted tasks
    (key -> 'text', done of total), shown as rich bars on a terminal or as plain lines (unless
    not plain); nothing when not enabled, nothing before delay [s]. Use it as a context manager
    (`with`)."""

    def __init__(self, enabled: bool = True, *, terminal: bool | None = None, plain: bool = True,
                 delay: float = 0.0, interval: float = PLAIN_INTERVAL, console=None,
                 clock: Callable[[], float] = time.monotonic):
        self.delay, self.interval, self.clock = delay, interval, clock
        self._console = console
        self.terminal = enabled and (self._stderr_console().is_terminal if terminal is None else terminal)
        self.enabled = enabled and (self.terminal or plain)
        self.start = clock()
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._watchers: list = []
        self._shown = delay <= 0
        self._stage: str | None = None
        self._latest = ""  # the text of the task updated last
        self._tasks: dict[str, tuple[str, float, float]] = {}  # key -> (text, done, total)
        self._printed: dict[str, tuple[float, tuple]] = {}  # key -> (time, what) of its last plain line
        self._last_line = self.start
        self._bar = None
        self._bar_ids: dict[str, int] = {}
        self._pending: list[tuple[float, str]] = []  # (time [s] on clock, text) of lines due later

    # -- the command's side --------------------------------------------------------------------

    def __enter__(self) -> "Feedback":
        if self.enabled:
            self._thread = threading.Thread(target=self._tick, name="rodbreak-progress", daemon=True)
            self._thread.start()
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        if exc_type is None:
            for watcher in self._watchers:
                watcher.close()
        with self._lock:
            if self._bar is not None:
                self._drop_bar_task("")
                self._bar.stop()
                self._bar = None
        return False

    def watch(self, watcher) -> None:
        """Call watcher.poll() every POLL_INTERVAL seconds and watcher.close() at a normal end."""
        if self.enabled:
            self._watchers.append(watcher)

    def line_after(self, seconds: float, text: str) -> None:
        """One line once the command has run seconds [s] from now (none if it ends before; needs
        the ticker: use the Feedback in a `with` block)."""
        if self.enabled:
            with self._lock:
                if seconds <= 0.0:
                    self._write(text)
                else:
                    self._pending.append((self.clock() + seconds, text))

    def stage(self, text: str | None) -> None:
        """What the command does now (None: nothing beyond its tasks)."""
        with self._lock:
            self._stage = text
            if self._shown:
                self._show_stage()

    def update(self, key: str, text: str, done: float, total: float) -> None:
        """Progress of a counted task: its text (e.g. 'quench 3/10 points'), done of total."""
        with self._lock:
            self._tasks[key] = (text, done, total)
            self._latest = text
            if self._shown:
                self._show_task(key)

    def finish(self, text: str) -> None:
        """The closing line of a command (e.g. 'run done in 4.2 s'), if its progress was shown."""
        with self._lock:
            self._stage = None
            if self._shown and self.enabled:
                self._drop_bar_task("")
                self._write(text)

    # -- the ticker thread ---------------------------------------------------------------------

    def _tick(self) -> None:
        """Every POLL_INTERVAL: show the progress once the delay is over, poll the watchers, and
        after HEARTBEAT seconds of silence repeat the stage and the latest task (plain lines)."""
        while not self._stop.wait(POLL_INTERVAL):
            with self._lock:
                now = self.clock()
                due = [text for when, text in self._pending if when <= now]
                self._pending = [(when, text) for when, text in self._pending if when > now]
                for text in due:
                    self._write(text)
                if not self._shown and now - self.start >= self.delay:
                    self._shown = True
                    self._show_stage()
                    for key in self._tasks:
                        self._show_task(key)
                if self._shown and not self.terminal and now - self._last_line >= HEARTBEAT:
                    now_text = "; ".join(t for t in (self._stage, self._latest) if t)
                    if now_text:
                        self._write(now_text, elapsed=True)
            for watcher in self._watchers:
                watcher.poll()

    # -- output --------------------------------------------------------------------------------

    def _show_stage(self) -> None:
        """The current stage: the spinner's text (terminal) or a plain line."""
        if not self.enabled:
            return
        if self.terminal:
            if self._stage is None:
                self._drop_bar_task("")
            else:
                self._bar_task("", self._stage, None, None)
        elif self._stage is not None:
            self._write(self._stage, elapsed=True)

    def _show_task(self, key: str) -> None:
        """A task's progress: its bar (terminal), or a plain line when new and interval [s] after
        its last one, or final."""
        if not self.enabled:
            return
        text, done, total = self._tasks[key]
        if self.terminal:
            self._bar_task(key, text, done, total)
            return
        when, what = self._printed.get(key, (None, None))
        if what == (text, done, total):
            return
        now = self.clock()
        if when is None or done >= total or now - when >= self.interval:
            self._printed[key] = (now, (text, done, total))
            self._write(text, elapsed=True)

    def _write(self, text: str, elapsed: bool = False) -> None:
        """A line 'rodbreak: text' on stderr (above the bars on a terminal)."""
        line = f"rodbreak: {text}" + (f" ({elapsed_text(self.clock() - self.start)} elapsed)"
                                      if elapsed else "")
        self._last_line = self.clock()
        if self._bar is not None:
            self._bar.console.print(line, markup=False, highlight=False)
        elif self.terminal:
            self._stderr_console().print(line, markup=False, highlight=False)
        else:
            typer.echo(line, err=True)

    def _stderr_console(self):
        """The rich Console on stderr (made on first use)."""
        if self._console is None:
            from rich.console import Console

            self._console = Console(stderr=True)
        return self._console

    def _bar_task(self, key: str, text: str, done: float | None, total: float | None) -> None:
        """Create or update the bar of a task ('': the stage, a spinner)."""
        if self._bar is None:
            from rich.progress import BarColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

            self._bar = Progress(SpinnerColumn(), TextColumn("{task.description}"), BarColumn(),
                                 TimeElapsedColumn(), console=self._stderr_console(),
                                 redirect_stdout=False)  # stdout carries the results, never the bars
            self._bar.start()
        if key in self._bar_ids:
            self._bar.update(self._bar_ids[key], description=text, completed=done or 0, total=total)
        else:
            self._bar_ids[key] = self._bar.add_task(text, total=total, completed=done or 0)

    def _drop_bar_task(self, key: str) -> None:
        """Remove a task's bar ('': the stage's spinner), if it has one."""
        if self._bar is not None and key in self._bar_ids:
            self._bar.remove_task(self._bar_ids.pop(key))


def feedback_for(ctx, as_json: bool = False, delayed: bool = False) -> Feedback:
    """The Feedback of a command called with ctx (typer.Context): silent with --quiet, bars only
    (no plain lines) with --json (as_json); delayed: shown once it has taken RUN_DELAY seconds."""
    return Feedback(not getattr(getattr(ctx, "obj", None), "quiet", False), plain=not as_json,
                    delay=RUN_DELAY if delayed else 0.0)


def note_compiling(feedback: Feedback, scheduler=None) -> None:
    """Say so, once the command has run COMPILING_DELAY seconds, when the first run compiles the
    kernels (a cold numba cache), so that a refusal before any work stays one line; not for points
    run on a Dask scheduler, whose workers have caches of their own."""
    if feedback.enabled and scheduler is None and not kernels_cached():
        feedback.line_after(COMPILING_DELAY, COMPILING)


def cascade_options(feedback: Feedback) -> dict:
    """{'progress': cascade_progress(feedback)} where the cascade loop reports its progress
    (run_cascade takes progress=), else {}."""
    import inspect

    from ..solvers.cascade import experiments

    if feedback.enabled and "progress" in inspect.signature(experiments.run_cascade).parameters:
        return {"progress": cascade_progress(feedback)}
    return {}


def cascade_progress(feedback: Feedback) -> Callable[[float, float], None]:
    """A progress(time, duration) [s] for the cascade loop: 'cascade: t = 1.2 ms / 2 ms'."""
    started = []

    def report(now: float, duration: float) -> None:
        if not started:
            started.append(True)
            feedback.stage(None)
            text = f"cascade started, {time_text(duration)} to simulate"
        else:
            text = f"cascade: t = {time_text(now)} / {time_text(duration)}"
        feedback.update("cascade", text, now, duration)

    return report


class SweepWatch:
    """Follows the sweeps running in folders under root (patterns: '.' for root itself, or
    globs such as '*/sweep'): points with a record of the sweep's points, shown as
    'phase diagram 12/64 points'; label names a sweep whose folder names none. every: at the
    end, also show the sweeps that were never seen running (a sweep that took no time)."""

    def __init__(self, feedback: Feedback, root: Path, label: str, patterns: Sequence[str] = (".",),
                 every: bool = True):
        self.feedback, self.root, self.label = feedback, Path(root), label
        self.patterns, self.every = tuple(patterns), every
        self._seen: set[Path] = set()
        self._ended: set[Path] = set()
        self._totals: dict[Path, tuple[int, int]] = {}  # folder -> (manifest mtime [ns], points)

    def folders(self) -> list[Path]:
        """The sweep folders the patterns name."""
        found = []
        for pattern in self.patterns:
            found += [self.root] if pattern == "." else sorted(p for p in self.root.glob(pattern) if p.is_dir())
        return found

    def name(self, folder: Path) -> str:
        """The label of a sweep folder: its path under root without 'sweep' ('paper model quench')."""
        words = [part.replace("_", " ") for part in folder.relative_to(self.root).parts if part != "sweep"]
        return " ".join(words) or self.label

    def count(self, folder: Path) -> tuple[int, int] | None:
        """(points with a record, points) of the sweep in folder; None before its manifest exists."""
        from ..studies.sweep import store

        manifest = folder / store.MANIFEST_NAME
        try:
            stamp = manifest.stat().st_mtime_ns
            if self._totals.get(folder, (None,))[0] != stamp:
                self._totals[folder] = (stamp, int(json.loads(manifest.read_text())["n_points"]))
            with os.scandir(folder / store.RESULTS_DIR) as entries:
                done = sum(1 for e in entries if e.name.endswith(".json") and not e.name.startswith("."))
        except (OSError, ValueError, KeyError, TypeError):
            return None
        total = self._totals[folder][1]
        return min(done, total), total

    def show(self, folder: Path) -> None:
        """The progress of the sweep in folder, if it has begun."""
        counted = self.count(folder)
        if counted is not None:
            done, total = counted
            self.feedback.update(str(folder), f"{self.name(folder)} {done}/{total} points", done, total)

    def poll(self) -> None:
        """Show the sweeps running now (their folder holds the sweep's lock file), and the last
        line of those that ended since."""
        from ..studies.sweep import store

        for folder in self.folders():
            if (folder / store.LOCK_NAME).exists():
                self._seen.add(folder)
                self.show(folder)
            elif folder in self._seen and folder not in self._ended:
                self._ended.add(folder)
                self.show(folder)

    def close(self) -> None:
        """The last line of each sweep seen running (and of every sweep, with every)."""
        for folder in self.folders():
            if self.every or (folder in self._seen and folder not in self._ended):
                self.show(folder)
