"""Whatever a user types to any command (run, release, impact, converge, calibrate, quench,
phase-diagram, reproduce, sweep configs), rodbreak either refuses it before any work, in one
line naming one of the command's options (exit code 2, no traceback, nothing in its output
folder), or reaches its work with the values typed, in SI, finite, in range and planned to fit.

The work is not run: where it would begin (the statics' problem, the dynamics' loop state, a
sweep's runner) a Reached exception stops the command. Reached is a BaseException, so no
`except Exception` on the way can take it for a failure of the command; it records what the
work was given. The resource planner (resources.check_work) is watched too: work reached
without a plan, or with a plan that does not fit, is a defect. calibrate is cheap and runs whole.
Strategies draw right texts, decimal commas, extreme durations, time steps and speeds, element
counts, wrong units and junk; hypothesis' event() shows the mix of refused and reached
(--hypothesis-show-statistics), and @example rows make sure good inputs reach the work.
"""

from __future__ import annotations

import faulthandler
import json
import math
import os
import re
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
import typer
from hypothesis import HealthCheck, Phase, event, example, given, settings
from hypothesis import strategies as st

from rodbreak import cli
from rodbreak.solvers import resources

#: hypothesis examples of each property (besides its explicit rows): more in the slow set; the default
#: run keeps a few per property to stay within its time budget
EXAMPLES = 100 if os.environ.get("RODBREAK_SLOW") == "1" else 6
#: seconds any one command may take before it refuses or reaches its work
TIME_LIMIT = 5.0
#: a drawn text that must be refused whatever the command (decimal comma, wrong unit)
REFUSE = "refuse"
#: a drawn text of no definite reading (junk): any outcome within the contract
ANY = "any"

