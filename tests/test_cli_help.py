"""The help and the progress feedback of the rodbreak command, as a user sees them.

In process, through `rodbreak.cli.main(argv)` with capfd (as tests/test_cli.py): every option
of every command is explained, with its unit and default, without placeholders such as <str>;
progress lines go to stderr (never stdout) and --quiet, anywhere on the line, silences them; the
cold numba cache is detected; `run --figure` writes a readable image.
"""

import io
import json
import os
import time
from dataclasses import dataclass

import pytest
import typer

from rodbreak import cli
from rodbreak.cli import entry, progress

#: a cascade run of milliseconds: the paper model (50 elements), 1 us of dynamics (a table on stdout)
FAST_RUN = ("run", "--end-distance", "18cm", "--fracture-model", "paper", "--duration", "1us")
#: what no help text may hold: typer's type placeholders, empty list items, Python reprs, braces
FORBIDDEN = ("<str>", "<bool>", "<int>", "<float>", "{", "}", "('", ", ,", "( )", "()")


@dataclass
class Ran:
    """What a shell sees of one rodbreak call."""

    returncode: int
    stdout: str
    stderr: str


@pytest.fixture
def rodbreak(capfd):
    """rodbreak(*args) -> Ran: `rodbreak args...` run in this process, as a shell would see it."""

    def call(*args) -> Ran:
        capfd.readouterr()
        try:
            code = cli.main([str(a) for a in args])
        except SystemExit as exc:
            code = exc.code
        captured = capfd.readouterr()
        return Ran(0 if code is None else code, captured.out, captured.err)

    return call


#: rendered --help texts, by command (None: rodbreak itself), each rendered once
_HELP: dict = {}


@pytest.fixture
def help_of(rodbreak, monkeypatch):
    """help_of(name) -> str: `rodbreak name --help` on stdout, one line per option (wide)."""

    def render(name):
        if name not in _HELP:
            monkeypatch.setenv("COLUMNS", "400")  # so that no option's row is wrapped apart
            out = rodbreak(*([name] if name else []), "--help")
            assert out.returncode == 0 and out.stderr == "", out.stderr
            _HELP[name] = out.stdout
        return _HELP[name]

    return render


def commands() -> dict:
    """The click commands of the rodbreak app, by name."""
    return typer.main.get_command(cli.app).commands


def option_rows(help_text: str, option: str) -> list[str]:
    """The lines of a rendered --help that begin the row of option (or argument)."""
    return [line for line in help_text.splitlines() if line.lstrip("│ *").startswith(option + " ")]


def progress_lines(stderr: str) -> list[str]:
    """The lines of stderr that are progress (not notes, warnings or errors)."""
    other = ("rodbreak: note:", "rodbreak: warning:", "rodbreak: error:")
    return [line for line in stderr.splitlines() if line.startswith("rodbreak: ") and not line.startswith(other)]


# --- help ------------------------------------------------------------------------------------

def test_every_option_of_every_command_is_explained():
    assert sorted(commands()) == sorted(name for name, _ in entry.COMMANDS)
    for name, command in commands().items():
        assert command.help and command.help.strip(), name
        for param in command.params:
            where = f"{name} {param.opts}"
            assert param.help and param.help.strip(), where
            assert not any(bad in param.help for bad in FORBIDDEN), (where, param.help)
            if getattr(param, "is_flag", False):
                assert param.metavar == "", where  # no <bool> after a flag
            else:
                assert param.metavar and param.metavar.isupper(), (where, param.metavar)
            if not param.required and not getattr(param, "is_flag", False):
                # a default is shown: typer's own, or the help's (for settings a config file may set)
                shown = "default:" in param.help or param.show_default is not False
                assert shown or param.default is None, where


@pytest.mark.parametrize("name", [name for name, _ in entry.COMMANDS] + [None])
def test_rendered_help_has_no_placeholders(help_of, name):
    text = help_of(name)
    for bad in FORBIDDEN:
        assert bad not in text, (name, bad, [line for line in text.splitlines() if bad in line])
    assert "Usage: rodbreak " in text and "Show this message and exit." in text


