"""HDF5 trajectories: a result's history, events, fragments, final (and initial) rod state,
material and settings, units in 'units' attributes; read back bit for bit."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path

from datetime import datetime, timezone
import h5py
import numpy as np

from ...solvers.history import ENERGY_NAMES, History, material_of, result_arc_length
from ...errors import ParameterError
from ...model.material import Material
from ...rods.der.state import STATE

from .files import atomic_hdf5


FORMAT = "rodbreak-trajectory"

FORMAT_VERSION = 3  # 2: events carry the link their crack became; 3: a late_fractures table

#: Sampled histories stored as datasets, with their units.
HISTORY_UNITS = {"times": "s", "positions": "m", "twist": "rad", "curvature": "1/m",
                 "twist_density": "rad/m", "stress": "Pa", "energies": "J"}

#: Per-vertex / per-piece arrays stored as datasets, with their units.
STATIC_UNITS = {"arc_length": "m", "link_on": "1 (bool)", "fragment_lengths": "m"}

#: Units of the Material fields stored in /material.
MATERIAL_UNITS = {"length": "m", "radius": "m", "density": "kg/m^3", "youngs_modulus": "Pa",
                  "poisson_ratio": "1", "twist_damping": "1/s", "critical_stress": "Pa",
                  "min_fragment_length": "m", "name": ""}

#: The arrays of a Rod state stored in /final and /initial (the rod model's stored state fields).
ROD_ARRAYS = STATE.names(stored=True)

#: Compound type of the /events table (SI: s, m, Pa, Pa, index, J).
EVENT_DTYPE = np.dtype([("time", "<f8"), ("position", "<f8"), ("stress", "<f8"),
                        ("critical_stress", "<f8"), ("piece", "<i8"), ("released_energy", "<f8"),
                        ("link", "<i8")])

EVENT_UNITS = ("s", "m", "Pa", "Pa", "1", "J", "1")

#: Cascade-level scalars stored as root attributes when the result has them.
RESULT_SCALARS = ("criterion", "sigma_c", "kappa_c", "min_fragment_length",
                  "frozen_kinetic_energy", "dt", "n_steps")

RESERVED_ATTRS = ("format", "format_version", "rodbreak_version", "kind", "seed", "created",
                  "C", "n_fragments", "released_energy") + RESULT_SCALARS


def _attr_value(value):
    """A Python value as an HDF5 attribute (None -> empty dataspace; dicts/lists of mixed type -> JSON)."""
    if value is None:
        return h5py.Empty("f8")
    if isinstance(value, (bool, int, float, str, np.generic, np.ndarray)):
        return value
    if isinstance(value, (list, tuple)) and all(isinstance(v, (int, float)) for v in value):
        return np.asarray(value)
    return json.dumps(value)


def _python_value(value):
    """An HDF5 attribute as a plain Python value (empty -> None, numpy scalars -> Python scalars)."""
    if isinstance(value, h5py.Empty):
        return None
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value


def _write_attrs(node, values: dict) -> None:
    """Store a dict as attributes of an HDF5 group or dataset."""
    for key, value in values.items():
        node.attrs[str(key)] = _attr_value(value)


def _read_attrs(node) -> dict:
    """Attributes of an HDF5 group or dataset as plain Python values."""
    return {key: _python_value(node.attrs[key]) for key in node.attrs}


def _dataset(group, name: str, data, units: str, compression: str | None) -> h5py.Dataset:
    """Write one array (losslessly compressed if large) with its units attribute."""
    data = np.asarray(data)
    options = {}
    if compression and data.ndim >= 1 and data.size >= 1024:
        options = {"compression": compression, "shuffle": True}
    dset = group.create_dataset(name, data=data, **options)
    dset.attrs["units"] = units
    return dset


def _event_table(events) -> np.ndarray:
    """Fracture events as a structured array (E,) of EVENT_DTYPE."""
    return np.array([(e.time, e.position, e.stress, e.critical_stress, e.piece, e.released_energy,
                      e.link) for e in events], dtype=EVENT_DTYPE)


def _legacy_links(table: np.ndarray, arc_length: np.ndarray, link_on: np.ndarray) -> np.ndarray:
    """Links (E,) of the events of a format-1 file, which stored none: the gap link at the
    event's arc length (within a quarter edge), -1 where there is none."""
    gaps = np.flatnonzero(~np.asarray(link_on, dtype=bool))
    steps = np.diff(arc_length)
    tolerance = 0.25 * float(np.min(steps[steps > 0])) if np.any(steps > 0) else 0.0
    links = np.full(len(table), -1, dtype=np.int64)
    for k, position in enumerate(table["position"]):
        if gaps.size:
            distance = np.abs(arc_length[gaps] - position)
            if distance.min() <= tolerance:
                links[k] = gaps[int(np.argmin(distance))]
    return links