PROPERTY = settings(max_examples=EXAMPLES, deadline=None, database=None,
                    phases=(Phase.explicit, Phase.reuse, Phase.generate, Phase.shrink),
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


# --- where the work begins ---------------------------------------------------------------------

class Reached(BaseException):
    """A command got to its work (stage 'statics', 'dynamics' or 'sweep'), with what it was given."""

    def __init__(self, stage: str, **given):
        super().__init__(stage)
        self.stage, self.given = stage, given


@dataclass
class Probe:
    """What one command did on its way to the work: the plans the planner accepted and the
    protocol objects or settings recorded (name -> list)."""

    plans: list = field(default_factory=list)
    calls: dict = field(default_factory=dict)

    def reset(self) -> None:
        self.plans.clear()
        self.calls.clear()

    def record(self, name: str, value) -> None:
        self.calls.setdefault(name, []).append(value)

    def last(self, name: str):
        return self.calls[name][-1]


@pytest.fixture
def probe(monkeypatch):
    """The work of every command stopped where it begins (Reached), the planner and the protocols watched."""
    from rodbreak.experiments import convergence, impact, release
    from rodbreak.solvers import dynamics
    from rodbreak.studies import reproduce, sweep
    from rodbreak.solvers.cascade import run as cascade_run
    from rodbreak.cli import experiment
    from rodbreak.solvers.statics import problem
    from rodbreak.studies.sweep import runner

    found = Probe()
    check_work = resources.check_work
    faulthandler.dump_traceback_later(120, exit=True)  # a hang fails the run instead of stalling it

    def planned(plan):
        check_work(plan)
        found.plans.append(plan)

    def statics(self, *args, **kwargs):
        raise Reached("statics", args=args, kwargs=kwargs)

    def cascade(self, state, boundary, strength, lam, code, dt, sample_every, opening_time, *args, **kwargs):
        raise Reached("dynamics", rod=state, strength=strength, lam=lam, dt=dt, sample_every=sample_every,
                      opening_time=opening_time)

    def plain_dynamics(self, rod, boundary, n_samples):
        raise Reached("dynamics", rod=rod, n_samples=n_samples)

    def run_sweep(task, points, out_dir, **kwargs):
        raise Reached("sweep", points=list(points), out_dir=Path(out_dir), **kwargs)

    def recording(name, original):
        def wrapper(*args, **kwargs):
            found.record(name, (args, kwargs))
            return original(*args, **kwargs)
        return wrapper

    monkeypatch.setattr(resources, "check_work", planned)
    monkeypatch.setattr(problem._Problem, "__init__", statics)
    monkeypatch.setattr(cascade_run._CascadeRun, "__init__", cascade)
    monkeypatch.setattr(dynamics._Run, "__init__", plain_dynamics)
    for module in (sweep, runner, reproduce):
        monkeypatch.setattr(module, "run_sweep", run_sweep)
    monkeypatch.setattr(experiment, "run_experiment", recording("run", experiment.run_experiment))
    monkeypatch.setattr(convergence, "converge_cascade", recording("converge", convergence.converge_cascade))
    monkeypatch.setattr(release.Release, "run", recording("release", release.Release.run))
    monkeypatch.setattr(impact.Impact, "run", recording("impact", impact.Impact.run))
    yield found
    faulthandler.cancel_dump_traceback_later()


@dataclass
class Outcome:
    """One command line's result: exit code (None where it reached its work), stdout, stderr, seconds, Reached."""

    args: list
    code: int | None
    out: str
    err: str
    seconds: float
    reached: Reached | None


def rodbreak(probe: Probe, capfd, *args) -> Outcome:
    """`rodbreak args...` in this process, stopped where its work begins."""
    probe.reset()
    capfd.readouterr()
    argv = [str(a) for a in args]
    reached, code = None, None
    start = time.perf_counter()
    try:
        code = cli.main(argv)
    except Reached as exc:
        reached = exc
    except SystemExit as exc:
        code = 0 if exc.code is None else exc.code
    seconds = time.perf_counter() - start
    out, err = capfd.readouterr()
    return Outcome(argv, code, out, err, seconds, reached)


def command_options(name: str) -> set[str]:
    """The long options of a rodbreak command (as typed), --help aside."""
    group = typer.main.get_command(cli.app)
    return {opt for param in group.commands[name].params for opt in getattr(param, "opts", ())
            if opt.startswith("--") and opt != "--help"}


def names_one_of(line: str, names) -> bool:
    """Whether the line names one of the options or keys (as a whole word)."""
    return any(re.search(rf"(?<![\w-]){re.escape(name)}(?![\w-])", line) for name in names)


def note(text: str) -> None:
    """hypothesis' event(text) inside a property (the statistics' mix of refused and reached); nothing elsewhere."""
    from hypothesis.control import currently_in_test_context

    if currently_in_test_context():
        event(text)


def folder_is_clean(folder: Path | None) -> bool:
    """Whether an output folder is absent or empty (nothing written by a refused command)."""
    return folder is None or not folder.exists() or (folder.is_dir() and not any(folder.iterdir()))


def check_contract(outcome: Outcome, command: str, *, folder: Path | None = None, names=None,
                   must_refuse: list[str] = (), may_finish: bool = False) -> str:
    """The contract of every draw ('reached', 'finished' or 'refused'): no traceback, within
    TIME_LIMIT; reached work; or (calibrate: may_finish) exit 0 with JSON; or exit code 2 and one
    line 'rodbreak: error: ...' naming an option of the command (or one of names), nothing in folder.
    must_refuse: the options whose drawn text must be refused (then the outcome must be a refusal)."""
    context = f"rodbreak {' '.join(outcome.args)}\nexit {outcome.code}\nstderr: {outcome.err}"
    assert "Traceback" not in outcome.err, context
    assert outcome.seconds < TIME_LIMIT, (outcome.seconds, context)
    if outcome.reached is not None:
        note(f"{command}: reached the {outcome.reached.stage}")
        assert not must_refuse, (f"reached the work with {must_refuse} that must be refused", context)
        return "reached"
    if may_finish and outcome.code == 0:
        note(f"{command}: finished")
        assert not must_refuse, (f"finished with {must_refuse} that must be refused", context)
        assert all(line.startswith(("rodbreak: warning:", "rodbreak: note:"))
                   for line in outcome.err.strip().splitlines()), context
        json.loads(outcome.out)
        return "finished"
    note(f"{command}: refused")
    lines = outcome.err.strip().splitlines()
    assert outcome.code == 2, context
    assert len(lines) == 1 and lines[0].startswith(("rodbreak: error: ", f"rodbreak: error in {command}: ")), context
    allowed = command_options(command) | set(names or ())
    assert names_one_of(lines[0], allowed), ("the error line names none of the options", context)
    assert folder_is_clean(folder), (f"a refused command wrote into {folder}: "
                                     f"{sorted(p.name for p in folder.iterdir())}", context)
    return "refused"


def check_plans(probe: Probe, outcome: Outcome) -> None:
    """Work reached with finite arguments after the planner accepted its run, every plan finite and fitting."""
    context = f"rodbreak {' '.join(outcome.args)}"
    check_arguments(outcome.reached, outcome)
    assert probe.plans, ("work reached before the resource planner saw its run", context)
    for plan in probe.plans:
        assert math.isfinite(plan.dt) and plan.dt > 0, (plan, context)
        assert math.isfinite(plan.duration) and plan.duration > 0, (plan, context)
        assert 0 < plan.n_steps <= resources.MAX_STEPS, (plan, context)
        assert plan.memory_bytes <= resources.MEMORY_FRACTION * resources.machine_memory(), (plan, context)
        assert plan.history_peak_bytes <= resources.HISTORY_LIMIT_BYTES, (plan, context)
        assert plan.wall_seconds <= resources.MAX_WALL_SECONDS, (plan, context)


def check_arguments(reached: Reached, outcome: Outcome) -> None:
    """The statics or dynamics reached with finite SI arguments: dt > 0, a finite rod, joint strengths > 0 (inf:
    unbreakable, never NaN), lambda >= 0."""
    context = f"rodbreak {' '.join(outcome.args)}"
    given = reached.given
    if reached.stage == "dynamics":
        rod = given["rod"]
        assert np.all(np.isfinite(rod.positions)) and rod.n_vertices >= 3, context
        if "dt" in given:
            assert math.isfinite(given["dt"]) and given["dt"] > 0, (given["dt"], context)
            assert math.isfinite(given["lam"]) and given["lam"] >= 0, (given["lam"], context)
            strength = np.asarray(given["strength"], dtype=float)
            assert not np.any(np.isnan(strength)) and np.all(strength > 0), (strength, context)
            assert math.isfinite(given["opening_time"]) and given["opening_time"] >= 0, context
    else:
        for value in list(given["args"]) + list(given["kwargs"].values()):
            if isinstance(value, float) or (isinstance(value, np.ndarray) and value.dtype.kind == "f"):
                assert np.all(np.isfinite(value)), (given, context)


def check_points(reached: Reached, outcome: Outcome) -> list[dict]:
    """A sweep reached with points whose every distinct one the planner accepts (planned here
    again, resources.check_plan), all their numbers finite."""
    from rodbreak.experiments.protocols import point_spec

    context = f"rodbreak {' '.join(outcome.args)}"
    points = reached.given["points"]
    assert points, ("a sweep reached with no points", context)
    seen = set()
    for point in points:
        for key, value in point.items():
            if isinstance(value, float):
                assert math.isfinite(value), (key, point, context)
        signature = json.dumps({k: v for k, v in point.items() if k not in ("index", "sample", "seed")},
                               sort_keys=True, default=str)
        if signature not in seen:
            seen.add(signature)
            plan = point_spec(point).plan()
            resources.check_plan(plan)
    return points


def same(value, expected) -> bool:
    """Whether a value reached the work as the SI value expected of its text."""
    return value is not None and math.isclose(float(value), expected, rel_tol=1e-9, abs_tol=0.0)


# --- what users type ---------------------------------------------------------------------------

UNITS = {
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9, "ps": 1e-12, "min": 60.0, "h": 3600.0},
    "speed": {"m/s": 1.0, "mm/s": 1e-3, "cm/s": 1e-2, "km/h": 1 / 3.6, "um/s": 1e-6},
    "stress": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9},
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6},
    "angle": {"deg": math.pi / 180, "rad": 1.0, "turn": 2 * math.pi},
    "curvature": {"1/m": 1.0, "1/cm": 100.0},
}
#: a unit of another kind than each
WRONG_UNITS = {"time": ["m", "kg", "MPa"], "speed": ["m", "s", "Hz"], "stress": ["m", "s", "kg"],
               "length": ["s", "MPa", "m/s"], "angle": ["m", "s"], "curvature": ["m", "s", "rad"]}
#: texts pint would read otherwise or not at all, for any kind
JUNK = ["", " ", "abc", "1 2 s", "1e", "--", "1_000 s", "1.2.3", "½ s", "9**9**9 s", "nan", "inf", "-inf",
        "1e400", "0x10", "1;rm -rf", "\x00", "é", "1,000", "[1]"]

numbers = st.one_of(
    st.builds(lambda mantissa, exponent: f"{mantissa:.3g}e{exponent}", st.floats(1.0, 9.99), st.integers(-15, 9)),
    st.floats(0.0, 1000.0, allow_nan=False).map(lambda x: f"{x:.4g}"),
    st.integers(-3, 100).map(str),
    st.sampled_from(["0", "-1", "0.5", "2.5", "1e-9", "1e9", "1e12"]))


def quantity(kind: str, examples: dict[str, float] | None = None, typical: dict[str, float] | None = None):
    """Texts of a quantity of kind and what they mean: (text, SI value) for a right text (a
    number, perhaps a plain SI one, and a unit; often a typical one of the option), (text,
    REFUSE) for a decimal comma or a unit of another kind, (text, ANY) for junk; with the
    extremes in examples."""
    units = UNITS[kind]
    right = st.builds(lambda number, space, unit: (f"{number}{' ' if unit[0].isdigit() else space}{unit}",
                                                   float(number) * units[unit]),
                      numbers, st.sampled_from(["", " "]), st.sampled_from(sorted(units)))
    if typical:
        right = st.one_of(st.sampled_from(sorted(typical.items())), right)
    plain = numbers.map(lambda number: (number, float(number)))
    comma = st.builds(lambda whole, decimals, space, unit: (f"{whole},{decimals}{space}{unit}", REFUSE),
                      st.integers(0, 99), st.integers(1, 999), st.sampled_from(["", " "]),
                      st.sampled_from(sorted(units)))
    wrong = st.builds(lambda number, unit: (f"{number} {unit}", REFUSE), numbers, st.sampled_from(WRONG_UNITS[kind]))
    junk = st.sampled_from(JUNK).map(lambda text: (text, ANY))
    drawn = [right, right, plain, comma, wrong, junk]
    return st.one_of(*drawn, st.sampled_from(sorted(examples.items()))) if examples else st.one_of(*drawn)