@pytest.mark.parametrize("name, option, shown", [
    ("run", "--duration", "[default: 2 ms]"),
    ("run", "--twist", "e.g. 270deg"),
    ("run", "--length", "24 cm for spaghetti"),
    ("run", "--youngs-modulus", "3.8 GPa"),
    ("run", "--seed", "[default: a fresh random draw]"),
    ("run", "--sample-interval", "[default: 10 us]"),
    ("run", "--free-fragments", "[default: frozen-fragments]"),
    ("run", "--figure", ".svg"),
    ("shape", "--end-distance", "e.g. 18cm"),
    ("calibrate", "--calipers", "'diameter [mm]'"),
    ("calibrate", "--end-conditions", "[default: pinned-pinned]"),
    ("sweep", "--workers", "[default: all cores, as many as fit"),
    ("sweep", "CONFIG", "[grid]"),
    ("phase-diagram", "--twist", "[default: 0deg:345deg:8]"),
    ("quench", "--speeds", "mm/s"),
    ("reproduce", "--out", "[default: rodbreak-paper]"),
    ("converge", "--levels", "100,200,400,800"),
])
def test_help_shows_meaning_unit_and_default(help_of, name, option, shown):
    lines = option_rows(help_of(name), option)
    assert len(lines) == 1 and shown in lines[0], (option, shown, lines)


def test_usage_names_the_argument_and_metavars_are_words(help_of):
    assert "Usage: rodbreak sweep [OPTIONS] CONFIG" in help_of("sweep")
    run = help_of("run")
    for option, metavar in (("--twist", "ANGLE"), ("--length", "LENGTH"), ("--crack-speed", "SPEED"),
                            ("--config", "FILE"), ("--output", "DIR"), ("--elements", "N")):
        assert [row.split()[2] for row in option_rows(run, option)] == [metavar], option


# --- --quiet and where progress goes --------------------------------------------------------

@pytest.fixture
def no_delay(monkeypatch):
    """A run shows its stages at once (not only after RUN_DELAY seconds)."""
    monkeypatch.setattr(progress, "RUN_DELAY", 0.0)


def test_run_stages_go_to_stderr_and_quiet_anywhere_silences_them(rodbreak, no_delay):
    loud = rodbreak(*FAST_RUN)
    assert loud.returncode == 0, loud.stderr
    lines = progress_lines(loud.stderr)
    assert lines[0].startswith("rodbreak: run: building the loading path")
    assert lines[-1].startswith("rodbreak: run done in ") and lines[-1].endswith(" s")
    assert "rodbreak:" not in loud.stdout and "n_fragments" in loud.stdout  # the result table
    for quiet in (("-q", *FAST_RUN), (*FAST_RUN, "--quiet"), (FAST_RUN[0], "-q", *FAST_RUN[1:])):
        out = rodbreak(*quiet)
        assert out.returncode == 0, out.stderr
        assert progress_lines(out.stderr) == [], out.stderr
        assert out.stdout == loud.stdout


def test_json_leaves_stderr_to_notes_warnings_and_errors(rodbreak, no_delay):
    out = rodbreak(*FAST_RUN, "--json", "--shape-disorder", "0.1mm", "--seed", "1")
    assert out.returncode == 0 and json.loads(out.stdout)["n_fragments"] >= 1
    assert progress_lines(out.stderr) == [] and "rodbreak: note:" in out.stderr


def test_run_reports_cascade_time_where_the_loop_reports_it(rodbreak, no_delay, monkeypatch):
    from rodbreak.solvers.cascade import experiments

    cascade = experiments.run_cascade

    def reporting(*args, progress=None, **kwargs):  # a cascade loop that calls progress(t, duration)
        progress(0.0, kwargs["duration"])
        result = cascade(*args, **kwargs)
        progress(kwargs["duration"], kwargs["duration"])
        return result

    monkeypatch.setattr(experiments, "run_cascade", reporting)
    out = rodbreak(*FAST_RUN)
    assert out.returncode == 0, out.stderr
    assert [line.split(" (")[0] for line in progress_lines(out.stderr)[:-1]] == [
        "rodbreak: run: building the loading path", "rodbreak: cascade started, 0.001 ms to simulate",
        "rodbreak: cascade: t = 0.001 ms / 0.001 ms"]