def _write_rod(group, rod, compression: str | None) -> None:
    """Store the arrays of a rod state in a group (its model's stored fields; a model other than the
    default named in the group's attribute rod_model)."""
    for name in rod.model.state.names(stored=True):
        _dataset(group, name, getattr(rod, name), "", compression)
    if rod.model.name != "kirchhoff":
        group.attrs["rod_model"] = rod.model.name


def _read_rod(group, material: Material):
    """A rod rebuilt from a stored state, its stored arrays kept bit for bit."""
    from ...rods.der.rod import Rod

    model_name = group.attrs.get("rod_model", "kirchhoff")
    if isinstance(model_name, bytes):
        model_name = model_name.decode()
    if model_name != "kirchhoff":  # another model's rod: its own fields, its own class
        from ...rods.base import rod_model

        model = rod_model(model_name)
        arrays = {name: group[name][()] for name in model.state.names(stored=True)}
        rod = model.rod_class(material=material, **{k: v.copy() for k, v in arrays.items()})
        rod.update_frames()
        return rod
    arrays = {name: group[name][()] for name in ROD_ARRAYS}
    rod = Rod(material=material, **{k: v.copy() for k, v in arrays.items()})
    rod.update_frames()
    for name in ("d1", "tangents", "reference_twist"):
        getattr(rod, name)[...] = arrays[name]
    return rod


def _result_kind(result) -> str:
    """'cascade' for results with fracture events, else 'dynamics'."""
    return "cascade" if hasattr(result, "events") and hasattr(result, "fragment_lengths") else "dynamics"


def save_trajectory(result, path, *, seed: int | None = None, attrs: dict | None = None,
                    compression: str | None = "gzip") -> Path:
    """Write a DynamicsResult, CascadeResult or loaded Trajectory to HDF5 (atomically); returns the path.

    Datasets: times (S,) [s], positions (S, M, 3) [m], twist (S, M-1) [rad], curvature,
    twist_density (S, M) [1/m, rad/m], stress (S, M) [Pa] (if the result has it), energies
    (S, 6) [J] (attribute 'columns'), arc_length (M,) [m], link_on (M-1,), fragment_lengths
    (P,) [m], events (E,) compound (time s, position m, stress Pa, critical_stress Pa, piece,
    released_energy J); groups final/ (and initial/) with the Rod state, material/ and
    settings/ as attributes. Root attributes: format, rodbreak_version, kind, seed (argument,
    else settings['seed']), criterion, sigma_c, kappa_c, C, ... plus attrs (your own).
    """
    from ... import __version__

    kind = getattr(result, "kind", None) or _result_kind(result)
    settings = dict(getattr(result, "settings", None) or {})
    seed = settings.get("seed") if seed is None else int(seed)
    extra = dict(attrs or {})
    clash = sorted(set(extra) & set(RESERVED_ATTRS))
    if clash:
        raise ParameterError(f"attrs must not use the reserved names {clash}")
    material = material_of(result)
    final = result.final
    fragments = getattr(result, "fragment_lengths", None)
    fragments = final.piece_lengths() if fragments is None else fragments
    events = list(getattr(result, "events", None) or [])
    root = {"format": FORMAT, "format_version": FORMAT_VERSION, "rodbreak_version": __version__,
            "kind": kind, "seed": seed,
            "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "n_fragments": int(len(fragments)),
            "released_energy": float(sum(e.released_energy for e in events))}
    stored = getattr(result, "attrs", None) or {}
    for name in RESULT_SCALARS:
        value = getattr(result, name) if hasattr(result, name) else stored.get(name)
        if value is not None or name in stored:
            root[name] = value.item() if isinstance(value, np.generic) else value
    if kind == "cascade" or hasattr(result, "C"):
        C = getattr(result, "C", None)
        root["C"] = None if C is None else float(C)
    history_bytes = sum(np.asarray(getattr(result, name)).nbytes for name in HISTORY_UNITS
                        if getattr(result, name, None) is not None)
    with atomic_hdf5(path, expected_bytes=history_bytes) as h5:
        _write_attrs(h5, root)
        _write_attrs(h5, extra)
        for name, units in HISTORY_UNITS.items():
            data = getattr(result, name, None)
            if data is not None:
                _dataset(h5, name, data, units, compression)
        h5["energies"].attrs["columns"] = list(getattr(result, "energy_names", ENERGY_NAMES))
        _dataset(h5, "arc_length", result_arc_length(result), STATIC_UNITS["arc_length"], None)
        _dataset(h5, "link_on", final.link_on, STATIC_UNITS["link_on"], None)
        _dataset(h5, "fragment_lengths", fragments, STATIC_UNITS["fragment_lengths"], None)
        table = h5.create_dataset("events", data=_event_table(events))
        table.attrs["units"] = list(EVENT_UNITS)
        late = h5.create_dataset("late_fractures", data=_event_table(getattr(result, "late_fractures", None) or []))
        late.attrs["units"] = list(EVENT_UNITS)  # the cracks after the cascade window, where the run went on
        material_group = h5.create_group("material")
        _write_attrs(material_group, {f.name: getattr(material, f.name)
                                      for f in dataclasses.fields(material)})
        material_group.attrs["units"] = json.dumps(MATERIAL_UNITS)
        _write_attrs(h5.create_group("settings"), settings)
        _write_rod(h5.create_group("final"), final, compression)
        initial = getattr(result, "initial", None)
        if initial is not None:
            _write_rod(h5.create_group("initial"), initial, compression)
    return Path(path)