#: the issue's extreme durations (nan, inf and 1e400 s must be refused; 1e-310 s is subnormal: 1 / it overflows)
DURATIONS = {"1e-310 s": 1e-310, "1e-12 s": 1e-12, "1e-9 s": 1e-9, "1 us": 1e-6, "1 ms": 1e-3, "1 s": 1.0, "1e3 s": 1e3,
             "1e6 s": 1e6, "0 s": 0.0, "-1 ms": -1e-3, "nan s": math.nan, "1e400 s": math.inf, "inf s": math.inf}
#: the issue's time steps
TIME_STEPS = {"1e-15s": 1e-15, "1e-12 s": 1e-12, "1e-9 s": 1e-9, "50ns": 5e-8, "1 us": 1e-6, "1e-3 s": 1e-3,
              "1 s": 1.0, "0 s": 0.0, "-1ns": -1e-9, "nan s": math.nan}
#: the issue's speeds
SPEEDS = {"1e-310 m/s": 1e-310, "1e-9 m/s": 1e-9, "1e-6m/s": 1e-6, "1 mm/s": 1e-3, "3mm/s": 3e-3, "0.5 m/s": 0.5,
          "30 m/s": 30.0, "500 m/s": 500.0, "1e9 m/s": 1e9, "0 m/s": 0.0, "-1 m/s": -1.0, "nan m/s": math.nan}
STRESSES = {"19MPa": 1.9e7, "19.5 MPa": 1.95e7, "1 Pa": 1.0, "1e12 Pa": 1e12, "0 Pa": 0.0, "-19 MPa": -1.9e7}
LENGTHS = {"1e-310 m": 1e-310, "18cm": 0.18, "12 cm": 0.12, "3cm": 0.03, "2 mm": 2e-3, "1 um": 1e-6, "24 cm": 0.24,
           "1 m": 1.0, "0 m": 0.0, "-1 cm": -0.01}
ELEMENTS = st.sampled_from(["1", "2", "3", "4", "50", "120", "1e9", "auto", "AUTO", "0", "-5", "50.5", "1,000",
                            "10_000", "", "many"])

durations = quantity("time", DURATIONS, {"0.5 ms": 5e-4, "1ms": 1e-3, "2 ms": 2e-3, "10us": 1e-5, "50 us": 5e-5})
time_steps = quantity("time", TIME_STEPS, {"50ns": 5e-8, "0.1 us": 1e-7, "200 ns": 2e-7})
speeds = quantity("speed", SPEEDS, {"1mm/s": 1e-3, "3 mm/s": 3e-3, "30mm/s": 3e-2, "0.5 m/s": 0.5, "10m/s": 10.0,
                                    "20 m/s": 20.0, "40m/s": 40.0, "450 m/s": 450.0})
stresses = quantity("stress", STRESSES, {"19MPa": 1.9e7, "19.5 MPa": 1.95e7, "20MPa": 2e7, "1.5e7 Pa": 1.5e7})
lengths = quantity("length", LENGTHS, {"18cm": 0.18, "17.5 cm": 0.175, "20cm": 0.2, "3 cm": 0.03, "2mm": 2e-3,
                                       "12cm": 0.12, "1um": 1e-6})


def quantity_lists(items, max_size: int = 4, ranges=(), typical: dict | None = None):
    """Comma lists of 0 to max_size quantities (each drawn from items) or one of the ranges
    ('start:stop:count', ANY): (text, SI list), (text, REFUSE) or (text, ANY)."""
    def joined(drawn):
        meanings = [meaning for _, meaning in drawn]
        if not drawn or REFUSE in meanings:
            meaning = REFUSE  # an empty list, a decimal comma (it breaks the list) or a wrong unit
        elif ANY in meanings:
            meaning = ANY
        else:
            meaning = [float(m) for m in meanings]
        return ",".join(text for text, _ in drawn), meaning
    lists = st.lists(items, min_size=0, max_size=max_size).map(joined)
    drawn = [lists, lists] + ([st.sampled_from([(text, ANY) for text in ranges])] if ranges else [])
    return st.one_of(*drawn, st.sampled_from(sorted(typical.items()))) if typical else st.one_of(*drawn)


def speed_lists(max_size: int = 4):
    """Comma lists of 0 to max_size speeds, or a range."""
    return quantity_lists(speeds, max_size, ("1mm/s:30mm/s:4", "10m/s:40m/s:3", "1:2:0", "1mm/s:1mm/s:3",
                                             "0:1:3", "1mm/s:1m/s:1e9", "a:b:c"),
                          {"10m/s,20m/s,40m/s": [10.0, 20.0, 40.0], "5 m/s, 10 m/s, 20 m/s": [5.0, 10.0, 20.0],
                           "1mm/s,3mm/s,30mm/s": [1e-3, 3e-3, 3e-2],
                           "1mm/s,0.5m/s,30mm/s,3mm/s": [1e-3, 0.5, 3e-2, 3e-3],
                           "30 m/s": [30.0]})


def must_refuse(drawn: dict) -> list[str]:
    """The options whose drawn text must be refused (a decimal comma, a unit of another kind, not finite)."""
    refused = []
    for option, (text, meaning) in drawn.items():
        if meaning is REFUSE:
            refused.append(option)
        elif isinstance(meaning, float) and not math.isfinite(meaning):
            refused.append(option)
        elif isinstance(meaning, list) and not all(math.isfinite(v) for v in meaning):
            refused.append(option)
    return refused


def disorder_refusals(strength_disorder) -> list[str]:
    """['--strength-disorder ...'] where a drawn spread lies outside [0, 0.3] (the range it is refused out of)."""
    if strength_disorder is not None and isinstance(strength_disorder[1], list) and not (
            0 <= strength_disorder[1][0] <= 0.3):
        return ["--strength-disorder out of [0, 0.3]"]
    return []


def flags(drawn: dict) -> list[str]:
    """The command-line words of the drawn options."""
    return [word for option, (text, _) in drawn.items() for word in (option, text)]


def check_values(drawn: dict, reached_values: dict, outcome: Outcome) -> None:
    """Every drawn option with a definite reading reached the work as that SI value (finite)."""
    for option, (text, meaning) in drawn.items():
        if option not in reached_values or not isinstance(meaning, (float, list)):
            continue
        value = reached_values[option]
        if isinstance(meaning, list):
            assert value is not None and len(value) == len(meaning) and all(
                same(v, m) for v, m in zip(value, meaning)), (option, text, value, outcome.args)
        else:
            assert same(value, meaning), (option, text, value, outcome.args)
        for v in (value if isinstance(value, list) else [value]):
            assert math.isfinite(float(v)), (option, text, value, outcome.args)


