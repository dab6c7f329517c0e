"""Output folders and the lines of a stopped or failed command: nothing rodbreak did not write is
deleted or overwritten, its own stale partial folders are cleaned, a full disk or an unexpected
library error is one line, and Ctrl-C / SIGTERM say only what is really saved.

The run tests go through `rodbreak.cli.main` in this process with the cascade replaced by one small
result computed once (module fixture), so each costs milliseconds; the refusals replace it by a
cascade that fails the test, which shows they come before any work.
"""

import errno
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

import rodbreak as rb
from rodbreak import cli
from rodbreak.output import io
from rodbreak.cli import experiment, stopping
from rodbreak.output.io import folders

RUN = ["run", "--end-distance", "18cm", "--elements", "30", "--fracture-model", "paper", "--duration", "0.2ms"]
RUN_NAMES = ["cascade.vtkhdf", "summary.json", "trajectory.h5"]


@pytest.fixture(scope="module")
def small_cascade():
    """A cheap replayed cascade (30 elements, the paper's model, 0.2 ms)."""
    from rodbreak.solvers import cascade

    return cascade.replay(rb.spaghetti(), 0.18, 0.0, min_fragment_length=0.03, n_elements=30,
                          fracture_model="paper", duration=2e-4)


@pytest.fixture
def cascade_is(monkeypatch, small_cascade):
    """The run command's cascade is small_cascade (no physics per call)."""
    monkeypatch.setattr(experiment, "run_experiment", lambda settings, **kwargs: small_cascade)


@pytest.fixture
def no_work(monkeypatch):
    """The run command fails the test if it starts its cascade."""
    def cascade(settings, **kwargs):
        raise AssertionError("the cascade started before the refusal")

    monkeypatch.setattr(experiment, "run_experiment", cascade)


def rodbreak_cli(capfd, *args):
    """(exit code, stdout, stderr lines) of `rodbreak args...` in this process."""
    capfd.readouterr()
    code = cli.main([str(a) for a in args])
    out = capfd.readouterr()
    return code, out.out, out.err.splitlines()


def names(folder: Path) -> list[str]:
    """The sorted names in folder, hidden ones too."""
    return sorted(p.name for p in Path(folder).iterdir())