def test_a_run_shorter_than_the_delay_shows_no_progress(rodbreak, monkeypatch):
    monkeypatch.setattr(progress, "RUN_DELAY", 60.0)
    out = rodbreak(*FAST_RUN)
    assert out.returncode == 0 and progress_lines(out.stderr) == [], out.stderr


def test_sweep_progress_names_the_stage_on_stderr(rodbreak, tmp_path):
    config = tmp_path / "sweep.toml"
    config.write_text('protocol = "twist"\n[grid]\ntwist = ["0deg", "300deg"]\nend_distance = ["19cm"]\n'
                      '[fixed]\nmin_fragment_length = "3cm"\nfracture_model = "paper"\nduration = "0.1ms"\n')
    args = ("sweep", config, "--out", tmp_path / "out", "--workers", "1")
    loud = rodbreak(*args)
    assert loud.returncode == 0, loud.stderr
    assert progress_lines(loud.stderr)[-1].startswith("rodbreak: sweep 2/2 points"), loud.stderr
    assert "mean_fragments" in loud.stdout and "rodbreak:" not in loud.stdout
    quiet = rodbreak(*args, "-q")  # resumed: nothing left to run, the same result
    assert quiet.returncode == 0 and progress_lines(quiet.stderr) == [] and quiet.stdout == loud.stdout
    as_json = rodbreak(*args, "--json")
    assert progress_lines(as_json.stderr) == [] and json.loads(as_json.stdout)["points"] == 2


def test_verbose_and_quiet_anywhere_are_global_options():
    options, rest = entry.global_options(["run", "-q", "--twist", "1rad", "--verbose"])
    assert options == entry.Options(verbose=True, quiet=True) and rest == ["run", "--twist", "1rad"]
    assert entry.global_options(["--quiet"])[1] == ["--help"]


# --- the plain and the terminal progress ----------------------------------------------------

def test_plain_lines_are_periodic_with_the_last_one(capfd):
    clock = [100.0]
    feedback = progress.Feedback(terminal=False, interval=5.0, clock=lambda: clock[0])
    for done in range(11):  # one point a second
        clock[0] += 1.0
        feedback.update("q", f"quench {done}/10 points", done, 10)
    feedback.update("q", "quench 10/10 points", 10, 10)  # the same again: not repeated
    out, err = capfd.readouterr()
    assert out == ""
    assert [line.split(" (")[0] for line in err.splitlines()] == [
        "rodbreak: quench 0/10 points", "rodbreak: quench 5/10 points", "rodbreak: quench 10/10 points"]
    assert err.splitlines()[1].endswith("(6 s elapsed)")


def test_terminal_bars_carry_the_stage_names():
    from rich.console import Console

    screen = io.StringIO()
    console = Console(file=screen, force_terminal=True, width=100)
    with progress.Feedback(terminal=True, console=console) as feedback:
        feedback.stage("run: building the loading path")
        report = progress.cascade_progress(feedback)
        report(0.0, 2e-3)
        report(1.2e-3, 2e-3)
        feedback.finish("run done in 1.0 s")
    text = screen.getvalue()
    assert "cascade: t = 1.2 ms / 2 ms" in text and "run done in 1.0 s" in text