def optional(strategy):
    """A drawn option, or None (not given; as likely as not)."""
    return st.one_of(st.none(), st.none(), strategy)


def given_options(**options) -> dict:
    """The drawn options given (not None), keyed by their flag (--name-with-dashes)."""
    return {"--" + name.replace("_", "-"): value for name, value in options.items() if value is not None}


# --- run ----------------------------------------------------------------------------------------

#: run's options drawn (their settings keys: the flags without dashes)
RUN_DRAWN = ("--dt", "--duration", "--incubation-time", "--crack-speed", "--sample-interval", "--critical-stress",
             "--end-distance", "--min-fragment-length")
run_draws = dict(dt=optional(time_steps), duration=optional(durations), incubation_time=optional(durations),
                 crack_speed=optional(speeds), sample_interval=optional(durations), elements=optional(ELEMENTS),
                 end_distance=optional(lengths), critical_stress=optional(stresses),
                 min_fragment_length=optional(lengths))


def case_run(probe, capfd, tmp_path, dt, duration, incubation_time, crack_speed, sample_interval, elements,
             end_distance, critical_stress, min_fragment_length=None) -> str:
    """`run --output DIR` with the drawn options: refused, or reached with their values and a plan that fits."""
    drawn = given_options(dt=dt, duration=duration, incubation_time=incubation_time, crack_speed=crack_speed,
                          sample_interval=sample_interval, end_distance=end_distance,
                          critical_stress=critical_stress, min_fragment_length=min_fragment_length)
    words = flags(drawn) + (["--elements", elements] if elements is not None else [])
    folder = tmp_path / f"run-{time.perf_counter_ns()}"
    outcome = rodbreak(probe, capfd, "run", "--json", "--output", folder, *words)
    refused = must_refuse(drawn) + (["--end-distance with --critical-stress"]
                                    if end_distance is not None and critical_stress is not None else [])
    verdict = check_contract(outcome, "run", folder=folder, must_refuse=refused)
    if verdict == "reached":
        check_plans(probe, outcome)
        (settings_given,), _ = probe.last("run")
        check_values(drawn, {option: settings_given[option[2:]] for option in RUN_DRAWN}, outcome)
    return verdict


@PROPERTY
@given(**run_draws)
@example(dt=("50ns", 5e-8), duration=("1ms", 1e-3), incubation_time=None, crack_speed=None, sample_interval=None,
         elements=None, end_distance=("18cm", 0.18), critical_stress=None, min_fragment_length=None)
@example(dt=None, duration=("0.5 ms", 5e-4), incubation_time=("5 us", 5e-6), crack_speed=("450m/s", 450.0),
         sample_interval=("20us", 2e-5), elements="120", end_distance=None, critical_stress=("19MPa", 1.9e7),
         min_fragment_length=("3 cm", 0.03))
def test_property_run(probe, capfd, tmp_path, **drawn):
    case_run(probe, capfd, tmp_path, **drawn)


# --- release ------------------------------------------------------------------------------------

#: release's options drawn, as the Release's fields
RELEASE_FIELDS = {"--curvature": "curvature", "--end-distance": "end_distance", "--twist": "twist",
                  "--position": "position", "--min-fragment-length": "min_fragment_length",
                  "--critical-stress": "sigma_c", "--duration": "duration"}
angles = quantity("angle", {"1e3 deg": math.radians(1e3), "-300deg": math.radians(-300), "7 rad": 7.0},
                  {"0deg": 0.0, "90 deg": math.pi / 2, "300deg": math.radians(300), "1 rad": 1.0})
release_draws = dict(held=st.sampled_from(["curvature", "end-distance"] * 3 + ["both", "neither"]),
                     curvature=(quantity("curvature", {"1e6 1/m": 1e6, "0 1/m": 0.0},
                                                 {"10 1/m": 10.0, "5/m": 5.0, "20 1/m": 20.0})),
                     end_distance=lengths, twist=optional(angles),
                     mode=optional(st.sampled_from(["cut", "end", "cut", "end", "both", ""])),
                     position=optional(lengths),
                     min_fragment_length=optional(lengths), critical_stress=optional(stresses),
                     elements=optional(ELEMENTS),
                     fracture_model=optional(st.sampled_from(["dynamic", "paper", "dynamic", "paper", "x"])),
                     duration=optional(durations))


def case_release(probe, capfd, tmp_path, held, curvature, end_distance, twist, mode, position, min_fragment_length,
                 critical_stress, elements, fracture_model, duration) -> str:
    """`release` of the held shape drawn (--curvature, --end-distance, both or neither) with the drawn options."""
    curvature = curvature if held in ("curvature", "both") else None
    end_distance = end_distance if held in ("end-distance", "both") else None
    drawn = given_options(curvature=curvature, end_distance=end_distance, twist=twist, position=position,
                          min_fragment_length=min_fragment_length, critical_stress=critical_stress,
                          duration=duration)
    words = flags(drawn) + [word for option, text in (("--mode", mode), ("--elements", elements),
                                                      ("--fracture-model", fracture_model)) if text is not None
                            for word in (option, text)]
    outcome = rodbreak(probe, capfd, "release", "--json", *words)
    verdict = check_contract(outcome, "release", must_refuse=must_refuse(drawn))
    if verdict == "reached":
        check_plans(probe, outcome)
        (release,), _ = probe.last("release")
        check_values(drawn, {option: getattr(release, name) for option, name in RELEASE_FIELDS.items()}, outcome)
        assert (release.curvature is None) != (release.end_distance is None), outcome.args
    return verdict


@PROPERTY
@given(**release_draws)
@example(held="curvature", curvature=("10 1/m", 10.0), end_distance=None, twist=None, mode=None, position=None,
         min_fragment_length=None, critical_stress=None, elements=None, fracture_model="paper", duration=None)
@example(held="end-distance", curvature=None, end_distance=("18cm", 0.18), twist=("300deg", math.radians(300)),
         mode="cut",
         position=("12 cm", 0.12), min_fragment_length=None, critical_stress=None, elements=None,
         fracture_model=None, duration=("1ms", 1e-3))
def test_property_release(probe, capfd, tmp_path, **drawn):
    case_release(probe, capfd, tmp_path, **drawn)


# --- impact -------------------------------------------------------------------------------------

IMPACT_FIELDS = {"--speed": "speed", "--min-fragment-length": "min_fragment_length", "--imperfection": "imperfection",
                 "--duration": "duration"}
impact_draws = dict(speed=optional(speeds), min_fragment_length=optional(lengths),
                    imperfection=optional(lengths), duration=optional(durations), elements=optional(ELEMENTS),
                    samples=optional(st.sampled_from(["1", "2", "0", "-1", "1e9", "x"])),
                    out=st.booleans(), workers=optional(st.sampled_from(["1", "0", "2", "-3"])))


