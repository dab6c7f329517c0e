"""What a cascade returns: the fracture events, the settings it ran under (typed), and the
CascadeResult with its history."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields

import numpy as np

from ...experiments.registry import CASCADE_WINDOW
from ..history import History, format_time
from ...rods.der.rod import Rod


#: settings every cascade summary reports: its resolution and fracture model
RESOLUTION_KEYS = ("rod_model", "n_elements", "dt_s", "edges_per_lambda", "fracture_model", "crack_speed_m_s",
                   "opening_time_s", "incubation_time_s")



@dataclass(frozen=True)
class FractureEvent:
    """One fracture: time [s] it started, arc-length position [m], the stress the criterion
    compared (averaged over the incubation time in the dynamic model) and the critical stress
    there [Pa], the piece that broke (index along the rod at that time) and the elastic energy
    the crack released [J] (paper model: the bending and twist energy of the broken joint;
    dynamic model: the work released while the crack opened; never negative), and the link the
    crack became in the final vertex layout (the gap link; -1 while it is not cut)."""

    time: float
    position: float
    stress: float
    critical_stress: float
    piece: int
    released_energy: float
    link: int = -1

    def as_dict(self) -> dict:
        """JSON-ready fields with units in the names."""
        return {"time_s": self.time, "position_m": self.position, "stress_pa": self.stress,
                "critical_stress_pa": self.critical_stress, "piece": self.piece,
                "released_energy_j": self.released_energy, "link": self.link}


@dataclass(frozen=True)
class CascadeSettings(Mapping):
    """How a cascade was run and how its rod was loaded, as typed fields set when the result is
    made (SI units; None where it does not apply). It reads like a dict too (settings["dt_s"],
    dict(settings)), for files and tables; dt_s is another name for dt."""

    dt: float
    duration: float
    freeze_fragments: bool
    strength_disorder: float
    seed: int | None
    n_elements: int
    edges_per_lambda: float
    fracture_model: str
    crack_speed_m_s: float | None
    opening_time_s: float
    incubation_time_s: float
    mode: str = "cascade"                  # replay, predict, quench, or cascade (from a given rod)
    protocol: str | None = None            # twist, quench (the sweep protocol)
    end_distance: float | None = None      # at the first fracture [m]
    twist: float | None = None             # [rad]
    shape_disorder: float = 0.0            # [m]
    shape_relaxation: float = 0.0          # [m]
    converged_n_elements: int | None = None  # what resolution.resolve would choose
    speed: float | None = None             # quench: relative end speed [m/s]
    quasi_static_end_distance: float | None = None  # quench [m]
    switch_end_distance: float | None = None        # quench: where the dynamics took over [m]
    kinetic_to_elastic: float | None = None         # quench: energy ratio at the switch
    weibull_modulus: float | None = None   # Weibull joint strengths (strength.py), else None
    cascade_window: float = CASCADE_WINDOW  # the cascade: what breaks this long after the first crack [s]
    stop_at_window: bool = False           # the run ended at the window's end (else it lasted duration)
    rod_model: str = "kirchhoff"           # the rod model the cascade ran in (rods.rod_model)
    stop_reason: str | None = None         # why it ended (run.STOP_REASONS): no admissible joint left, ...
    stop_time: float | None = None         # when it ended [s]

    def __getitem__(self, key: str):
        """The field `key` (dt_s: dt)."""
        if key == "dt_s":
            return self.dt
        if key not in _SETTINGS_FIELDS:
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self):
        """Field names, then dt_s."""
        return iter(_SETTINGS_FIELDS + ("dt_s",))

    def __len__(self) -> int:
        """Number of keys."""
        return len(_SETTINGS_FIELDS) + 1


_SETTINGS_FIELDS = tuple(f.name for f in fields(CascadeSettings))


@dataclass
class CascadeResult(History):
    """A cascade: its History in the final vertex layout (history.History), the effective
    stress history (S, M) [Pa], fracture events, fragments, arc_length (M,) [m] of the final
    vertices. kappa_c [1/m] and sigma_c [Pa] are the curvature and critical stress of the first
    fracture; C = max curvature after it / kappa_c (paper, text before Eq. 7) and C_peak come
    from a companion run without further cracks (binary_fracture_ratio), made where run_cascade
    was asked to measure them (None otherwise, and without a fracture). events and
    fragment_lengths are the cascade's: the cracks within the cascade window after the first
    (settings.cascade_window) and the pieces they cut; late_fractures are the cracks after it,
    where the run went on (they are in the history and the final rod, not in the fragments).
    """

    events: list[FractureEvent]
    fragment_lengths: np.ndarray
    stress: np.ndarray
    arc_length: np.ndarray
    kappa_c: float
    sigma_c: float
    min_fragment_length: float
    initial: Rod
    final: Rod
    frozen_kinetic_energy: float = 0.0
    criterion: str = "paper"
    settings: CascadeSettings | None = None
    C: float | None = None
    C_peak: float | None = None
    late_fractures: list[FractureEvent] = field(default_factory=list)

    def __repr__(self) -> str:
        """Fragments, crack times, sigma_c, kappa_c, loading, resolution and C in one line, without arrays."""
        lengths = [f"{x:.3f}" for x in self.fragment_lengths]
        if len(lengths) > 6:
            lengths = lengths[:3] + ["..."] + lengths[-2:]
        parts = [f"{self.n_fragments} fragment{'s' if self.n_fragments != 1 else ''} "
                 f"[{', '.join(lengths)}] m"]
        times = sorted(e.time * 1e3 for e in self.events)
        if len(times) > 4:
            parts.append(f"{len(times)} cracks from {times[0]:.3f} to {times[-1]:.3f} ms")
        elif times:
            parts.append(f"{len(times)} crack{'s' if len(times) != 1 else ''} at "
                         f"{' / '.join(f'{t:.3f}' for t in times)} ms")
        else:
            parts.append("no crack")
        if self.late_fractures:
            parts.append(f"{len(self.late_fractures)} late (after the cascade window)")
        parts.append(f"sigma_c = {self.sigma_c / 1e6:.3g} MPa" if self.sigma_c is not None else "no sigma_c")
        if self.kappa_c is not None and np.isfinite(self.kappa_c):
            parts.append(f"kappa_c = {self.kappa_c:.3g} 1/m")
        settings = self.settings or {}
        if settings.get("twist"):
            parts.append(f"Tw = {np.degrees(settings['twist']):.0f} deg")
        if settings.get("speed") is not None:
            parts.append(f"quench v = {settings['speed'] * 1e3:.3g} mm/s")
        n_elements = settings.get("n_elements") or self.final.n_elements
        parts.append(f"{n_elements} elements")
        if settings.get("dt") is not None:
            parts.append(f"dt = {format_time(settings['dt'])}")
        if len(self.times):
            parts.append(f"{len(self.times)} samples to {self.times[-1] * 1e3:.3g} ms")
        if self.C is not None:
            parts.append(f"C = {self.C:.3g}")
        return f"CascadeResult({', '.join(parts)})"

    @property
    def n_fragments(self) -> int:
        """Number of pieces at the end."""
        return int(self.fragment_lengths.size)

    @property
    def released_energy(self) -> float:
        """Elastic energy released by all cracks [J]."""
        return float(sum(e.released_energy for e in self.events))

    def summary(self) -> dict:
        """JSON-ready summary: mode, n_fragments, fragment_lengths_m, events, late_fractures,
        cascade_window_s, kappa_c_per_m, sigma_c_pa, C."""
        return {"mode": self.settings.get("mode"), "n_fragments": self.n_fragments,
                "fragment_lengths_m": [float(x) for x in self.fragment_lengths],
                "events": [e.as_dict() for e in self.events],
                "late_fractures": [e.as_dict() for e in self.late_fractures],
                "cascade_window_s": self.settings.get("cascade_window"),
                "kappa_c_per_m": self.kappa_c, "sigma_c_pa": self.sigma_c,
                "C": self.C, "C_peak": self.C_peak, "min_fragment_length_m": self.min_fragment_length,
                "end_distance_m": self.settings.get("end_distance"),
                "twist_rad": self.settings.get("twist"), "criterion": self.criterion,
                "shape_disorder_m": self.settings.get("shape_disorder"),
                "shape_relaxation_m": self.settings.get("shape_relaxation"),
                "strength_disorder": self.settings.get("strength_disorder"),
                "weibull_modulus": self.settings.get("weibull_modulus"),
                "stop_reason": self.settings.get("stop_reason"), "stop_time_s": self.settings.get("stop_time"),
                **{k: self.settings.get(k) for k in RESOLUTION_KEYS}}