@dataclass
class Trajectory(History):
    """A trajectory read back from HDF5: its History (the arrays of save_trajectory, same names,
    units and shapes), stress None if not stored; events as FractureEvent list and event_table
    (E,) structured; material; settings and attrs (root attributes) dicts; final (and initial) Rod."""

    kind: str
    stress: np.ndarray | None
    energy_names: tuple
    arc_length: np.ndarray
    link_on: np.ndarray
    fragment_lengths: np.ndarray
    events: list
    event_table: np.ndarray
    material: Material
    settings: dict
    attrs: dict
    final: object
    initial: object | None = None
    extra: dict = field(default_factory=dict)
    late_fractures: list = field(default_factory=list)

    @property
    def version(self) -> str:
        """rodbreak version that wrote the file."""
        return self.attrs["rodbreak_version"]

    @property
    def seed(self) -> int | None:
        """Random seed of the run (None if unseeded)."""
        return self.attrs.get("seed")

    @property
    def n_fragments(self) -> int:
        """Number of pieces at the end."""
        return int(self.fragment_lengths.size)

    @property
    def criterion(self) -> str:
        """Stress criterion name ('paper' if the file has none)."""
        return self.attrs.get("criterion") or "paper"

    @property
    def sigma_c(self) -> float | None:
        """Critical stress [Pa] of the cascade (None for plain dynamics)."""
        return self.attrs.get("sigma_c")

    @property
    def kappa_c(self) -> float | None:
        """Curvature at the first fracture [1/m] (None for plain dynamics)."""
        return self.attrs.get("kappa_c")

    @property
    def C(self) -> float | None:
        """max post-fracture curvature / kappa_c (None if not stored)."""
        return self.attrs.get("C")


def _events_of(table: np.ndarray, links) -> list:
    """FractureEvents of an events table (E,) of EVENT_DTYPE with their links (E,)."""
    from ...solvers.cascade import FractureEvent

    return [FractureEvent(float(r["time"]), float(r["position"]), float(r["stress"]), float(r["critical_stress"]),
                          int(r["piece"]), float(r["released_energy"]), int(link)) for r, link in zip(table, links)]


def load_trajectory(path) -> Trajectory:
    """Read a file written by save_trajectory; every array comes back bit for bit."""
    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"path must be an existing HDF5 trajectory file, got {str(path)!r}")
    with h5py.File(path, "r") as h5:
        attrs = _read_attrs(h5)
        if attrs.get("format") != FORMAT:
            raise ParameterError(f"path must be a {FORMAT} file (format attribute), got {str(path)!r}")
        material_attrs = _read_attrs(h5["material"])
        material_attrs.pop("units", None)
        material = Material(**material_attrs)
        arrays = {name: h5[name][()] for name in HISTORY_UNITS if name in h5}
        table = h5["events"][()]
        links = (table["link"] if "link" in (table.dtype.names or ())
                 else _legacy_links(table, h5["arc_length"][()], h5["link_on"][()]))
        events = _events_of(table, links)
        late_table = h5["late_fractures"][()] if "late_fractures" in h5 else None
        late = [] if late_table is None else _events_of(late_table, late_table["link"])
        return Trajectory(
            kind=attrs["kind"], stress=arrays.pop("stress", None), **arrays,
            energy_names=tuple(str(n) for n in h5["energies"].attrs["columns"]),
            arc_length=h5["arc_length"][()], link_on=h5["link_on"][()],
            fragment_lengths=h5["fragment_lengths"][()], events=events, event_table=table,
            material=material, settings=_read_attrs(h5["settings"]), attrs=attrs,
            final=_read_rod(h5["final"], material),
            initial=_read_rod(h5["initial"], material) if "initial" in h5 else None,
            extra={k: v for k, v in attrs.items() if k not in RESERVED_ATTRS}, late_fractures=late)