def case_impact(probe, capfd, tmp_path, speed, min_fragment_length, imperfection, duration, elements, samples,
                out, workers) -> str:
    """`impact` at one speed with the drawn options (--out, --samples and --workers belong to a sweep)."""
    drawn = given_options(speed=speed, min_fragment_length=min_fragment_length, imperfection=imperfection,
                          duration=duration)
    folder = tmp_path / f"impact-{time.perf_counter_ns()}"
    words = flags(drawn) + [word for option, text in (("--elements", elements), ("--samples", samples),
                                                      ("--workers", workers)) if text is not None
                            for word in (option, text)] + (["--out", folder] if out else [])
    outcome = rodbreak(probe, capfd, "impact", "--json", *words)
    refused = must_refuse(drawn)
    if out and samples in (None, "1"):
        refused.append("--out with one speed")  # one speed writes nothing: --out must be refused
    if workers is not None and samples in (None, "1"):
        refused.append("--workers with one speed")
    verdict = check_contract(outcome, "impact", folder=folder, must_refuse=refused)
    if verdict == "reached" and outcome.reached.stage == "sweep":
        points = check_points(outcome.reached, outcome)
        if "--speed" in drawn and isinstance(drawn["--speed"][1], float):
            assert all(same(p["speed"], drawn["--speed"][1]) for p in points), outcome.args
    elif verdict == "reached":
        check_plans(probe, outcome)
        (impact,), _ = probe.last("impact")
        check_values(drawn, {option: getattr(impact, name) for option, name in IMPACT_FIELDS.items()}, outcome)
    return verdict


@PROPERTY
@given(**impact_draws)
@example(speed=("30 m/s", 30.0), min_fragment_length=None, imperfection=None, duration=None, elements=None,
         samples=None, out=False, workers=None)
@example(speed=("10m/s", 10.0), min_fragment_length=("2 mm", 2e-3), imperfection=("1 um", 1e-6),
         duration=("0.2 ms", 2e-4), elements="auto", samples="2", out=True, workers="1")
def test_property_impact(probe, capfd, tmp_path, **drawn):
    case_impact(probe, capfd, tmp_path, **drawn)


def case_impact_sweep(probe, capfd, tmp_path, speed, samples, out, workers, duration) -> str:
    """`impact --speed LIST --out DIR`: refused before any point or folder, or its points planned and as typed."""
    text, meaning = speed
    folder = tmp_path / f"impacts-{time.perf_counter_ns()}"
    drawn = given_options(duration=duration)
    words = flags(drawn) + [word for option, value in (("--samples", samples), ("--workers", workers))
                            if value is not None for word in (option, value)] + (["--out", folder] if out else [])
    outcome = rodbreak(probe, capfd, "impact", "--json", "--speed", text, *words)
    refused = must_refuse({"--speed": speed, **drawn})
    several = isinstance(meaning, list) and len(set(meaning)) >= 3
    if isinstance(meaning, list) and 1 < len(set(meaning)) < 3:
        refused.append("--speed with fewer than 3 different speeds")
    if several and not out:
        refused.append("--out missing for several speeds")
    verdict = check_contract(outcome, "impact", folder=folder, must_refuse=refused)
    if verdict == "reached" and outcome.reached.stage == "sweep":
        points = check_points(outcome.reached, outcome)
        if isinstance(meaning, list):
            assert sorted({p["speed"] for p in points}) == pytest.approx(sorted(set(meaning)), rel=1e-9), outcome.args
    elif verdict == "reached":
        check_plans(probe, outcome)
    return verdict


impact_sweep_draws = dict(speed=speed_lists(), samples=optional(st.sampled_from(["1", "2", "0"])),
                          out=st.sampled_from([True] * 4 + [False]),
                          workers=optional(st.sampled_from(["1", "1", "0", "100000"])), duration=optional(durations))


@PROPERTY
@given(**impact_sweep_draws)
@example(speed=("10m/s,20m/s,40m/s", [10.0, 20.0, 40.0]), samples=None, out=True, workers="1", duration=None)
@example(speed=("10m/s:40m/s:4", ANY), samples="2", out=True, workers=None, duration=("0.5ms", 5e-4))
def test_property_impact_sweep(probe, capfd, tmp_path, **drawn):
    case_impact_sweep(probe, capfd, tmp_path, **drawn)


# --- converge -----------------------------------------------------------------------------------

CONVERGE_KEYWORDS = {"--duration": "duration", "--critical-stress": "critical_stress", "--end-distance": "end_distance",
                     "--min-fragment-length": "min_fragment_length"}
LEVELS = st.sampled_from(["50,100", "100,200,400", "2,3", "1,2", "100,50", "50", "", "50,1e9", "50,100000000",
                          "50.5,100", "50;100", "1,000,2,000", "auto"])
converge_draws = dict(duration=optional(durations), incubation_time=optional(durations),
                      crack_speed=optional(speeds), critical_stress=optional(stresses), end_distance=optional(lengths),
                      min_fragment_length=optional(lengths), levels=optional(LEVELS),
                      fracture_model=optional(st.sampled_from(["dynamic", "paper"])), out=st.booleans())


def case_converge(probe, capfd, tmp_path, duration, incubation_time, crack_speed, critical_stress, end_distance,
                  min_fragment_length, levels, fracture_model, out) -> str:
    """`converge` with the drawn options (and --out DIR)."""
    drawn = given_options(duration=duration, incubation_time=incubation_time, crack_speed=crack_speed,
                          critical_stress=critical_stress, end_distance=end_distance,
                          min_fragment_length=min_fragment_length)
    folder = tmp_path / f"converge-{time.perf_counter_ns()}"
    words = flags(drawn) + [word for option, value in (("--levels", levels), ("--fracture-model", fracture_model))
                            if value is not None for word in (option, value)] + (["--out", folder] if out else [])
    outcome = rodbreak(probe, capfd, "converge", "--json", *words)
    refused = must_refuse(drawn)
    if end_distance is not None and critical_stress is not None:
        refused.append("--end-distance with --critical-stress")
    if fracture_model == "paper" and (incubation_time is not None or crack_speed is not None):
        refused.append("--crack-speed or --incubation-time with the paper model")
    verdict = check_contract(outcome, "converge", folder=folder, must_refuse=refused)
    if verdict == "reached":
        check_plans(probe, outcome)
        args, kwargs = probe.last("converge")
        check_values(drawn, {option: kwargs.get(name) for option, name in CONVERGE_KEYWORDS.items()}, outcome)
    return verdict


@PROPERTY
@given(**converge_draws)
@example(duration=("1ms", 1e-3), incubation_time=None, crack_speed=None, critical_stress=None,
         end_distance=("18cm", 0.18), min_fragment_length=None, levels="50,100", fracture_model="paper", out=True)
def test_property_converge(probe, capfd, tmp_path, **drawn):
    case_converge(probe, capfd, tmp_path, **drawn)


# --- calibrate ----------------------------------------------------------------------------------