def dead_pid() -> int:
    """The pid of a process that has ended (and was reaped)."""
    child = subprocess.Popen(["true"] if os.name == "posix" else [sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def partial_folder(place: Path, name: str, pid: int, host: str | None = None, marker: bool = True) -> Path:
    """A partial folder as an interrupted run leaves it, holding a half-written file."""
    path = place / name
    path.mkdir()
    (path / "trajectory.h5").write_bytes(b"\0" * 1000)
    if marker:
        (path / folders.PARTIAL_MARKER).write_text(json.dumps({"pid": pid, "host": host or socket.gethostname()}))
    return path


# --- what --output may write -------------------------------------------------------------------

def test_a_folder_of_the_users_is_refused_before_any_work(capfd, tmp_path, no_work):
    target = tmp_path / "thesis"
    target.mkdir()
    (target / "thesis.txt").write_text("three years")
    code, out, err = rodbreak_cli(capfd, *RUN, "--output", target)
    assert code == 2 and out == "" and len(err) == 1
    assert err[0] == (f"rodbreak: error: --output {target} holds files rodbreak did not write (thesis.txt): give a "
                      "new or empty folder, or add --force to write beside them (they are kept)")
    assert names(target) == ["thesis.txt"] and (target / "thesis.txt").read_text() == "three years"


def test_a_file_is_refused_even_with_force(capfd, tmp_path, no_work):
    target = tmp_path / "notes"
    target.write_text("keep me")
    for extra in ([], ["--force"]):
        code, _, err = rodbreak_cli(capfd, *RUN, "--output", target, *extra)
        assert code == 2 and len(err) == 1 and f"--output {target} is a file, not a folder" in err[0]
    assert target.read_text() == "keep me" and names(tmp_path) == ["notes"]


def test_empty_output_force_alone_and_an_unwritable_place_are_refused(capfd, tmp_path, no_work):
    code, _, err = rodbreak_cli(capfd, *RUN, "--output", "")
    assert code == 2 and err == ["rodbreak: error: --output must name a folder, got ''"]
    code, _, err = rodbreak_cli(capfd, *RUN, "--force")
    assert code == 2 and err == ["rodbreak: error: --force is about the --output folder: give --output DIR as well"]
    (tmp_path / "plain").write_text("")
    code, _, err = rodbreak_cli(capfd, *RUN, "--output", tmp_path / "plain" / "run")
    assert code == 2 and err == [f"rodbreak: error: --output {tmp_path / 'plain' / 'run'} cannot be created: "
                                 f"{tmp_path / 'plain'} is a file, not a folder"]
    if os.name == "posix" and os.geteuid() != 0:  # root writes anywhere
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o555)
        code, _, err = rodbreak_cli(capfd, *RUN, "--output", locked / "run")
        assert code == 2 and err[0].endswith(f"{locked} is not writable")


def test_force_writes_beside_the_users_files_and_a_rerun_replaces_only_its_own(capfd, tmp_path, cascade_is):
    target = tmp_path / "chapter"
    target.mkdir()
    (target / "thesis.txt").write_text("three years")
    (target / "figures").mkdir()
    code, out, err = rodbreak_cli(capfd, *RUN, "--output", target, "--force", "--json")
    assert code == 0 and err == []
    assert json.loads(out)["files"] == [str(target / n) for n in ("summary.json", "trajectory.h5", "cascade.vtkhdf")]
    assert names(target) == sorted([folders.MARKER, *RUN_NAMES, "figures", "thesis.txt"])
    assert folders.read_marker(target) == tuple(RUN_NAMES)
    # an earlier run's movie (recorded as rodbreak's) goes, since this run has none; the user's files stay
    (target / "cascade.gif").write_bytes(b"GIF89a")
    (target / folders.MARKER).write_text(json.dumps({"files": RUN_NAMES + ["cascade.gif"]}))
    before = (target / "trajectory.h5").stat().st_mtime_ns
    time.sleep(0.01)
    code, _, err = rodbreak_cli(capfd, *RUN, "--output", target, "--force", "--json")
    assert code == 0 and err == []
    assert names(target) == sorted([folders.MARKER, *RUN_NAMES, "figures", "thesis.txt"])
    assert (target / "trajectory.h5").stat().st_mtime_ns > before
    assert (target / "thesis.txt").read_text() == "three years"
    # without --force, the folder is refused: it still holds the user's files
    code, _, err = rodbreak_cli(capfd, *RUN, "--output", target)
    assert code == 2 and "(figures, thesis.txt)" in err[0] and "--force" in err[0]


def test_a_users_file_named_like_a_run_file_is_never_replaced(capfd, tmp_path, no_work):
    target = tmp_path / "mine"
    target.mkdir()
    (target / "summary.json").write_text('{"mine": true}')
    (target / "data.csv").write_text("1,2")
    code, _, err = rodbreak_cli(capfd, *RUN, "--output", target, "--force")
    assert code == 2 and len(err) == 1
    assert f"--output {target} already holds summary.json, which rodbreak did not write" in err[0]
    assert "never replaced, even with --force" in err[0]
    assert (target / "summary.json").read_text() == '{"mine": true}'
    # a marker that is not rodbreak's record makes its files the user's as well
    (target / folders.MARKER).write_text("not json")
    assert folders.folder_contents(target).ours == ()


def test_a_run_folder_new_or_old_is_replaced_and_an_empty_one_filled(capfd, tmp_path, cascade_is, small_cascade):
    target = tmp_path / "run"
    assert rodbreak_cli(capfd, *RUN, "--output", target)[0] == 0
    assert names(target) == [folders.MARKER, *RUN_NAMES]
    (target / "summary.json").write_text("{}")  # replaced by the rerun
    assert rodbreak_cli(capfd, *RUN, "--output", target)[0] == 0
    assert json.loads((target / "summary.json").read_text())["n_fragments"] == small_cascade.summary()["n_fragments"]
    # a run folder of an earlier version (no marker): recognised by its names, replaced
    (target / folders.MARKER).unlink()
    assert folders.folder_contents(target, experiment.RUN_FILES + experiment.MOVIE_FILES,
                                   experiment.RUN_FILES).ours == tuple(RUN_NAMES)
    assert rodbreak_cli(capfd, *RUN, "--output", target)[0] == 0
    assert names(target) == [folders.MARKER, *RUN_NAMES] and names(tmp_path) == ["run"]
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / ".DS_Store").write_bytes(b"\0")  # a file browser's litter does not make it the user's
    assert rodbreak_cli(capfd, *RUN, "--output", empty)[0] == 0
    assert names(empty) == [".DS_Store", folders.MARKER, *RUN_NAMES]


