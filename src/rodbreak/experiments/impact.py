"""Axial impact of a straight rod (Gladden, Handzy, Belmonte and Villermaux, PRL 94, 035503,
2005): the diabatically fast limit beside the paper's protocols, where the rod breaks by dynamic
buckling before it has bent as a whole.

A straight rod with a small random straightness error is struck axially at speed V: it moves at
V onto a held end ('struck', a rod dropped onto a plate) or both its ends are driven towards
each other at V / 2 ('both'). The compression wave carries the stress sqrt(E rho) V
(theory.impact_stress) at the axial wave speed; behind it the rod buckles, fastest at the
wavelength 2 pi sqrt(2 EI / P) (theory.buckling_wavelength, P = A sqrt(E rho) V), and breaks
where the bending stress reaches sigma_c. Gladden et al. measured that wavelength ~ V^(-1/2)
and fragments near a half and a quarter of it. Here the wavelength is measured from the
dynamics, the spectral peak of the lateral deflection when the first crack starts
(measured_buckling_wavelength), and impact_exponent fits it, or any fragment length, as a power
of V over a sweep.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ..model.boundary import Pinned
from ..solvers.cascade import CascadeResult, check_seed, run_cascade, shape_imperfection
from ..solvers.cascade.run import CASCADE_WINDOW
from .registry import PointContext, Protocol, Setting
from ..model.fracture import critical_stress_value, fracture_model
from ..errors import ParameterError, require_nonnegative, require_positive
from ..model.material import Material
from ..rods.base import rod_model
from ..rods.der.resolution import EDGES_PER_WAVELENGTH, MAX_ELEMENTS, ResolutionWarning, parse_elements
from ..solvers.resources import RunPlan, cascade_plan, check_plan
from ..rods.der.rod import Rod
from ..model.theory import buckling_growth_rate, buckling_wavelength, impact_load, impact_stress

if TYPE_CHECKING:  # pandas and scipy.signal are imported where used (the protocol's import stays light)
    import pandas as pd

    from ..studies.analysis import PowerLawFit
    from .protocols import PointSpec

IMPACT_DRIVES = ("struck", "both")
#: the minimum fragment length of an impact [m]: the fragments follow it (README, "Axial impact")
DEFAULT_MIN_FRAGMENT_LENGTH = 2e-3
#: RMS of the initial straightness error [m]: what the buckling grows from
DEFAULT_IMPERFECTION = 1e-6
#: the straightness error holds every sine mode down to this fraction of the buckling wavelength
IMPERFECTION_WAVELENGTH_FRACTION = 0.25
#: the default duration: the wave's round trip plus this many e-foldings of the fastest buckling mode
GROWTH_FOLDS = 12
#: the wavelength is measured only over a compressed stretch of at least this many theoretical wavelengths
COMPRESSED_WAVELENGTHS = 3.0
#: speeds accepted [m/s]: beyond a tenth of the axial wave speed the strain passes 10 %
MAX_SPEED_FRACTION = 0.1


@dataclass(frozen=True)
class Impact:
    """A straight rod struck axially at speed [m/s] (module docstring): drive 'struck' or 'both',
    the minimum fragment length [m], the straightness error's RMS [m] and its seed; duration [s]
    (default: 2 L / c plus GROWTH_FOLDS e-foldings of the fastest buckling mode), n_elements
    ('auto': the cascade's converged mesh for lambda, at least EDGES_PER_WAVELENGTH edges per
    buckling wavelength), dt [s], the stress criterion, the fracture model, critical_stress
    [Pa] (default the material's); options go to run_cascade (strength_disorder, ...). The
    cascade is what breaks within cascade_window [s] after the first crack (default 2 ms): the run
    ends there, unless a duration is given (it then lasts that long, cracks after the window
    reported as late_fractures)."""

    material: Material
    speed: float
    drive: str = "struck"
    min_fragment_length: float = DEFAULT_MIN_FRAGMENT_LENGTH
    imperfection: float = DEFAULT_IMPERFECTION
    seed: int | None = None
    duration: float | None = None
    n_elements: int | str = "auto"
    dt: float | None = None
    criterion: str = "paper"
    fracture_model: str = "dynamic"
    critical_stress: float | None = None
    sample_interval: float | None = None
    cascade_window: float = CASCADE_WINDOW
    rod_model: str = "kirchhoff"

    def run(self, **options) -> CascadeResult:
        """The struck rod's cascade (a CascadeResult with protocol 'impact' and speed V)."""
        mat = self.material
        speed = impact_speed(self.material, self.speed)
        if self.drive not in IMPACT_DRIVES:
            raise ParameterError(f"drive must be one of {', '.join(map(repr, IMPACT_DRIVES))}, got {self.drive!r}")
        lam = require_positive("min_fragment_length", self.min_fragment_length, "m")
        amplitude = require_nonnegative("imperfection", self.imperfection, "m")
        sigma_c = critical_stress_value(self.critical_stress, mat)
        model = fracture_model(self.fracture_model)
        check_plan(self.plan())
        n, dt = impact_resolution(mat, speed, lam, self.n_elements, self.dt, model, self.rod_model)
        load = float(impact_load(mat, speed))
        rod = straight_imperfect_rod(mat, n, amplitude, float(buckling_wavelength(mat, load)),
                                     check_seed(self.seed))
        if self.drive == "struck":
            rod.velocities[:, 0] = -speed
            boundary = (Pinned("start"),)
        else:
            boundary = (Pinned("start", velocity=(0.5 * speed, 0.0, 0.0)),
                        Pinned("end", velocity=(-0.5 * speed, 0.0, 0.0)))
        duration = (default_duration(mat, speed) if self.duration is None
                    else require_positive("duration", self.duration, "s"))
        interval = duration / 200 if self.sample_interval is None else self.sample_interval
        result = run_cascade(rod, boundary, sigma_c, lam, criterion=self.criterion,
                             duration=duration, dt=dt, sample_interval=interval,
                             freeze_fragments=False, fracture_model=model, seed=self.seed,
                             measure_C=False, rod_model=self.rod_model,
                             **{"cascade_window": self.cascade_window, "stop_at_window": self.duration is None,
                                **options})
        return replace(result, settings=replace(result.settings, mode="impact", protocol="impact",
                                                speed=speed, twist=0.0))

    def plan(self) -> RunPlan:
        """What the impact will take (resources.RunPlan; no companion run), from the settings alone."""
        mat, speed = self.material, impact_speed(self.material, self.speed)
        lam = require_positive("min_fragment_length", self.min_fragment_length, "m")
        require_positive("cascade_window", self.cascade_window, "s")
        model = fracture_model(self.fracture_model)
        with warnings.catch_warnings():  # run() warns of a coarse mesh
            warnings.simplefilter("ignore", ResolutionWarning)
            n, dt = impact_resolution(mat, speed, lam, self.n_elements, self.dt, model, self.rod_model)
        duration = (default_duration(mat, speed) if self.duration is None
                    else require_positive("duration", self.duration, "s"))
        interval = duration / 200 if self.sample_interval is None else self.sample_interval
        return cascade_plan(mat, n + 1, dt, duration, interval, model, lam, False, "the impact",
                            (("raise", "speed"),) if self.duration is None else ())

class ImpactProtocol(Protocol):
    """The axial impact as a sweep protocol (Impact): a speed is required; lambda is the point's
    min_fragment_length (default DEFAULT_MIN_FRAGMENT_LENGTH); no twist, shape disorder or frozen
    fragments. Its results: impact_summary's theory and wavelength keys with the cascade's."""

    name = "impact"
    own_min_fragment_length = True
    required = ("speed",)
    settings: ClassVar[dict[str, Setting]] = {
        "speed": Setting("speed", None, "impact speed V, e.g. 30m/s"),
        "drive": Setting("str", Impact.drive, "struck: the rod moves at V onto a held end; both: both ends driven "
                         "towards each other at V/2", metavar="DRIVE"),
        "imperfection": Setting("length", Impact.imperfection, "RMS of the initial straightness error the "
                                "buckling grows from, e.g. 1um"),
    }
    #: the cascade options of a point that Impact takes itself (the others go to its run)
    TIMING = ("seed", "duration", "dt", "cascade_window")
    #: impact_summary's keys a point's results carry besides the cascade's
    SUMMARY_KEYS = ("impact_stress_pa", "buckling_wavelength_m", "measured_buckling_wavelength_m",
                    "mean_fragment_length_m", "median_fragment_length_m")

    @classmethod
    def parse(cls, params: dict, context: PointContext) -> tuple[dict, float, float]:
        """(Impact's speed, drive, imperfection, critical_stress and lambda, lambda [m], sigma_c [Pa])
        from params (taken out of it)."""
        from .protocols import breakable

        material, lam, cascade = context.material, context.min_fragment_length, context.cascade
        if params.get("speed") is None:
            raise ParameterError("protocol 'impact' needs a speed (e.g. speed = '30 m/s' in [grid] or [fixed])")
        speed = impact_speed(material, params.pop("speed"))  # Impact's own range of speeds
        drive = params.pop("drive", cls.settings["drive"].default)
        if drive not in IMPACT_DRIVES:
            raise ParameterError(f"drive must be one of {', '.join(map(repr, IMPACT_DRIVES))}, got {drive!r}")
        if context.twist != 0.0 or cascade.get("shape_disorder", 0.0) or "freeze_fragments" in cascade:
            raise ParameterError("protocol 'impact' takes no twist, shape_disorder or freeze_fragments")
        imperfection = require_nonnegative("imperfection", params.pop("imperfection",
                                                                      cls.settings["imperfection"].default), "m")
        lam = DEFAULT_MIN_FRAGMENT_LENGTH if lam is None else require_positive("min_fragment_length", lam, "m")
        breakable(lam, material)
        sigma_c = params.pop("sigma_c", None)
        sigma = critical_stress_value(sigma_c, material)
        return ({"speed": speed, "drive": drive, "imperfection": imperfection, "critical_stress": sigma_c,
                 "min_fragment_length": lam}, lam, sigma)

    @staticmethod
    def _impact(spec: "PointSpec") -> tuple[Impact, dict]:
        """(the point's Impact, the cascade options its run takes besides)."""
        settings = {k: v for k, v in spec.settings.items() if k != "twist"}
        options = dict(settings.pop("cascade"))
        timing = {k: options.pop(k) for k in ImpactProtocol.TIMING if k in options}
        if "rod_model" in options:
            timing["rod_model"] = options.pop("rod_model")
        return Impact(spec.material, **settings, **timing), options

    @classmethod
    def run(cls, spec: "PointSpec", ladders=None) -> CascadeResult:
        """Impact.run of the point (ladders unused)."""
        impact, options = cls._impact(spec)
        return impact.run(**options)

    @classmethod
    def plan(cls, spec: "PointSpec") -> RunPlan:
        """Impact.plan of the point."""
        return cls._impact(spec)[0].plan()

    @classmethod
    def summary(cls, result: CascadeResult) -> dict:
        """impact_summary's theory and wavelength keys (SUMMARY_KEYS), then the cascade's results."""
        from .protocols import cascade_point_summary

        extra = impact_summary(result)
        return {**{k: extra[k] for k in cls.SUMMARY_KEYS}, **cascade_point_summary(result)}


def impact_speed(material: Material, speed: float) -> float:
    """V [m/s] of an impact, ParameterError unless in (0, MAX_SPEED_FRACTION of the axial wave speed]."""
    speed = require_positive("speed", speed, "m/s")
    top = MAX_SPEED_FRACTION * material.axial_wave_speed
    if speed > top:
        raise ParameterError(f"speed must be in (0, {top:.4g}] m/s ({MAX_SPEED_FRACTION:g} of the "
                             f"axial wave speed, strain {MAX_SPEED_FRACTION:g}), got {speed:g} m/s")
    return speed


def impact_resolution(material: Material, speed: float, min_fragment_length: float,
                      n_elements, dt: float | None, model, rods: "str | None" = None) -> tuple[int, float]:
    """(N, dt [s]) of an impact run in the rod model rods (None: the default): the cascade's converged
    mesh for lambda (RodModel.resolve) refined, where 'auto', to EDGES_PER_WAVELENGTH edges per buckling wavelength at speed [m/s].
    A chosen N below that mesh warns as `run` does (ResolutionWarning): below the wavelength's
    edges with either model, below the cascade's converged mesh too with the dynamic model."""
    resolving = rod_model(rods)
    res = resolving.resolve(material, min_fragment_length, n_elements, dt, model, warn=False)
    wavelength = float(buckling_wavelength(material, impact_load(material, speed)))
    need = int(math.ceil(material.length * EDGES_PER_WAVELENGTH / wavelength))
    need += need % 2
    if parse_elements(n_elements) != "auto":
        converged = min(need if model.name == "paper" else max(res.auto_n_elements, need), MAX_ELEMENTS)
        if res.n_elements < converged:
            warnings.warn(f"n_elements={res.n_elements} under-resolves the impact: converged outcomes need "
                          f">= {converged} (lambda spans {res.edges_per_lambda:.1f} edges and the buckling "
                          f"wavelength {wavelength * res.n_elements / material.length:.1f}); use "
                          "n_elements='auto'", ResolutionWarning, stacklevel=3)
        return res.n_elements, res.dt
    n = min(max(res.n_elements, need), MAX_ELEMENTS)
    if n == res.n_elements:
        return n, res.dt
    return n, (resolving.resolve(material, min_fragment_length, n, None, model, warn=False).dt if dt is None
               else res.dt)


def straight_imperfect_rod(material: Material, n_elements: int, amplitude: float,
                           wavelength: float, seed: int | None) -> Rod:
    """A straight rod along x with a random straightness error of RMS amplitude [m] holding every
    sine mode down to IMPERFECTION_WAVELENGTH_FRACTION of wavelength [m] (the same field on every mesh for one seed)."""
    rod = Rod.straight(material, n_elements)
    if amplitude > 0.0:
        n_modes = int(math.ceil(2.0 * material.length / (IMPERFECTION_WAVELENGTH_FRACTION * wavelength)))
        rng = np.random.default_rng(seed)
        rod.positions += shape_imperfection(rod, amplitude, rng, n_modes)
        rod.update_frames()
    return rod


def default_duration(material: Material, speed: float) -> float:
    """2 L / c (the compression wave's round trip) plus GROWTH_FOLDS e-foldings of the fastest buckling mode [s]."""
    growth = float(buckling_growth_rate(material, impact_load(material, speed)))
    return 2.0 * material.length / material.axial_wave_speed + GROWTH_FOLDS / growth


def measured_buckling_wavelength(result: CascadeResult) -> float | None:
    """The rod's buckling wavelength [m] when its first crack starts (or at the end, unbroken), in
    the lab as a camera sees it (along the compressed rod): the peak of the lateral deflection's
    power spectrum (Hann window, zero-padded, parabolic peak) over the longest stretch compressed
    by more than a quarter of the impact strain V / c (each half of a rod driven at both ends
    carries half of it until the waves meet), among wavelengths of at most half the stretch; None
    where no stretch of COMPRESSED_WAVELENGTHS theoretical wavelengths is compressed or the rod
    has not left the straight line."""
    from scipy.signal import periodogram

    mat = result.initial.material
    times = result.times
    first = result.events[0].time if result.events else times[-1]
    k = max(int(np.searchsorted(times, first, side="right")) - 1, 0)
    s, keep = np.unique(result.arc_length, return_index=True)  # a crack's two vertices share s
    x = result.positions[k][keep]
    strain = np.linalg.norm(np.diff(x, axis=0), axis=1) / np.diff(s) - 1.0
    speed = float(result.settings.speed)
    start, stop = longest_run(strain < -0.25 * speed / mat.axial_wave_speed)
    wavelength = float(buckling_wavelength(mat, impact_load(mat, speed)))
    if s[stop] - s[start] < COMPRESSED_WAVELENGTHS * wavelength:
        return None
    lateral = (x[:, 1:] - result.positions[0][keep][:, 1:])[start:stop + 1]
    if not np.any(lateral):
        return None
    spacing = float(np.mean(np.linalg.norm(np.diff(x[start:stop + 1], axis=0), axis=1)))  # as filmed: compressed
    freq, power = periodogram(lateral, fs=1.0 / spacing, window="hann", nfft=8 * len(lateral),
                              detrend="linear", axis=0)
    power = power.sum(axis=1)
    lowest = max(int(np.searchsorted(freq, 2.0 / (spacing * len(lateral)))), 1)  # two waves in the stretch
    i = int(np.argmax(power[lowest:-1])) + lowest
    lo, mid, hi = np.log(power[i - 1:i + 2] + 1e-300)
    curvature = lo - 2.0 * mid + hi
    shift = 0.5 * (lo - hi) / curvature if curvature < 0 else 0.0
    return float(1.0 / (freq[i] + shift * (freq[1] - freq[0])))


def longest_run(mask: np.ndarray) -> tuple[int, int]:
    """The first and last vertex (i, j) of the longest run of True edges in mask (E,), edges i..j-1; (0, 0) if none."""
    padded = np.concatenate(([False], mask, [False])).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    if edges.size == 0:
        return 0, 0
    starts, stops = edges[0::2], edges[1::2]
    j = int(np.argmax(stops - starts))
    return int(starts[j]), int(stops[j])


def impact_summary(result: CascadeResult) -> dict:
    """The JSON summary of an impact run: speed, the impact stress and buckling wavelength of
    theory, the wavelength measured at the first crack, fragment count and lengths (mean,
    median, smallest), crack times."""
    mat = result.initial.material
    speed = float(result.settings.speed)
    lengths = result.fragment_lengths
    load = float(impact_load(mat, speed))
    return {"speed_m_s": speed, "impact_stress_pa": float(impact_stress(mat, speed)),
            "buckling_wavelength_m": float(buckling_wavelength(mat, load)),
            "measured_buckling_wavelength_m": measured_buckling_wavelength(result),
            "n_fragments": int(result.n_fragments),
            "fragment_lengths_m": [float(x) for x in lengths],
            "mean_fragment_length_m": float(np.mean(lengths)),
            "median_fragment_length_m": float(np.median(lengths)),
            "smallest_fragment_m": float(np.min(lengths)),
            "first_fracture_s": result.events[0].time if result.events else None,
            "last_fracture_s": result.events[-1].time if result.events else None,
            "cascade_window_s": float(result.settings.cascade_window),
            "late_fractures_s": [e.time for e in result.late_fractures],
            "min_fragment_length_m": result.min_fragment_length,
            "n_elements": int(result.settings.n_elements), "dt_s": float(result.settings.dt),
            "rod_model": result.settings.rod_model}


def impact_sweep(material: Material, speeds, samples: int = 3, seed: int = 0, **settings) -> pd.DataFrame:
    """Impact runs at each speed [m/s] (K,) with `samples` seeds each: one row per run
    (impact_summary's keys and `sample`); settings go to Impact. Every speed's run is planned
    (Impact.plan, resources.check_plan) before the first starts."""
    import pandas

    speeds = np.asarray(speeds, dtype=float).ravel()
    for speed in speeds:
        check_plan(Impact(material, float(speed), seed=seed, **settings).plan())
    rows = []
    for speed in speeds:
        for k in range(int(samples)):
            result = Impact(material, float(speed), seed=seed + k, **settings).run()
            rows.append({**impact_summary(result), "sample": k})
    return pandas.DataFrame(rows)


def impact_exponent(table: pd.DataFrame, length: str = "mean_fragment_length_m") -> PowerLawFit:
    """Fit of a length column [m] of impact runs against speed, length = a V^p, on the per-speed
    means of the broken runs where it is defined (weighted by their standard errors where each
    speed has several): p with its standard error, to compare with Gladden et al.'s -1/2. The
    length is a fragment length or measured_buckling_wavelength_m."""
    import pandas

    from ..studies.analysis import fit_power_law

    if length not in table:
        raise ParameterError(f"length must be a column of the table, got {length!r}")
    broken = table[(table["n_fragments"] >= 2) & np.isfinite(pandas.to_numeric(table[length], errors="coerce"))]
    groups = broken.groupby("speed_m_s")[length]
    means, counts = groups.mean(), groups.count()
    if len(means) < 3:
        raise ParameterError(f"an exponent of {length} needs broken runs at >= 3 speeds, got {len(means)}")
    errors = groups.std(ddof=1) / np.sqrt(counts)
    weighted = bool(np.all(counts >= 2) and np.all(errors > 0))
    return fit_power_law(means.index.to_numpy(), means.to_numpy(),
                         errors.to_numpy() if weighted else None)


__all__ = ["Impact", "IMPACT_DRIVES", "impact_resolution", "impact_speed", "impact_summary", "impact_sweep",
           "impact_exponent", "measured_buckling_wavelength", "straight_imperfect_rod",
           "default_duration"]