def csv_text(header: str, rows) -> str:
    """A CSV of a header and rows of texts."""
    return header + "\n" + "".join(",".join(row) + "\n" for row in rows)


#: cells of a bench CSV: numbers, and texts that must be refused (a decimal comma splits the row) or are junk
cells = st.one_of(numbers.map(lambda text: (text, float(text))),
                  st.sampled_from([("17,4", REFUSE), ("1e400", ANY), ("nan", ANY), ("", ANY), ("x", ANY),
                                   ("19 MPa", ANY), ("-inf", ANY)]))
strength_rows = st.lists(cells, min_size=0, max_size=8)
calibrate_draws = dict(
    strengths=optional(st.tuples(st.sampled_from(["MPa", "Pa", "GPa", "m", "", "furlong"]), strength_rows,
                                 st.booleans())),
    trials=optional(st.lists(st.tuples(cells.map(lambda cell: cell[0]), cells.map(lambda cell: cell[0]),
                                       st.sampled_from(["2", "3", "1", "0", "1e20", "2.5", "3,0", "-1", "x"])),
                             min_size=0, max_size=5)),
    strength_length=optional(lengths), output=st.booleans())


def case_calibrate(probe, capfd, tmp_path, strengths, trials, strength_length, output) -> str:
    """`calibrate` with drawn bench files: finished with finite constants read as written, or refused."""
    folder = tmp_path / f"calibrate-{time.perf_counter_ns()}"
    words, expect = [], {}
    stamp = time.perf_counter_ns()
    if strengths is not None:
        unit, rows, with_length = strengths
        path = tmp_path / f"strengths-{stamp}.csv"
        header = f"strength [{unit}]" + (",length [cm]" if with_length else "")
        path.write_text(csv_text(header, [[text] + (["6"] if with_length else []) for text, _ in rows]),
                        encoding="utf-8")
        words += ["--strengths", path]
        factor = UNITS["stress"].get(unit)
        meanings = [meaning for _, meaning in rows]
        expect["strengths"] = (REFUSE if factor is None or REFUSE in meanings or len(rows) < 3
                               else ANY if ANY in meanings else [float(m) for m in meanings])
    if trials is not None:
        path = tmp_path / f"trials-{stamp}.csv"
        path.write_text(csv_text("twist [deg],end_distance [cm],fragments", trials), encoding="utf-8")
        words += ["--trials", path]
    if strength_length is not None:
        words += ["--strength-length", strength_length[0]]
    if output:
        words += ["--output", folder]
    if not words:
        words = ["--trials", "examples/data/trials.csv"]
    outcome = rodbreak(probe, capfd, "calibrate", "--json", *words)
    refused = [] if expect.get("strengths") is not REFUSE else ["--strengths"]
    verdict = check_contract(outcome, "calibrate", folder=folder if output else None, must_refuse=refused,
                             may_finish=True)
    if verdict == "finished":
        payload = json.loads(outcome.out)
        numbers = [v for v in re.findall(r"-?\d+\.?\d*(?:e[+-]?\d+)?", outcome.out)]
        assert all(math.isfinite(float(v)) and abs(float(v)) < 1e300 for v in numbers), outcome.out
        assert "Infinity" not in outcome.out and "NaN" not in outcome.out, outcome.out
        if strengths is not None:
            weibull = payload["weibull"]
            assert weibull["n"] == len(strengths[1]), (weibull, outcome.args)
            assert 0 < weibull["weibull_modulus"] < 1e6, (weibull, outcome.args)
            if not strengths[2]:
                assert weibull["reference_length_m"] is None, (weibull, outcome.args)
            values = expect["strengths"]
            if isinstance(values, list) and not strengths[2] and 0 < min(values) and max(values) < 1e3 * min(values):
                from scipy.stats import weibull_min

                modulus, _, scale = weibull_min.fit(values, floc=0.0)  # the maximum-likelihood fit, read as written
                assert math.isclose(weibull["weibull_modulus"], modulus, rel_tol=1e-3), (weibull, modulus, values)
                assert math.isclose(weibull["weibull_scale_pa"], scale, rel_tol=1e-3), (weibull, scale, values)
        for row, trial in zip(trials or [], payload.get("trials", [])):
            assert same(trial["twist_rad"], math.radians(float(row[0]))), (trial, row, outcome.args)
            assert same(trial["end_distance_m"], float(row[1]) / 100), (trial, row, outcome.args)
            assert trial["n_fragments"] == int(row[2]) and 1 <= trial["n_fragments"] <= 10_000, (trial, row)
    return verdict


@pytest.fixture
def unpatched():
    """A Probe of nothing: calibrate runs whole."""
    return Probe()


@PROPERTY
@given(**calibrate_draws)
@example(strengths=("MPa", [("17.4", 1.74e7), ("24.9", 2.49e7), ("19", 1.9e7)], False), trials=None,
         strength_length=None, output=True)
@example(strengths=None, trials=[("0", "17.1", "4"), ("30", "17.3", "3")], strength_length=None, output=False)
def test_property_calibrate(unpatched, capfd, tmp_path, **drawn):
    case_calibrate(unpatched, capfd, tmp_path, **drawn)


# --- quench and phase-diagram -------------------------------------------------------------------

ratios = quantity_lists(st.sampled_from([("0.02", 0.02), ("2percent", 0.02), ("0", 0.0), ("0.3", 0.3),
                                         ("0,02", REFUSE), ("-1", -1.0), ("5", 5.0), ("nan", math.nan),
                                         ("2 %", ANY), ("1 m", REFUSE)]), 1)
WORKERS = st.sampled_from(["1", "0", "-1", "100000", "x"])
quench_draws = dict(speeds=optional(speed_lists()), samples=optional(st.sampled_from(["1", "2", "0", "1e9", "x"])),
                    strength_disorder=optional(ratios), workers=optional(WORKERS),
                    fracture_model=optional(st.sampled_from(["dynamic", "paper", "both"])),
                    seed=optional(st.sampled_from(["3", "-1", "x"])))


def case_quench(probe, capfd, tmp_path, speeds, samples, strength_disorder, workers, fracture_model, seed) -> str:
    """`quench --out DIR` with the drawn options: refused before its folder, or its points as typed and planned."""
    folder = tmp_path / f"quench-{time.perf_counter_ns()}"
    drawn = given_options(speeds=speeds, strength_disorder=strength_disorder)
    words = flags(drawn) + [word for option, value in (("--samples", samples), ("--workers", workers),
                                                       ("--fracture-model", fracture_model), ("--seed", seed))
                            if value is not None for word in (option, value)]
    outcome = rodbreak(probe, capfd, "quench", "--json", "--out", folder, *words)
    refused = must_refuse(drawn)
    if speeds is not None and isinstance(speeds[1], list):
        if len(set(speeds[1])) < 3:
            refused.append("--speeds with fewer than 3 different speeds")
        if any(v <= 0 for v in speeds[1]):
            refused.append("--speeds with a speed <= 0")
    refused += disorder_refusals(strength_disorder)
    verdict = check_contract(outcome, "quench", folder=folder, must_refuse=refused)
    if verdict == "reached":
        assert outcome.reached.stage == "sweep", outcome.args
        points = check_points(outcome.reached, outcome)
        if speeds is not None and isinstance(speeds[1], list):
            assert sorted({p["speed"] for p in points}) == pytest.approx(sorted(set(speeds[1])), rel=1e-9)
        if strength_disorder is not None and isinstance(strength_disorder[1], list):
            assert all(same(p["strength_disorder"], strength_disorder[1][0]) for p in points), points[0]
    return verdict