def test_output_dot_writes_into_the_current_folder_and_leaves_nothing_else(capfd, tmp_path, monkeypatch, cascade_is):
    here = tmp_path / "here"
    here.mkdir()
    monkeypatch.chdir(here)
    code, out, err = rodbreak_cli(capfd, *RUN, "--output", ".", "--json")
    assert code == 0 and err == []
    assert names(here) == [folders.MARKER, *RUN_NAMES] and names(tmp_path) == ["here"]  # no '..old-' folder
    assert rodbreak_cli(capfd, *RUN, "--output", ".")[0] == 0  # a run folder: replaced
    (here / "notes.txt").write_text("")
    code, _, err = rodbreak_cli(capfd, *RUN, "--output", ".")
    assert code == 2 and err[0].startswith("rodbreak: error: --output . holds files rodbreak did not write (notes.txt)")


@pytest.mark.skipif(os.name != "posix", reason="POSIX permissions")
def test_output_folders_get_ordinary_permissions(capfd, tmp_path, cascade_is):
    for umask, mode in ((0o022, 0o755), (0o027, 0o750)):
        previous = os.umask(umask)
        try:
            target = tmp_path / f"deep{umask:o}" / "run"
            assert rodbreak_cli(capfd, *RUN, "--output", target)[0] == 0
        finally:
            os.umask(previous)
        assert (target.stat().st_mode & 0o777, target.parent.stat().st_mode & 0o777) == (mode, mode)
        assert (target / "summary.json").stat().st_mode & 0o777 == 0o666 & ~umask


# --- stale partial folders ---------------------------------------------------------------------

@pytest.mark.skipif(os.name != "posix", reason="whether a process is gone is told on POSIX only")
def test_stale_partial_folders_of_dead_runs_are_removed_and_look_alikes_kept(capfd, tmp_path, cascade_is):
    gone, alive = dead_pid(), os.getpid()
    stale = partial_folder(tmp_path, f".run.rodbreak-partial-{gone}-0badcafe", gone)
    keep = [partial_folder(tmp_path, f".run.rodbreak-partial-{alive}-0badcafe", alive),      # its process runs
            partial_folder(tmp_path, f".run.rodbreak-partial-{gone}-deadbeef", gone, marker=False),  # no marker
            partial_folder(tmp_path, f".run.rodbreak-partial-{gone}-feedface", gone, host="elsewhere"),
            partial_folder(tmp_path, f".run.rodbreak-partial-{gone}-0ddba11s", gone),       # not rodbreak's name
            partial_folder(tmp_path, f".other.rodbreak-partial-{gone}-0badcafe", gone),     # another folder's
            partial_folder(tmp_path, ".run.partial-x1y2z3", gone)]                          # the user's
    wrong_pid = partial_folder(tmp_path, f".run.rodbreak-partial-{gone + 1}-00000000", gone)  # marker disagrees
    code, _, err = rodbreak_cli(capfd, *RUN, "--output", tmp_path / "run")
    assert code == 0 and err == []
    assert not stale.exists() and all(p.exists() for p in keep + [wrong_pid])
    assert sorted(names(tmp_path)) == sorted(["run"] + [p.name for p in keep + [wrong_pid]])
    # inside an existing folder (where `--output .` and --force build theirs)
    inside = partial_folder(tmp_path / "run", f".rodbreak-partial-{gone}-0badcafe", gone)
    assert rodbreak_cli(capfd, *RUN, "--output", tmp_path / "run")[0] == 0
    assert not inside.exists() and names(tmp_path / "run") == [folders.MARKER, *RUN_NAMES]


def test_a_partial_folder_is_marked_with_its_process(tmp_path):
    made = folders.make_partial(tmp_path, ".run")
    assert folders.partial_pattern("run").match(made.name)
    assert json.loads((made / folders.PARTIAL_MARKER).read_text()) == {"pid": os.getpid(),
                                                                       "host": socket.gethostname()}
    assert not folders.stale_partial(made, folders.partial_pattern("run"))  # this process runs


# --- a full disk and unexpected failures -------------------------------------------------------