def test_sweep_watch_reads_a_sweep_folder(tmp_path):
    from rodbreak.studies.sweep import store

    folder = tmp_path / "paper_model" / "quench" / "sweep"
    (folder / store.RESULTS_DIR).mkdir(parents=True)
    (folder / store.MANIFEST_NAME).write_text(json.dumps({"n_points": 4}))
    for name in ("a.json", "b.json", ".c.json.rodbreak-partial-1.tmp"):
        (folder / store.RESULTS_DIR / name).write_text("{}")
    (folder / store.LOCK_NAME).write_text("")
    shown = []

    class Recorder:
        def update(self, key, text, done, total):
            shown.append(text)

    watch = progress.SweepWatch(Recorder(), tmp_path, "reproduce", ("*/sweep", "*/*/sweep"), every=False)
    watch.poll()
    assert shown == ["paper model quench 2/4 points"]
    (folder / store.LOCK_NAME).unlink()
    watch.poll()  # ended since: its last line once
    watch.poll()
    assert shown == ["paper model quench 2/4 points"] * 2
    assert progress.SweepWatch(Recorder(), folder, "sweep").name(folder) == "sweep"


# --- the cold numba cache -------------------------------------------------------------------

def test_cold_kernel_cache_is_detected(tmp_path, rodbreak, monkeypatch):
    assert rodbreak(*FAST_RUN).returncode == 0  # the kernels are compiled (or loaded) and cached now
    assert progress.kernels_cached()
    # numba's index files, where it looks for the compiled kernels, in an empty folder instead
    # (as NUMBA_CACHE_DIR=empty would have it): a cold cache
    for function in progress.kernel_entry_points():
        index = function._cache._cache_file
        monkeypatch.setattr(index, "_index_path", str(tmp_path / os.path.basename(index._index_path)))
        assert not os.path.exists(index._index_path)
    assert not progress.kernels_cached()


def test_cold_cache_says_kernels_are_compiling(rodbreak, monkeypatch):
    monkeypatch.setattr(progress, "kernels_cached", lambda: False)
    refused = rodbreak(*FAST_RUN, "--dt", "1e-15s")  # refused in milliseconds: no compile note
    assert refused.returncode == 2 and len(refused.stderr.strip().splitlines()) == 1, refused.stderr
    monkeypatch.setattr(progress, "COMPILING_DELAY", 0.0)  # FAST_RUN is over before the usual delay
    out = rodbreak(*FAST_RUN)
    assert out.returncode == 0 and f"rodbreak: {progress.COMPILING}" in out.stderr.splitlines()
    quiet = rodbreak(*FAST_RUN, "-q")
    assert progress.COMPILING not in quiet.stderr and quiet.stdout == out.stdout


def test_a_delayed_line_shows_only_while_the_command_still_runs(monkeypatch):
    monkeypatch.setattr(progress, "POLL_INTERVAL", 0.01)
    lines = []
    monkeypatch.setattr(progress.Feedback, "_write", lambda self, text, elapsed=False: lines.append(text))
    with progress.Feedback(terminal=False) as feedback:
        feedback.line_after(0.05, "late")
        feedback.line_after(60.0, "never")
        time.sleep(0.2)
    assert lines == ["late"]


# --- run --figure ---------------------------------------------------------------------------

def test_run_figure_writes_readable_images_and_refuses_a_bad_suffix(rodbreak, tmp_path):
    from matplotlib.image import imread

    figure = tmp_path / "figures" / "cascade.png"
    out = rodbreak(*FAST_RUN, "--json", "--figure", figure)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["files"] == [str(figure), str(tmp_path / "figures" / "cascade_snapshots.png")]
    for path in (figure, tmp_path / "figures" / "cascade_snapshots.png"):
        height, width = imread(path).shape[:2]
        assert height > 300 and width > 300, (path, height, width)
    assert sorted(p.name for p in figure.parent.iterdir()) == ["cascade.png", "cascade_snapshots.png"]
    bad = rodbreak(*FAST_RUN, "--figure", tmp_path / "cascade.txt")
    lines = bad.stderr.strip().splitlines()
    assert bad.returncode == 2 and len(lines) == 1 and lines[0].startswith("rodbreak: error: --figure must end in")
    assert bad.stdout == "" and not (tmp_path / "cascade.txt").exists()