@PROPERTY
@given(**quench_draws)
@example(speeds=("1mm/s,30mm/s,0.5m/s", [1e-3, 3e-2, 0.5]), samples="1", strength_disorder=("2percent", [0.02]),
         workers="1", fracture_model="paper", seed=None)
@example(speeds=None, samples=None, strength_disorder=None, workers=None, fracture_model=None, seed=None)
def test_property_quench(probe, capfd, tmp_path, **drawn):
    case_quench(probe, capfd, tmp_path, **drawn)


angle_lists = quantity_lists(angles, 3,
                             ("0deg:345deg:8", "0deg:300deg:2", "0:1:0", "0deg:10turn:3"))
length_lists = quantity_lists(lengths, 3, ("16.5cm:23.5cm:8", "19cm:23cm:2", "30cm:40cm:2", "1cm:2cm:1e9"))
phase_diagram_draws = dict(twist=optional(angle_lists), end_distance=optional(length_lists),
                           min_fragment_length=optional(lengths), strength_disorder=optional(ratios),
                           samples=optional(st.sampled_from(["1", "2", "0", "x"])), workers=optional(WORKERS))


def case_phase_diagram(probe, capfd, tmp_path, twist, end_distance, min_fragment_length, strength_disorder,
                       samples, workers) -> str:
    """`phase-diagram --out DIR` with the drawn options."""
    folder = tmp_path / f"phase-{time.perf_counter_ns()}"
    drawn = given_options(twist=twist, end_distance=end_distance, min_fragment_length=min_fragment_length,
                          strength_disorder=strength_disorder)
    words = flags(drawn) + [word for option, value in (("--samples", samples), ("--workers", workers))
                            if value is not None for word in (option, value)]
    outcome = rodbreak(probe, capfd, "phase-diagram", "--json", "--out", folder, *words)
    refused = must_refuse(drawn)
    if end_distance is not None and isinstance(end_distance[1], list) and not all(
            0 < d < 0.24 for d in end_distance[1]):
        refused.append("--end-distance outside (0, L)")
    refused += disorder_refusals(strength_disorder)
    verdict = check_contract(outcome, "phase-diagram", folder=folder, must_refuse=refused)
    if verdict == "reached":
        assert outcome.reached.stage == "sweep", outcome.args
        points = check_points(outcome.reached, outcome)
        for option, key in (("--twist", "twist"), ("--end-distance", "end_distance")):
            if option in drawn and isinstance(drawn[option][1], list):
                assert sorted({p[key] for p in points}) == pytest.approx(sorted(set(drawn[option][1])), rel=1e-9)
    return verdict


@PROPERTY
@given(**phase_diagram_draws)
@example(twist=("0deg,300deg", [0.0, math.radians(300)]), end_distance=("19cm,23cm", [0.19, 0.23]),
         min_fragment_length=("3cm", 0.03), strength_disorder=None, samples=None, workers="1")
def test_property_phase_diagram(probe, capfd, tmp_path, **drawn):
    case_phase_diagram(probe, capfd, tmp_path, **drawn)


# --- reproduce ----------------------------------------------------------------------------------

reproduce_draws = dict(out=st.sampled_from(["new", "", " ", "file", "theirs", "nested/deep"]),
                       workers=optional(WORKERS), full=st.booleans(), as_json=st.booleans(),
                       scheduler=optional(st.sampled_from(["junk", "", "tcp://", "tcp://127.0.0.1:1"])))


def case_reproduce(probe, capfd, tmp_path, out, workers, full, as_json, scheduler) -> str:
    """`reproduce --out DIR`: refused with the folder as it was (a user's file and folder kept), or its first
    sweep reached."""
    base = tmp_path / f"reproduce-{time.perf_counter_ns()}"
    base.mkdir()
    folder = {"new": base / "paper", "file": base / "notes.txt", "theirs": base / "theirs",
              "nested/deep": base / "a" / "b"}.get(out)
    if out == "file":
        folder.write_text("mine")
    if out == "theirs":
        folder.mkdir()
        (folder / "thesis.txt").write_text("mine")
    before = sorted(str(p.relative_to(base)) for p in base.rglob("*"))
    words = [word for option, value in (("--workers", workers), ("--scheduler", scheduler)) if value is not None
             for word in (option, value)] + (["--full"] if full else []) + (["--json"] if as_json else [])
    outcome = rodbreak(probe, capfd, "reproduce", "--out", out if folder is None else folder, *words)
    refused = ["--out"] if out.strip() == "" or out == "file" else []
    verdict = check_contract(outcome, "reproduce", must_refuse=refused)
    if verdict == "refused":
        assert sorted(str(p.relative_to(base)) for p in base.rglob("*")) == before, outcome.args
    if out == "file":
        assert folder.read_text() == "mine"
    if out == "theirs":
        assert (folder / "thesis.txt").read_text() == "mine"
    if verdict == "reached":
        assert outcome.reached.stage == "sweep", outcome.args
        check_points(outcome.reached, outcome)
        assert folder is not None and folder in outcome.reached.given["out_dir"].parents, outcome.reached.given
    return verdict


@PROPERTY
@given(**reproduce_draws)
@example(out="new", workers="1", full=False, as_json=True, scheduler=None)
def test_property_reproduce(probe, capfd, tmp_path, **drawn):
    case_reproduce(probe, capfd, tmp_path, **drawn)


# --- sweep configs of the quench and impact protocols -----------------------------------------

def toml_string(text: str) -> str:
    """A TOML basic string of text."""
    return json.dumps(text)


sweep_draws = dict(
    protocol=st.sampled_from(["quench", "impact"]), out=st.sampled_from(["new"] * 8 + ["", " "]),
    samples=optional(st.sampled_from(["1", "2", "0", "-1", "1e3", "\"2\"", "2.5"])),
    seed=optional(st.sampled_from(["1", "0", "-1", "\"x\"", "1e400"])),
    speed=speed_lists(3),
    fixed=st.dictionaries(st.sampled_from(["duration", "min_fragment_length", "strength_disorder", "sigma_c",
                                           "critical_stress", "dt", "n_elements", "incubation_time"]),
                          st.one_of(durations, lengths, stresses, st.sampled_from([("0.02", 0.02), ("0,02", REFUSE),
                                                                                 ("50", ANY), ("auto", ANY)])),
                          max_size=3),
    disorder=optional(st.sampled_from(['["weibull", "19 MPa", "6 MPa"]', '["weibull", "19 MPa", 6]',
                                       '["normal", "19 MPa", "1 MPa"]', '["normal", "19,5 MPa", "1 MPa"]',
                                       '["uniform", "1 MPa", "0 MPa"]', '["lognormal", "19 MPa", 0.1]'])))