@pytest.mark.parametrize("failure", [
    OSError(errno.ENOSPC, "No space left on device"),  # Python's write: names no file
    RuntimeError("Can't decrement id ref count (file write failed: time = Fri Dec 18 2026, filename = "
                 "'x.h5', file descriptor = 3, errno = 28, error message = 'No space left on device')"),  # h5py's
], ids=["oserror", "h5py"])
def test_a_full_disk_is_one_line_and_leaves_no_partial_files(capfd, tmp_path, cascade_is, monkeypatch, failure):
    def full(result, path, **kwargs):
        Path(path).write_bytes(b"\0" * 100)  # half-written
        raise failure

    monkeypatch.setattr(io, "save_trajectory", full)
    code, out, err = rodbreak_cli(capfd, *RUN, "--output", tmp_path / "a" / "run")
    assert code == 2 and out == ""
    assert err == [f"rodbreak: error: No space left on device writing {tmp_path / 'a' / 'run' / 'trajectory.h5'}: "
                   "nothing was written there; free some space and rerun"]
    assert names(tmp_path) == []  # no partial folder, nor the parent made for it


def test_an_atomic_write_that_fails_names_its_file_and_leaves_nothing(tmp_path):
    target = tmp_path / "table.csv"
    with pytest.raises(OSError) as caught:
        with io.atomic_write(target) as handle:
            handle.write("x")
            raise OSError(errno.ENOSPC, "No space left on device")
    assert caught.value.errno == errno.ENOSPC and caught.value.filename == str(target)
    assert names(tmp_path) == [] and io.files.no_space_left(caught.value)
    assert not io.files.no_space_left(ValueError("a value"))


def test_hdf5_files_are_built_in_memory_and_read_back(tmp_path, small_cascade):
    path = io.save_trajectory(small_cascade, tmp_path / "t.h5")
    assert io.load_trajectory(path).n_fragments == small_cascade.summary()["n_fragments"]
    assert len(io.read_vtkhdf_times(io.write_vtk_series(small_cascade, tmp_path / "c.vtkhdf"))) > 0
    assert names(tmp_path) == ["c.vtkhdf", "t.h5"]


def test_an_unexpected_error_is_one_line_with_exit_1(capfd, monkeypatch):
    def broken(settings, **kwargs):
        raise RuntimeError("Unable to synchronously create dataset\n(a second line)")

    monkeypatch.setattr(experiment, "run_experiment", broken)
    code, out, err = rodbreak_cli(capfd, *RUN)
    assert code == 1 and out == ""
    assert err == ["rodbreak: error: unexpected RuntimeError: Unable to synchronously create dataset "
                   "(--verbose shows the traceback; please report it)"]
    code, _, err = rodbreak_cli(capfd, *RUN, "--verbose")
    assert code == 1 and err[0] == "Traceback (most recent call last):" and err[-1].startswith("rodbreak: error:")


# --- Ctrl-C and SIGTERM --------------------------------------------------------------------------

