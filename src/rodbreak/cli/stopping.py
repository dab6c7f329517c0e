"""How a command ends when it is stopped (Ctrl-C, or SIGTERM as a batch system's time limit sends
it), and what it says it saved: the line must be true.

entry.main turns SIGTERM into Terminated (a KeyboardInterrupt), so that a command's cleanup runs
as for Ctrl-C, and ends it with exit code 143 (SIGTERM) or 130 (Ctrl-C) and one line. A command
that keeps finished work declares it: the block that saves it runs inside saved_on_interrupt(say),
and when it is stopped there, say() tells what is saved (e.g. '3 of 8 points are saved in out:
rerun the same command to resume'), or None where nothing is yet. Any other stopped command
says NOTHING_SAVED. (A command that prints its own line and raises SystemExit(130) gets no
second line from entry.main, and exit code 143 after SIGTERM.)
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

#: exit status of a command stopped by Ctrl-C, and by SIGTERM (128 + the signal, as a shell shows it)
SIGINT_EXIT, SIGTERM_EXIT = 128 + int(signal.SIGINT), 128 + int(signal.SIGTERM)
#: what a stopped command that declared nothing says it saved
NOTHING_SAVED = "nothing was saved"


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread where the command is, like Ctrl-C."""


class Interrupted(SystemExit):
    """Ends a stopped command; saved: the phrase of what it saved (entry.main prints it)."""

    def __init__(self, saved: str):
        super().__init__(SIGINT_EXIT)
        self.saved = saved


class SigtermWatch:
    """Whether SIGTERM came while the watch was on (received)."""

    def __init__(self) -> None:
        self.received = False

    def exit_code(self) -> int:
        """The exit status of a stopped command: 143 after SIGTERM, else 130."""
        return SIGTERM_EXIT if self.received else SIGINT_EXIT

    def stopped_line(self, saved: str | None = None) -> str:
        """The one line of a stopped command: how it was stopped and what is saved."""
        how = "stopped by SIGTERM" if self.received else "interrupted"
        return f"rodbreak: {how}; {saved or NOTHING_SAVED}"


@contextlib.contextmanager
def sigterm_stops() -> Iterator[SigtermWatch]:
    """While the block runs, SIGTERM raises Terminated in the main thread (only where SIGTERM has
    its default action: a handler of the application is left alone); a second SIGTERM ends the
    process as usual. Yields the SigtermWatch that tells whether it came."""
    watch = SigtermWatch()
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        yield watch
        return

    def stop(signum: int, frame) -> None:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        watch.received = True
        raise Terminated()

    signal.signal(signal.SIGTERM, stop)
    try:
        yield watch
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


@contextlib.contextmanager
def saved_on_interrupt(say: Callable[[], str | None]) -> Iterator[None]:
    """While the block runs, Ctrl-C or SIGTERM ends the command with Interrupted(say()): what is
    saved at that moment (None: NOTHING_SAVED)."""
    try:
        yield
    except KeyboardInterrupt:
        raise Interrupted(say() or NOTHING_SAVED) from None


def saved_points(out: Path, patterns: Sequence[str] = (".",)) -> tuple[int, int, int]:
    """(points with a saved record, points, sweeps begun) of the sweeps in the folders under out
    that patterns name ('.': out itself, or globs such as 'sweep' or '*/sweep', as progress.SweepWatch)."""
    from ..studies.sweep import saved_points as sweep_points

    done = total = begun = 0
    for pattern in patterns:
        for folder in [Path(out)] if pattern == "." else sorted(p for p in Path(out).glob(pattern) if p.is_dir()):
            saved, points = sweep_points(folder)
            done, total, begun = done + saved, total + points, begun + bool(points)
    return done, total, begun


def sweeps_saved(out: Path, patterns: Sequence[str] = (".",)) -> Callable[[], str | None]:
    """A say() for saved_on_interrupt: how many finished points the sweeps under out keep
    (saved_points; 'N of M' where one sweep has begun, as the others' points are not known yet)."""

    def say() -> str | None:
        done, total, begun = saved_points(out, patterns)
        if not done:
            return None
        count = f"{done} of {total} points are" if begun == 1 else f"{done} finished points are"
        return f"{count} saved in {out}: rerun the same command to resume"

    return say