def case_sweep(probe, capfd, tmp_path, protocol, out, samples, seed, speed, fixed, disorder) -> str:
    """`sweep CONFIG --out DIR` of a drawn quench or impact config: refused naming a key, or its points planned."""
    stamp = time.perf_counter_ns()
    folder = tmp_path / f"sweep-{stamp}"
    lines = [f"protocol = {toml_string(protocol)}"]
    lines += [f"samples = {samples}"] if samples is not None else []
    lines += [f"seed = {seed}"] if seed is not None else []
    items = [item for item in speed[0].split(",")] if ":" not in speed[0] else None
    lines += ["[grid]", "speed = " + (toml_string(speed[0]) if items is None else
                                      "[" + ", ".join(toml_string(item) for item in items) + "]")]
    if fixed:
        lines += ["[fixed]"] + [f"{key} = {toml_string(text)}" for key, (text, _) in fixed.items()]
    if disorder is not None:
        lines += ["[distributions]", f"sigma_c = {disorder}"]
    path = tmp_path / f"sweep-{stamp}.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    outcome = rodbreak(probe, capfd, "sweep", path, "--out", folder if out == "new" else out, "--json",
                       "--workers", "1")
    keys = ["protocol", "samples", "seed", "speed", "grid", "fixed", "distributions", *fixed, "sigma_c",
            "critical_stress", str(path), path.name]
    refused = must_refuse({f"fixed {key}": value for key, value in fixed.items()
                           if key not in ("n_elements",)}) + (["--out"] if out != "new" else [])
    if speed[1] is REFUSE and items is not None and all("," not in item for item in items) and items != [""]:
        refused.append("speed")
    if disorder is not None and "19,5" in disorder:
        refused.append("sigma_c distribution with a decimal comma")
    if disorder is not None and ("sigma_c" in fixed or "critical_stress" in fixed):
        refused.append("sigma_c given twice")
    verdict = check_contract(outcome, "sweep", folder=folder, names=keys, must_refuse=refused)
    if verdict == "reached":
        points = check_points(outcome.reached, outcome)
        assert all(p.get("seed") is not None for p in points), points[0]
        if isinstance(speed[1], list):
            assert sorted({p["speed"] for p in points}) == pytest.approx(sorted(set(speed[1])), rel=1e-9)
        for key, (text, meaning) in fixed.items():
            if isinstance(meaning, float):
                assert all(same(p[key], meaning) for p in points), (key, text, points[0])
    return verdict


@PROPERTY
@given(**sweep_draws)
@example(protocol="quench", out="new", samples="1", seed="1", speed=("1mm/s,3mm/s", [1e-3, 3e-3]), fixed={},
         disorder=None)
@example(protocol="impact", out="new", samples=None, seed=None, speed=("30 m/s", [30.0]),
         fixed={"duration": ("0.5 ms", 5e-4)}, disorder='["weibull", "19 MPa", 6]')
def test_property_sweep(probe, capfd, tmp_path, **drawn):
    case_sweep(probe, capfd, tmp_path, **drawn)


# --- good inputs reach the work -----------------------------------------------------------------

GOOD = [
    ("run", case_run, dict(dt=("50ns", 5e-8), duration=("1ms", 1e-3), incubation_time=None, crack_speed=None,
                           sample_interval=None, elements=None, end_distance=("18cm", 0.18), critical_stress=None)),
    ("run", case_run, dict(dt=None, duration=("0.5 ms", 5e-4), incubation_time=("5 us", 5e-6),
                           crack_speed=("450m/s", 450.0), sample_interval=("20us", 2e-5), elements="120",
                           end_distance=None, critical_stress=("19.5 MPa", 1.95e7))),
    ("release", case_release, dict(held="curvature", curvature=("10 1/m", 10.0), end_distance=None, twist=None,
                                   mode=None,
                                   position=None, min_fragment_length=None, critical_stress=None, elements=None,
                                   fracture_model="paper", duration=None)),
    ("release", case_release, dict(held="end-distance", curvature=None, end_distance=("18cm", 0.18),
                                   twist=("300deg", math.radians(300)),
                                   mode="cut", position=("12 cm", 0.12), min_fragment_length=None,
                                   critical_stress=None, elements=None, fracture_model=None,
                                   duration=("1ms", 1e-3))),
    ("impact", case_impact, dict(speed=("30 m/s", 30.0), min_fragment_length=None, imperfection=None, duration=None,
                                 elements=None, samples=None, out=False, workers=None)),
    ("impact", case_impact_sweep, dict(speed=("10m/s,20m/s,40m/s", [10.0, 20.0, 40.0]), samples=None, out=True,
                                       workers="1", duration=None)),
    ("converge", case_converge, dict(duration=("1ms", 1e-3), incubation_time=None, crack_speed=None,
                                     critical_stress=None, end_distance=("18cm", 0.18), min_fragment_length=None,
                                     levels="50,100", fracture_model="paper", out=True)),
    ("quench", case_quench, dict(speeds=("1mm/s,30mm/s,0.5m/s", [1e-3, 3e-2, 0.5]), samples="1",
                                 strength_disorder=("2percent", [0.02]), workers="1", fracture_model="paper",
                                 seed=None)),
    ("phase-diagram", case_phase_diagram, dict(twist=("0deg,300deg", [0.0, math.radians(300)]),
                                               end_distance=("19cm,23cm", [0.19, 0.23]),
                                               min_fragment_length=("3cm", 0.03), strength_disorder=None,
                                               samples=None, workers="1")),
    ("reproduce", case_reproduce, dict(out="new", workers="1", full=False, as_json=False, scheduler=None)),
    ("sweep", case_sweep, dict(protocol="quench", out="new", samples="1", seed="1",
                               speed=("1mm/s,3mm/s", [1e-3, 3e-3]), fixed={"duration": ("1 ms", 1e-3)},
                               disorder=None)),
    ("sweep", case_sweep, dict(protocol="impact", out="new", samples="2", seed=None, speed=("30 m/s", [30.0]),
                               fixed={"min_fragment_length": ("2 mm", 2e-3)}, disorder='["weibull", "19 MPa", 6]')),
]


@pytest.mark.parametrize("command, case, drawn", GOOD, ids=[f"{row[0]}-{i}" for i, row in enumerate(GOOD)])
def test_good_inputs_reach_the_work(probe, capfd, tmp_path, command, case, drawn):
    assert case(probe, capfd, tmp_path, **drawn) == "reached"


@pytest.mark.parametrize("drawn", [
    dict(strengths=("MPa", [("17.4", 1.74e7), ("24.9", 2.49e7), ("19", 1.9e7)], False), trials=None,
         strength_length=None, output=True),
    dict(strengths=None, trials=[("0", "17.1", "4"), ("30", "17.3", "3")], strength_length=None, output=False)])
def test_good_bench_files_calibrate(unpatched, capfd, tmp_path, drawn):
    assert case_calibrate(unpatched, capfd, tmp_path, **drawn) == "finished"