def test_ctrl_c_says_nothing_was_saved_where_nothing_was(capfd, tmp_path, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(experiment, "run_experiment", interrupted)
    code, out, err = rodbreak_cli(capfd, *RUN, "--output", tmp_path / "run")
    assert (code, out, err) == (130, "", ["rodbreak: interrupted; nothing was saved"])
    import rodbreak.solvers.statics

    monkeypatch.setattr(rodbreak.solvers.statics, "equilibrium", interrupted)
    code, _, err = rodbreak_cli(capfd, "shape", "--end-distance", "18cm", "--elements", "30")
    assert (code, err) == (130, ["rodbreak: interrupted; nothing was saved"])
    assert names(tmp_path) == []


def test_ctrl_c_after_the_run_folder_is_written_says_it_is_saved(capfd, tmp_path, cascade_is, monkeypatch):
    def interrupted(result, figure):
        raise KeyboardInterrupt

    monkeypatch.setattr(experiment, "write_run_figures", interrupted)
    target = tmp_path / "run"
    code, _, err = rodbreak_cli(capfd, *RUN, "--output", target, "--figure", tmp_path / "f.png")
    assert (code, err) == (130, [f"rodbreak: interrupted; the run's files are saved in {target}"])
    assert names(target) == [folders.MARKER, *RUN_NAMES]


def test_a_sweep_folder_says_how_many_points_it_keeps(tmp_path):
    from rodbreak.studies.sweep import run_sweep

    from sweep_tasks import square

    say = stopping.sweeps_saved(tmp_path / "out")
    assert say() is None  # nothing yet
    run_sweep(square, [{"x": 1.0}, {"x": 2.0}], tmp_path / "out", workers=1, progress=False)
    assert say() == f"2 of 2 points are saved in {tmp_path / 'out'}: rerun the same command to resume"
    with pytest.raises(stopping.Interrupted) as caught:
        with stopping.saved_on_interrupt(say):
            raise KeyboardInterrupt
    assert caught.value.code == 130 and caught.value.saved == say()
    run_sweep(square, [{"x": 3.0}], tmp_path / "more", workers=1, progress=False)
    nested = stopping.sweeps_saved(tmp_path, ("*",))  # several sweeps (reproduce): not all totals are known yet
    assert nested() == f"3 finished points are saved in {tmp_path}: rerun the same command to resume"


sigterm_default = pytest.mark.skipif(os.name != "posix" or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL,
                                     reason="SIGTERM has a handler in this test process (or cannot be caught)")


@sigterm_default
def test_sigterm_while_writing_stops_cleanly_with_exit_143(capfd, tmp_path, cascade_is, monkeypatch):
    def terminated(result, path, **kwargs):
        Path(path).write_bytes(b"\0" * 100)
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler raises first
        raise AssertionError("SIGTERM did not stop the run")

    monkeypatch.setattr(io, "write_vtk_series", terminated)
    target = tmp_path / "run"
    code, out, err = rodbreak_cli(capfd, *RUN, "--output", target)
    assert (code, out, err) == (143, "", ["rodbreak: stopped by SIGTERM; nothing was saved"])
    assert names(tmp_path) == []  # the partial folder went with the run
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # and the handler with main()


@sigterm_default
def test_sigterm_in_a_sweep_says_what_is_saved(tmp_path):
    with stopping.sigterm_stops() as watch:
        with pytest.raises(stopping.Interrupted) as caught:
            with stopping.saved_on_interrupt(lambda: "3 of 8 points are saved in out"):
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(5)
    assert watch.received and watch.exit_code() == 143
    assert watch.stopped_line(caught.value.saved) == "rodbreak: stopped by SIGTERM; 3 of 8 points are saved in out"


@pytest.mark.slow  # a real process and a real cascade
@pytest.mark.skipif(os.name != "posix", reason="SIGTERM cannot be caught on Windows")
def test_sigterm_to_a_real_run_leaves_no_partial_folder(tmp_path):
    target = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "rodbreak", "run", "--end-distance", "22.1cm", "--twist", "300deg",
                             "--elements", "50", "--fracture-model", "paper", "--sample-interval", "1ms",
                             "--duration", "10s", "--output", str(target)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(6)  # started and into the cascade
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 143 and stderr.splitlines()[-1] == "rodbreak: stopped by SIGTERM; nothing was saved"
    assert names(tmp_path) == []


def test_ctrl_c_in_an_impact_sweep_says_how_many_points_are_saved(capfd, tmp_path, monkeypatch):
    import rodbreak.studies.sweep
    from sweep_tasks import square

    real = rodbreak.studies.sweep.run_sweep

    def two_then_ctrl_c(task, points, out, **kwargs):
        real(square, [{"x": 1.0}, {"x": 2.0}], out, workers=1, progress=False)
        raise KeyboardInterrupt

    monkeypatch.setattr(rodbreak.studies.sweep, "run_sweep", two_then_ctrl_c)
    out = tmp_path / "impact"
    code, _, err = rodbreak_cli(capfd, "impact", "--speed", "10m/s,20m/s,40m/s", "--out", out, "--workers", "1")
    assert (code, err) == (130, [f"rodbreak: interrupted; 2 of 2 points are saved in {out}: rerun the same "
                                 "command to resume"])


def mp4_box(kind: bytes, body: bytes, claimed: int | None = None) -> bytes:
    """One MP4 box: its size (claimed, if given, instead of the real one), type and body."""
    return (claimed or 8 + len(body)).to_bytes(4, "big") + kind + body


def test_a_movie_ffmpeg_left_unfinished_is_not_kept(tmp_path):
    whole = mp4_box(b"ftyp", b"isom") + mp4_box(b"mdat", b"\0" * 64) + mp4_box(b"moov", b"\0" * 16)
    cut = mp4_box(b"ftyp", b"isom") + mp4_box(b"mdat", b"\0" * 64, claimed=4096)  # the trailer never came
    for name, data in (("whole.mp4", whole), ("cut.mp4", cut), ("no_index.mp4", whole[:-24])):
        (tmp_path / name).write_bytes(data)
    assert [io.files.mp4_complete(tmp_path / n) for n in ("whole.mp4", "cut.mp4", "no_index.mp4")] == \
        [True, False, False]
    experiment.write_output_file(lambda path: path.write_bytes(whole), tmp_path / "a.mp4", tmp_path / "run" / "a.mp4")
    with pytest.raises(OSError) as caught:
        experiment.write_output_file(lambda path: path.write_bytes(cut), tmp_path / "b.mp4", tmp_path / "run" / "b.mp4")
    assert caught.value.filename == str(tmp_path / "run" / "b.mp4") and caught.value.errno in (errno.EIO, errno.ENOSPC)


class HalfClosedWriter:
    """A writer that failed on a full disk and tries to close again when freed (as imageio's GIF writer)."""

    def __del__(self):
        raise OSError(errno.ENOSPC, "No space left on device")


def test_a_full_disk_in_a_writer_is_one_error_without_the_writers_complaints(tmp_path, monkeypatch):
    import gc

    complaints = []
    monkeypatch.setattr(sys, "unraisablehook", complaints.append)

    def gif(path):
        writer = HalfClosedWriter()  # noqa: F841  (held by this frame, so by the traceback)
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OSError) as caught:
        experiment.write_output_file(gif, tmp_path / "c.gif", tmp_path / "run" / "cascade.gif")
    assert caught.value.filename == str(tmp_path / "run" / "cascade.gif")
    del caught
    gc.collect()
    assert complaints == [] and sys.unraisablehook == complaints.append  # silenced, and the hook restored


