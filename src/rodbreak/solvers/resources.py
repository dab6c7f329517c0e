"""What a run will take of the machine, planned from its settings alone, and the one check that
refuses, before any statics or dynamics, a run that would not fit.

A RunPlan counts the time steps (duration / dt), the samples of the history kept, the slots of
the incubation-time average (incubation time / dt per vertex) and the companion run behind C;
from them it estimates the memory (the history's arrays and their copies while the stretches
are merged, the averaging window, the companion's curvature history) and the wall time
(SECONDS_PER_VERTEX_STEP per vertex and step). check_plan refuses, in one line naming the
settings that would make the run fit, a run whose crack opening or incubation time does not fit
in its duration, whose memory passes HISTORY_LIMIT_BYTES (the history) or MEMORY_FRACTION of
this machine, or whose steps pass MAX_STEPS or expected wall time MAX_WALL_SECONDS. Every
protocol (cascade.replay and predict, Quench, Release, Impact, simulate, converge's ladder,
a sweep's points) plans its run through here before it starts; the plan changes nothing in a
run it accepts.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

from .history import format_time
from ..errors import ParameterError

#: wall time of one step per vertex [s]: docs/scaling.png (benchmarks/bench_scaling.py, this
#: project's machine) measures 33 us a step at 400 elements and 68 us at 800, 82-85 ns per
#: vertex; dynamics.CHUNK_VERTEX_STEPS (2e6 vertex-steps, about 0.15 s) says the same
SECONDS_PER_VERTEX_STEP = 85e-9
#: the cascade of every protocol is what breaks within this time after the first crack [s]
#: (cascade.run_cascade's cascade_window): the twist protocol's 2 ms after its first crack at
#: t = 0, well past the time the bending waves of a crack take to reach the ends of a 24 cm rod
#: (declared once, with the settings: experiments_registry)
from ..experiments.registry import CASCADE_WINDOW  # noqa: E402, F401  (re-exported)
#: most time steps of one run
MAX_STEPS = 10 ** 9
#: longest expected wall time of one run [s]
MAX_WALL_SECONDS = 24 * 3600.0
#: largest history a run may hold while it runs [bytes] (its arrays and their copies)
HISTORY_LIMIT_BYTES = 2 * 2 ** 30
#: share of this machine's memory one run may take (the rest: the system, other workers)
MEMORY_FRACTION = 0.5
#: copies of the history alive at once: the stretches' buffers, their final-layout copies and
#: the merged history (cascade.run._merge); a plain simulate keeps one
CASCADE_HISTORY_COPIES = 3
#: copies of the incubation-time window: the run's, the companion run's and np.insert's at a split
WINDOW_COPIES = 3
#: memory the companion run behind C may use for its curvature history [bytes]
COMPANION_HISTORY_BYTES = 256 * 2 ** 20
#: floats of one sample besides the per-vertex fields: its time and the 6 energies, less one
#: for the twist (one value per link, a link fewer than vertices)
SAMPLE_SCALARS = 6
#: floats per vertex of one sample: positions (3), twist (one per link), curvature, twist density
SAMPLE_VERTEX_FLOATS = 6
#: flags a setting has where it is not --<name with dashes> (the first a command has is its)
FLAGS = {"n_elements": ("--elements", "--levels"), "speed": ("--speed", "--speeds"),
         "sigma_c": ("--critical-stress",)}


@dataclass(frozen=True)
class RunPlan:
    """What one run will take, from its settings: n_steps steps of dt [s] over duration [s] on
    n_vertices and at most n_cracks cracks (each adds a vertex to the history's layout),
    n_samples samples of its history kept (and its stress history where stress_history),
    window_slots samples per vertex in the incubation-time average,
    companion_steps and companion_samples of the run behind C, the fracture model's
    opening_time and incubation_time [s], its crack_speed and the fastest one, the Rayleigh
    wave speed [m/s]; copies of the history alive at once; knobs: the
    settings (with 'raise' or 'lower') that shrink it besides duration, dt and n_elements
    (a quench's speed: lower)."""

    what: str
    n_vertices: int
    n_cracks: int
    dt: float
    duration: float
    n_steps: int
    n_samples: int
    stress_history: bool = True
    window_slots: int = 1
    companion_steps: int = 0
    companion_samples: int = 0
    opening_time: float = 0.0
    incubation_time: float = 0.0
    crack_speed: float = math.inf
    max_crack_speed: float = math.inf
    history_copies: int = CASCADE_HISTORY_COPIES
    knobs: tuple[tuple[str, str], ...] = ()

    @property
    def history_bytes(self) -> float:
        """Bytes of the history arrays the run returns: times, positions, twist, curvature,
        twist density, energies (and stress)."""
        per_vertex = SAMPLE_VERTEX_FLOATS + (1 if self.stress_history else 0)
        return 8.0 * self.n_samples * (per_vertex * self.history_vertices + SAMPLE_SCALARS)

    @property
    def history_vertices(self) -> int:
        """Vertices of the history's final layout, at most: one more per crack."""
        return self.n_vertices + self.n_cracks

    @property
    def history_peak_bytes(self) -> float:
        """Bytes of history alive at once while the run ends (its copies, then the stress)."""
        fields = 8.0 * self.n_samples * (SAMPLE_VERTEX_FLOATS * self.history_vertices + SAMPLE_SCALARS)
        return self.history_copies * fields + self.history_bytes - fields

    @property
    def window_bytes(self) -> float:
        """Bytes of the incubation-time average's window: WINDOW_COPIES of M x slots floats (one
        fewer without a companion run)."""
        copies = WINDOW_COPIES if self.companion_steps else WINDOW_COPIES - 1
        return 0.0 if self.window_slots <= 1 else 8.0 * copies * self.n_vertices * self.window_slots

    @property
    def companion_bytes(self) -> float:
        """Bytes of the companion run's curvature history (times and M curvatures a sample)."""
        return 8.0 * self.companion_samples * (self.n_vertices + 1)

    @property
    def memory_bytes(self) -> float:
        """Bytes the run needs at most: history, window and companion together."""
        return self.history_peak_bytes + self.window_bytes + self.companion_bytes

    @property
    def wall_seconds(self) -> float:
        """Expected wall time [s]: the run's and the companion's steps times SECONDS_PER_VERTEX_STEP per vertex."""
        return (self.n_steps + self.companion_steps) * self.n_vertices * SECONDS_PER_VERTEX_STEP


#: the count a plan takes for a number of steps, samples or slots too large for an integer
#: (a duration of 1e-310 m/s's impact, infinite): more than any limit, so that the plan is refused
COUNT_CAP = 2 ** 62


def count_of(value: float) -> int:
    """round(value) as an int, COUNT_CAP for a non-finite or larger value."""
    return int(round(value)) if value < COUNT_CAP else COUNT_CAP


def steps_of(duration: float, dt: float) -> int:
    """Time steps of a run of duration [s] in steps of dt [s] (as the runs count them)."""
    return count_of(duration / dt)


def sample_every(sample_interval: float | None, dt: float) -> int:
    """Steps between two samples of the history: sample_interval [s] / dt [s] (None: every step)."""
    return 1 if sample_interval is None else max(1, count_of(sample_interval / dt))


def window_slots(incubation_time: float, dt: float) -> int:
    """Slots per vertex of the incubation-time average: incubation_time / dt [s / s], at least 1."""
    return max(1, count_of(incubation_time / dt))


def companion_every(n_steps: int, n_vertices: int, slots: int) -> int:
    """Steps between the samples of the companion run behind C: every step, unless its
    curvature history (M floats a sample) would pass COMPANION_HISTORY_BYTES, then every k-th,
    k at most a tenth of the averaging window (slots)."""
    if slots <= 1:
        return 1
    every = int(math.ceil(n_steps * n_vertices * 8 / COMPANION_HISTORY_BYTES))
    return max(1, min(every, slots // 10))


def most_cracks(length: float, n_vertices: int, min_fragment_length: float) -> int:
    """The most cracks a rod of length [m] on n_vertices can take: every piece at least lambda [m]
    long (L / lambda pieces), and no more than its joints."""
    joints = max(0, n_vertices - 2)
    if min_fragment_length <= 0.0:
        return joints
    pieces = length / min_fragment_length * (1 + 1e-9)
    return joints if not pieces < joints + 1 else max(0, int(math.floor(pieces)) - 1)


def cascade_plan(material, n_vertices: int, dt: float, duration: float, sample_interval: float | None,
                 model, min_fragment_length: float, measure_C: bool = True, what: str = "the cascade",
                 knobs: tuple[tuple[str, str], ...] = ()) -> RunPlan:
    """The plan of a cascade (cascade.run_cascade) of a rod of n_vertices for duration [s] in
    steps of dt [s], sampled every sample_interval [s] (None: every step), under the fracture
    model (a fracture.FractureModel), with its companion run behind C (measure_C; the time bending
    waves at lambda [m] take to cross the whole rod, an upper bound of the run's)."""
    from ..model.theory import bending_packet_time

    n_steps = steps_of(duration, dt)
    slots = window_slots(model.averaging_time(), dt)
    cracks = most_cracks(material.length, n_vertices, min_fragment_length)
    companion = companion_samples = 0
    if measure_C:
        edge = material.length / max(1, n_vertices - 1)
        wave = max(min_fragment_length, 2.0 * edge)  # no wave on the mesh is shorter than two edges
        companion = max(1, steps_of(bending_packet_time(material, wave, material.length), dt))
        companion_samples = companion // companion_every(companion, n_vertices, slots) + 1
    return RunPlan(what, int(n_vertices), cracks, float(dt), float(duration), n_steps,
                   n_steps // sample_every(sample_interval, dt) + 1, True, slots, companion,
                   companion_samples, model.opening_time(material), model.averaging_time(),
                   model.speed(material), material.rayleigh_wave_speed, knobs=knobs)


def options_plan(material, res, options: dict, model, min_fragment_length: float) -> RunPlan:
    """The plan of a cascade at a resolution.Resolution res with run_cascade's options (duration,
    sample_interval and measure_C, with run_cascade's defaults), fracture model and lambda [m]."""
    from .cascade.run import run_cascade
    from ..model.fracture import fracture_model as make_fracture_model
    from ..errors import require_positive

    defaults = run_cascade.__kwdefaults__
    duration = require_positive("duration", options.get("duration", defaults["duration"]), "s")
    require_positive("cascade_window", options.get("cascade_window", defaults["cascade_window"]), "s")
    interval = options.get("sample_interval", defaults["sample_interval"])
    if interval is not None:
        require_positive("sample_interval", interval, "s")
    return cascade_plan(material, res.n_elements + 1, res.dt, duration, interval, make_fracture_model(model),
                        min_fragment_length, options.get("measure_C", defaults["measure_C"]))


def dynamics_plan(n_vertices: int, dt: float, n_steps: int, every: int) -> RunPlan:
    """The plan of plain dynamics (dynamics.simulate): n_steps of dt [s] on n_vertices, a sample every `every` steps."""
    return RunPlan("the run", int(n_vertices), 0, float(dt), n_steps * dt, int(n_steps), int(n_steps) // every + 1,
                   stress_history=False, history_copies=1)


def machine_memory() -> float:
    """Bytes of memory this process may use: the physical memory, or a smaller cgroup limit (inf if unknown)."""
    try:
        total = float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        total = math.inf
    for path in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            text = Path(path).read_text().strip()
        except OSError:
            continue
        if text.isdigit():
            total = min(total, float(text))
    return total


def current_command():
    """The click context of the rodbreak command running in this thread (typer's own click, or
    click where typer uses it), None outside one."""
    import importlib

    for module in ("typer._click.globals", "click.globals"):
        try:
            context = importlib.import_module(module).get_current_context(silent=True)
        except (ImportError, AttributeError):
            continue
        if context is not None and context.command is not None:
            return context
    return None


def option_label(name: str) -> str | None:
    """How the user gives a setting: inside a rodbreak command its flag (None where the command
    has none), inside `sweep` the config key, elsewhere 'name (--flag)'."""
    flags = FLAGS.get(name, ("--" + name.replace("_", "-"),))
    context = current_command()
    if context is None:
        return f"{name} ({flags[0]})"
    if context.info_name == "sweep":
        return name
    given = {flag for param in context.command.params for flag in getattr(param, "opts", ())}
    return next((flag for flag in flags if flag in given), None)


def remedy(*changes: tuple[str, str]) -> str:
    """': raise --dt or shorten --duration' for changes (verb, setting name) the user can make
    (option_label), '' where none."""
    parts = [f"{verb} {label}" for verb, label in ((v, option_label(n)) for v, n in changes) if label]
    return (": " + " or ".join(dict.fromkeys(parts))) if parts else ""


def gib(size: float) -> str:
    """A size [bytes] in GiB, 3 significant digits."""
    return f"{size / 2 ** 30:.3g} GiB"


def check_times(plan: RunPlan) -> None:
    """ParameterError unless the crack's opening time and the incubation time fit in the run's
    duration (and the crack speed is below the Rayleigh wave speed)."""
    if plan.opening_time > plan.duration:
        slowest = plan.crack_speed * plan.opening_time / plan.duration   # 2 r / duration
        if not (math.isfinite(slowest) and slowest <= plan.max_crack_speed):  # even the fastest crack is too slow
            raise ParameterError(
                f"{plan.what}'s duration {format_time(plan.duration)} is shorter than the crack opening "
                f"time 2 r / crack speed = {format_time(plan.opening_time)}, even at the Rayleigh wave speed: "
                "no crack would cut the section" + remedy(("lengthen", "duration")))
        raise ParameterError(
            f"{option_label('crack_speed') or 'the crack speed'} must be in [{slowest:.3g}, "
            f"{plan.max_crack_speed:.4g}] m/s (a crack cuts the section, 2 r / speed, within the "
            f"{format_time(plan.duration)} of {plan.what}, and none outruns the Rayleigh wave speed), got "
            f"{plan.crack_speed:.3g} m/s" + remedy(("lengthen", "duration")))
    if plan.incubation_time > plan.duration:
        raise ParameterError(
            f"{option_label('incubation_time') or 'the incubation time'} must be in [0, "
            f"{format_time(plan.duration)}] (the duration of {plan.what}: the stress is averaged over it "
            f"before a crack starts), got {format_time(plan.incubation_time)}"
            + remedy(("lengthen", "duration")))


def check_memory(plan: RunPlan) -> None:
    """ParameterError if the history passes HISTORY_LIMIT_BYTES or the whole run MEMORY_FRACTION of this machine."""
    knobs = plan.knobs
    if plan.history_peak_bytes > HISTORY_LIMIT_BYTES:
        raise ParameterError(
            f"the history would take {gib(plan.history_peak_bytes)} ({plan.n_samples:.3g} samples of "
            f"{plan.n_vertices} vertices), more than the {gib(HISTORY_LIMIT_BYTES)} limit"
            + remedy(*knobs, ("raise", "sample_interval"), ("shorten", "duration")))
    limit = MEMORY_FRACTION * machine_memory()
    if plan.memory_bytes > limit:
        parts = {"history": (plan.history_peak_bytes, f"history {gib(plan.history_peak_bytes)}",
                             (("raise", "sample_interval"), ("shorten", "duration"))),
                 "window": (plan.window_bytes, f"incubation-time window {gib(plan.window_bytes)}: "
                            f"{plan.window_slots:.3g} slots of {plan.n_vertices} vertices",
                            (("raise", "dt"), ("lower", "incubation_time"))),
                 "companion": (plan.companion_bytes, f"companion run behind C {gib(plan.companion_bytes)}",
                               (("raise", "dt"), ("lower", "n_elements")))}
        largest = max(parts.values(), key=lambda part: part[0])
        raise ParameterError(
            f"{plan.what} would need {gib(plan.memory_bytes)} of memory "
            f"({'; '.join(text for size, text, _ in parts.values() if size)}), more than "
            f"{MEMORY_FRACTION:.0%} of this machine's {gib(limit / MEMORY_FRACTION)}"
            + remedy(*knobs, *largest[2], ("lower", "n_elements"), ("raise", "min_fragment_length")))


def check_work(plan: RunPlan) -> None:
    """ParameterError if the run takes more than MAX_STEPS steps or MAX_WALL_SECONDS of expected wall time."""
    changes = (*plan.knobs, ("raise", "dt"), ("shorten", "duration"), ("lower", "n_elements"),
               ("raise", "min_fragment_length"))
    if plan.n_steps > MAX_STEPS:
        raise ParameterError(
            f"{plan.what} would take {plan.n_steps:.3g} time steps ({format_time(plan.duration)} in steps of "
            f"{format_time(plan.dt)}), more than the limit of {MAX_STEPS:.0e}" + remedy(*changes))
    if plan.wall_seconds > MAX_WALL_SECONDS:
        raise ParameterError(
            f"{plan.what} would take about {plan.wall_seconds / 3600:.3g} h ({plan.n_steps + plan.companion_steps:.3g} "
            f"steps of {plan.n_vertices} vertices at {SECONDS_PER_VERTEX_STEP * 1e9:.0f} ns per vertex and step), "
            f"more than the {MAX_WALL_SECONDS / 3600:.0f} h limit" + remedy(*changes))


def check_plan(plan: RunPlan) -> RunPlan:
    """The plan, if the run fits: else ParameterError (one line naming the settings that make it
    fit) for the fracture model's times, then memory, then steps and wall time."""
    check_times(plan)
    check_memory(plan)
    check_work(plan)
    return plan


__all__ = ["RunPlan", "cascade_plan", "options_plan", "dynamics_plan", "check_plan", "machine_memory", "option_label",
           "companion_every", "MAX_STEPS", "MAX_WALL_SECONDS", "HISTORY_LIMIT_BYTES", "MEMORY_FRACTION",
           "SECONDS_PER_VERTEX_STEP"]
