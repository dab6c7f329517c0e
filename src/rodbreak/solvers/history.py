"""The sampled history of a run, one type for every producer and reader (dynamics, cascade,
files, figures, movies), and the views they share: the stress history, which cracks are open
at each sample, the pieces at a sample, which samples to show."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..model.material import Material
from ..rods.der.state import SAMPLES

ENERGY_NAMES = ("kinetic_translational", "kinetic_rotational", "stretch", "bend", "twist",
                "dissipated")
ENERGY_GROUPS = {"kinetic": (0, 1), "elastic": (2, 3, 4), "total": (0, 1, 2, 3, 4)}
#: the arrays of a history and their units (the rod model's samples)
HISTORY_FIELDS = {f.name: f.unit for f in SAMPLES}


def energy_history(energies: np.ndarray, name: str) -> np.ndarray:
    """One column of an (S, 6) energy history [J] by name (ENERGY_NAMES), or the sums 'kinetic',
    'elastic' and 'total' (kinetic + elastic)."""
    if name in ENERGY_GROUPS:
        return energies[:, list(ENERGY_GROUPS[name])].sum(axis=1)
    if name not in ENERGY_NAMES:
        raise ParameterError(f"energy name must be one of {ENERGY_NAMES + tuple(ENERGY_GROUPS)}, got {name!r}")
    return energies[:, ENERGY_NAMES.index(name)]


def format_time(seconds: float) -> str:
    """A time [s] in the unit that reads best: '25 ns', '1 us', '0.13 ms', '1.5 s' (3 significant digits)."""
    value = abs(float(seconds))
    for scale, unit in ((1.0, "s"), (1e-3, "ms"), (1e-6, "us"), (1e-9, "ns")):
        if value >= scale or unit == "ns":
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds:.3g} s"


def history_repr(history, extra: "list[str] | None" = None) -> str:
    """A one-line summary of a History (or subclass): samples, time span, vertices, what the
    subclass carries (pieces, dt, steps, cracks) and the total energy at the first and last sample."""
    times = np.asarray(history.times)
    parts = [f"{times.size} samples" + (f", t = {times[0] * 1e3:.3g} to {times[-1] * 1e3:.3g} ms"
                                        if times.size else "")]
    parts.append(f"{np.shape(history.positions)[1] if np.ndim(history.positions) == 3 else 0} vertices")
    parts += extra or []
    final = getattr(history, "final", None)
    if final is not None and hasattr(final, "link_on"):
        n_pieces = int(np.count_nonzero(~np.asarray(final.link_on))) + 1
        parts.append(f"{n_pieces} piece{'s' if n_pieces != 1 else ''} at the end")
    if getattr(history, "dt", None) is not None:
        parts.append(f"dt = {format_time(history.dt)}")
    if getattr(history, "n_steps", None) is not None:
        parts.append(f"{history.n_steps} steps")
    energies = np.asarray(history.energies)
    if energies.ndim == 2 and energies.shape[0] and energies.shape[1] >= 5:
        total = energy_history(energies, "total") * 1e3
        parts.append(f"energy {total[0]:.3g} -> {total[-1]:.3g} mJ")
    return f"{type(history).__name__}({', '.join(parts)})"


@dataclass
class History:
    """Samples of a run in one vertex layout: times (S,) [s], positions (S, M, 3) [m], twist
    (S, M-1) [rad] (NaN on a crack's gap before it opened), curvature and twist_density (S, M)
    [1/m, rad/m], energies (S, 6) [J] in ENERGY_NAMES order (the last, 'dissipated', is the work
    of the twist damping since the start). Its repr is a one-line summary (history_repr), and so
    is a subclass's unless it defines its own __repr__."""

    times: np.ndarray
    positions: np.ndarray
    twist: np.ndarray
    curvature: np.ndarray
    twist_density: np.ndarray
    energies: np.ndarray

    def __init_subclass__(cls, **kwargs) -> None:
        """Give subclasses the summary repr: set before @dataclass runs, it keeps the generated one out."""
        super().__init_subclass__(**kwargs)
        if "__repr__" not in cls.__dict__:
            cls.__repr__ = History.__repr__

    def __repr__(self) -> str:
        """Samples, time span, vertices and energies, without the arrays (history_repr)."""
        return history_repr(self)

    @property
    def n_samples(self) -> int:
        """S."""
        return int(self.times.shape[0])

    def energy(self, name: str) -> np.ndarray:
        """One energy history (S,) [J] by name (see energy_history)."""
        return energy_history(self.energies, name)

    @property
    def total_energy(self) -> np.ndarray:
        """Kinetic plus elastic energy at each sample (S,) [J]."""
        return self.energy("total")

    def history(self) -> "History":
        """The plain History of this result (its own arrays)."""
        return History(*(getattr(self, name) for name in HISTORY_FIELDS))


def concatenate(histories: "list[History]") -> History:
    """Histories of one vertex layout one after the other."""
    return History(*(np.concatenate([getattr(h, name) for h in histories]) for name in HISTORY_FIELDS))


# --- views shared by files, figures and movies -----------------------------------------------

def material_of(result) -> Material:
    """The Material of a result (CascadeResult, DynamicsResult, Trajectory or Equilibrium)."""
    material = getattr(result, "material", None)
    if isinstance(material, Material):
        return material
    for name in ("final", "rod"):
        rod = getattr(result, name, None)
        if rod is not None:
            return rod.material
    raise ParameterError("result must carry a material (a .material, .final or .rod), got "
                         f"{type(result).__name__}")


def history_stress(result) -> np.ndarray:
    """Effective stress history (S, M) [Pa]: the result's own, else Eq. 2 from curvature and twist density."""
    stress = getattr(result, "stress", None)
    if stress is not None:
        return np.asarray(stress)
    from ..model.fracture import stress_profile

    criterion = getattr(result, "criterion", None) or "paper"
    return stress_profile(result.curvature, result.twist_density, material_of(result), criterion)


def final_link_on(result) -> np.ndarray:
    """link_on (M-1,) of the final vertex layout (False at cracks)."""
    final = getattr(result, "final", None)
    if final is not None:
        return np.asarray(final.link_on, dtype=bool)
    return np.asarray(result.link_on, dtype=bool)


def result_arc_length(result) -> np.ndarray:
    """Rest arc length of every final vertex (M,) [m] (both copies of a cracked vertex share it)."""
    arc = getattr(result, "arc_length", None)
    if arc is not None:
        return np.asarray(arc, dtype=float)
    return result.final.arc_length


def crack_links(result) -> np.ndarray:
    """Indices (K,) of the gap links of the final layout, in order along the rod."""
    return np.flatnonzero(~final_link_on(result))


def crack_open_times(result) -> np.ndarray:
    """Time each crack of the final layout opened (K,) [s], from the fracture event that made it
    (FractureEvent.link); -inf where no event made it (a crack older than the history)."""
    links = crack_links(result)
    opened = np.full(links.size, -np.inf)
    made = {int(e.link): float(e.time) for e in (getattr(result, "events", None) or []) if e.link >= 0}
    for k, j in enumerate(links):
        opened[k] = made.get(int(j), -np.inf)
    return opened


def open_cracks(result) -> np.ndarray:
    """(S, M-1) bool: True where link j is a crack already open at sample k (its event time <= times[k])."""
    times = np.asarray(result.times, dtype=float)
    links = crack_links(result)
    out = np.zeros((times.size, final_link_on(result).size), dtype=bool)
    out[:, links] = crack_open_times(result)[None, :] <= times[:, None]
    return out


def pieces_at(open_row: np.ndarray) -> list[tuple[int, int]]:
    """(first vertex, last vertex) of each piece when the links flagged in open_row (M-1,) are open cracks."""
    cuts = np.flatnonzero(np.asarray(open_row, dtype=bool))
    firsts = np.concatenate(([0], cuts + 1))
    lasts = np.concatenate((cuts, [open_row.size]))
    return [(int(a), int(b)) for a, b in zip(firsts, lasts)]


def sample_indices(n_samples: int, frames=None) -> np.ndarray:
    """Sample indices to use: all (None), a count spread evenly over the history (int), or given indices (sequence)."""
    if frames is None:
        return np.arange(n_samples)
    if np.isscalar(frames):
        if int(frames) != frames or not (1 <= frames <= n_samples):
            raise ParameterError(f"frames must be an integer in 1..{n_samples} (the number of samples), got {frames!r}")
        return np.unique(np.round(np.linspace(0, n_samples - 1, int(frames))).astype(int))
    index = np.asarray(frames)
    if index.ndim != 1 or index.size == 0 or not np.issubdtype(index.dtype, np.integer) \
            or np.any(index < 0) or np.any(index >= n_samples):
        raise ParameterError(f"frames must be sample indices in 0..{n_samples - 1}, got {frames!r}")
    return index.astype(int)


def nearest_samples(times: np.ndarray, wanted) -> np.ndarray:
    """Index of the sample nearest to each wanted time [s] (T,)."""
    times = np.asarray(times, dtype=float)
    wanted = np.atleast_1d(np.asarray(wanted, dtype=float))
    if not np.all(np.isfinite(wanted)):
        raise ParameterError(f"times must be finite seconds, got {wanted.tolist()}")
    return np.abs(times[None, :] - wanted[:, None]).argmin(axis=1)