def test_an_earlier_versions_empty_old_folders_go_and_its_partial_folders_stay(capfd, tmp_path, monkeypatch,
                                                                             cascade_is):
    here = tmp_path / "here"
    (here / "..old-ab12cd34").mkdir(parents=True)  # what `--output .` left in the current folder
    (tmp_path / ".here.old-ef56gh78").mkdir()
    (tmp_path / ".here.old-full0000").mkdir()
    (tmp_path / ".here.old-full0000" / "here").mkdir()  # an earlier run's files, moved aside: kept
    legacy_partial = partial_folder(tmp_path, ".here.partial-x1y2z3w4", 1, marker=False)
    monkeypatch.chdir(here)
    code, _, err = rodbreak_cli(capfd, *RUN, "--output", ".")
    assert code == 0 and err == []
    assert names(here) == [folders.MARKER, *RUN_NAMES]
    assert names(tmp_path) == [".here.old-full0000", legacy_partial.name, "here"]


def test_a_large_hdf5_file_is_written_in_place_only_where_the_disk_has_room(tmp_path, monkeypatch, small_cascade):
    import collections
    import shutil

    monkeypatch.setattr(io.files, "MEMORY_IMAGE_LIMIT", 0)  # every file counts as large
    path = io.save_trajectory(small_cascade, tmp_path / "t.h5")
    assert io.load_trajectory(path).n_fragments == small_cascade.summary()["n_fragments"]
    usage = collections.namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda place: usage(2 ** 30, 2 ** 30 - 2 ** 20, 2 ** 20))
    with pytest.raises(OSError) as caught:
        io.write_vtk_series(small_cascade, tmp_path / "c.vtkhdf")
    assert caught.value.errno == errno.ENOSPC and caught.value.filename == str(tmp_path / "c.vtkhdf")
    assert "MiB to write, 1 MiB free" in caught.value.strerror
    assert names(tmp_path) == ["t.h5"]


def test_figures_drawn_into_the_run_folder_are_the_runs_own(capfd, tmp_path, cascade_is):
    target = tmp_path / "run"
    code, out, err = rodbreak_cli(capfd, *RUN, "--output", target, "--figure", target / "history.png", "--json")
    assert code == 0 and err == []
    assert names(target) == sorted([folders.MARKER, *RUN_NAMES, "history.png", "history_snapshots.png"])
    assert json.loads(out)["files"][-2:] == [str(target / "history.png"), str(target / "history_snapshots.png")]
    assert experiment.check_run_output(str(target), False, False, target / "history.png") == target  # a rerun may
    (target / "notes.png").write_text("")  # the user's own figure: never drawn over
    with pytest.raises(folders.OutputFolderError, match="already holds notes.png, which rodbreak did not write"):
        experiment.check_run_output(str(target), False, True, target / "notes.png")
