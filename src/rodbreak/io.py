"""Files: atomic writing, HDF5 trajectories, result tables (CSV / Parquet), VTK PolyData time series.

Every file is written atomically (atomic_path / atomic_write): under a temporary name in the
target's folder, then os.replace onto the target, so a crash half-way never leaves a truncated
file nor clobbers an existing one. SI units in every file; units are named in HDF5 'units'
attributes and in the VTK array names.

The views of a history that files, figures and movies share are in history.py.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import tempfile
import xml.etree.ElementTree as ET
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import IO, Iterator, Sequence

import h5py
import numpy as np
import pandas as pd

from .history import (ENERGY_NAMES, History, final_link_on, history_stress, material_of,  # noqa: F401
                      nearest_samples, open_cracks, pieces_at, result_arc_length, sample_indices)
from .material import Material, ParameterError

FORMAT = "rodbreak-trajectory"
FORMAT_VERSION = 2  # 2: events carry the link their crack became

#: Sampled histories stored as datasets, with their units.
HISTORY_UNITS = {"times": "s", "positions": "m", "twist": "rad", "curvature": "1/m",
                 "twist_density": "rad/m", "stress": "Pa", "energies": "J"}
#: Per-vertex / per-piece arrays stored as datasets, with their units.
STATIC_UNITS = {"arc_length": "m", "link_on": "1 (bool)", "fragment_lengths": "m"}
#: Units of the Material fields stored in /material.
MATERIAL_UNITS = {"length": "m", "radius": "m", "density": "kg/m^3", "youngs_modulus": "Pa",
                  "poisson_ratio": "1", "twist_damping": "1/s", "critical_stress": "Pa",
                  "min_fragment_length": "m", "name": ""}
#: The arrays of a Rod state stored in /final and /initial.
ROD_ARRAYS = ("positions", "velocities", "twist", "twist_rate", "d1", "tangents", "link_on",
              "rest_lengths", "reference_twist", "frozen_vertex", "frozen_link")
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

#: VTK point-data array names (units in the names, as ParaView shows them).
VTK_STRESS, VTK_CURVATURE = "effective_stress_Pa", "curvature_per_m"
VTK_TWIST_DENSITY, VTK_ARC_LENGTH = "twist_density_rad_per_m", "arc_length_m"


# =======================================================================================
# Atomic writing
# =======================================================================================

@contextmanager
def atomic_path(path) -> Iterator[Path]:
    """Yield a temporary path beside path ('.<name>.rodbreak-partial-*.tmp<suffix>': same suffix);
    when the block succeeds, fsync it, os.replace it onto path and fsync the folder (where the OS
    allows: POSIX); delete it otherwise."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.rodbreak-partial-", suffix=".tmp" + target.suffix,
                                    dir=target.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDWR)
        try:
            os.fsync(fd)  # the data on disk before the name points at it
        finally:
            os.close(fd)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    try:  # the rename on disk too; Windows cannot open a folder (nor needs to)
        fd = os.open(target.parent, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextmanager
def atomic_write(path, mode: str = "w", encoding: str | None = "utf-8",
                 newline: str | None = None) -> Iterator[IO]:
    """Yield an open file (mode 'w' text or 'wb' binary) that replaces path atomically, fsynced
    (atomic_path), when the block succeeds."""
    if mode not in ("w", "wb"):
        raise ParameterError(f"mode must be 'w' or 'wb', got {mode!r}")
    with atomic_path(path) as tmp:
        if mode == "wb":
            with open(tmp, "wb") as handle:
                yield handle
        else:
            with open(tmp, "w", encoding=encoding, newline=newline) as handle:
                yield handle


# =======================================================================================
# History views shared by files, figures and movies
# =======================================================================================

def json_ready(value):
    """A copy of nested dicts/lists/tuples with numpy scalars and arrays as Python values and
    non-finite floats as None, so that strict JSON (allow_nan=False) can hold it."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value


def dump_json(value, path, indent: int = 2) -> Path:
    """Write strict JSON (NaN and inf as null) atomically."""
    with atomic_write(path, "w") as fh:
        json.dump(json_ready(value), fh, indent=indent, allow_nan=False)
    return Path(path)


# =======================================================================================
# HDF5 trajectories
# =======================================================================================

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
    """Store the arrays of a Rod state in a group."""
    for name in ROD_ARRAYS:
        _dataset(group, name, getattr(rod, name), "", compression)


def _read_rod(group, material: Material):
    """A Rod rebuilt from a stored state, its stored arrays kept bit for bit."""
    from .rod import Rod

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
    from . import __version__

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
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as h5:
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


def load_trajectory(path) -> Trajectory:
    """Read a file written by save_trajectory; every array comes back bit for bit."""
    from .cascade import FractureEvent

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
        events = [FractureEvent(float(r["time"]), float(r["position"]), float(r["stress"]),
                                float(r["critical_stress"]), int(r["piece"]),
                                float(r["released_energy"]), int(link))
                  for r, link in zip(table, links)]
        return Trajectory(
            kind=attrs["kind"], stress=arrays.pop("stress", None), **arrays,
            energy_names=tuple(str(n) for n in h5["energies"].attrs["columns"]),
            arc_length=h5["arc_length"][()], link_on=h5["link_on"][()],
            fragment_lengths=h5["fragment_lengths"][()], events=events, event_table=table,
            material=material, settings=_read_attrs(h5["settings"]), attrs=attrs,
            final=_read_rod(h5["final"], material),
            initial=_read_rod(h5["initial"], material) if "initial" in h5 else None,
            extra={k: v for k, v in attrs.items() if k not in RESERVED_ATTRS})


# =======================================================================================
# Result tables
# =======================================================================================

TABLE_SUFFIXES = (".csv", ".parquet", ".pq")


def _table_suffix(path) -> str:
    """The table format suffix of path (ParameterError if it is not CSV or Parquet)."""
    suffix = Path(path).suffix.lower()
    if suffix not in TABLE_SUFFIXES:
        raise ParameterError(f"table path must end in one of {TABLE_SUFFIXES}, got {str(path)!r}")
    return suffix


def write_table(df: pd.DataFrame, path) -> Path:
    """Write a DataFrame as CSV or Parquet by the path's suffix (atomically); a non-default index is kept."""
    suffix = _table_suffix(path)
    keep_index = not isinstance(df.index, pd.RangeIndex) or df.index.name is not None
    with atomic_path(path) as tmp:
        if suffix == ".csv":
            df.to_csv(tmp, index=keep_index)
        else:
            df.to_parquet(tmp, index=keep_index)
    return Path(path)


def read_table(path) -> pd.DataFrame:
    """Read a table written by write_table (CSV or Parquet by suffix)."""
    if _table_suffix(path) == ".csv":
        return pd.read_csv(path)
    return pd.read_parquet(path)


# =======================================================================================
# VTK: XML PolyData (.vtp, ASCII) per sample and a ParaView .pvd collection
# =======================================================================================

def _ascii(values) -> str:
    """Numbers as ASCII text that reads back exactly (shortest round-trip repr)."""
    return " ".join(repr(v) for v in np.asarray(values).ravel().tolist())


def _data_array(parent: ET.Element, name: str | None, values: np.ndarray,
                components: int = 1) -> ET.Element:
    """Append an ASCII <DataArray> (Float64 or Int64) to parent."""
    values = np.asarray(values)
    vtk_type = "Int64" if np.issubdtype(values.dtype, np.integer) else "Float64"
    attrib = {"type": vtk_type, "format": "ascii"}
    if name:
        attrib["Name"] = name
    if components > 1:
        attrib["NumberOfComponents"] = str(components)
    node = ET.SubElement(parent, "DataArray", attrib)
    node.text = _ascii(values.astype(np.int64 if vtk_type == "Int64" else np.float64))
    return node


def write_vtp(path, points: np.ndarray, lines: Sequence[np.ndarray], point_data: dict | None = None,
              cell_data: dict | None = None, time: float | None = None) -> Path:
    """Write one VTK XML PolyData file (ASCII): points (N, 3) [m], polylines as vertex-index arrays, point/cell data arrays, optional TimeValue [s]."""
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ParameterError(f"points must have shape (N, 3), got {points.shape}")
    lines = [np.asarray(line, dtype=np.int64) for line in lines]
    root = ET.Element("VTKFile", {"type": "PolyData", "version": "1.0",
                                  "byte_order": "LittleEndian", "header_type": "UInt64"})
    poly = ET.SubElement(root, "PolyData")
    if time is not None:
        field_data = ET.SubElement(poly, "FieldData")
        node = _data_array(field_data, "TimeValue", np.array([float(time)]))
        node.set("NumberOfTuples", "1")
    piece = ET.SubElement(poly, "Piece", {
        "NumberOfPoints": str(points.shape[0]), "NumberOfVerts": "0",
        "NumberOfLines": str(len(lines)), "NumberOfStrips": "0", "NumberOfPolys": "0"})
    point_data = point_data or {}
    pd_node = ET.SubElement(piece, "PointData", {"Scalars": next(iter(point_data))} if point_data else {})
    for name, values in point_data.items():
        values = np.asarray(values)
        if values.shape[0] != points.shape[0]:
            raise ParameterError(f"point data {name!r} must have {points.shape[0]} values, got {values.shape[0]}")
        _data_array(pd_node, name, values, 1 if values.ndim == 1 else values.shape[1])
    cd_node = ET.SubElement(piece, "CellData")
    for name, values in (cell_data or {}).items():
        _data_array(cd_node, name, np.asarray(values))
    _data_array(ET.SubElement(piece, "Points"), "Points", points, 3)
    lines_node = ET.SubElement(piece, "Lines")
    connectivity = np.concatenate(lines) if lines else np.zeros(0, dtype=np.int64)
    offsets = np.cumsum([line.size for line in lines]).astype(np.int64)
    _data_array(lines_node, "connectivity", connectivity)
    _data_array(lines_node, "offsets", offsets)
    ET.indent(root)
    with atomic_write(path, "wb") as handle:
        ET.ElementTree(root).write(handle, encoding="utf-8", xml_declaration=True)
    return Path(path)


def _parse_array(node: ET.Element) -> np.ndarray:
    """The values of an ASCII <DataArray>, shaped (N, components) when it has several components."""
    dtype = np.int64 if node.get("type", "").startswith(("Int", "UInt")) else np.float64
    values = np.array((node.text or "").split(), dtype=dtype)
    components = int(node.get("NumberOfComponents", "1"))
    return values.reshape(-1, components) if components > 1 else values


def read_vtp(path) -> dict:
    """Read an ASCII VTK PolyData file: {'points' (N, 3), 'lines' [index arrays], 'point_data', 'cell_data', 'time'}."""
    root = ET.parse(path).getroot()
    if root.get("type") != "PolyData":
        raise ParameterError(f"path must be a VTK PolyData (.vtp) file, got type {root.get('type')!r}")
    poly = root.find("PolyData")
    time = None
    for node in poly.findall("FieldData/DataArray"):
        if node.get("Name") == "TimeValue":
            time = float(_parse_array(node)[0])
    piece = poly.find("Piece")
    arrays = {node.get("Name"): _parse_array(node) for node in piece.findall("Lines/DataArray")}
    connectivity, offsets = arrays["connectivity"], arrays["offsets"]
    starts = np.concatenate(([0], offsets[:-1]))
    return {"points": _parse_array(piece.find("Points/DataArray")),
            "lines": [connectivity[a:b] for a, b in zip(starts, offsets)],
            "point_data": {n.get("Name"): _parse_array(n) for n in piece.findall("PointData/DataArray")},
            "cell_data": {n.get("Name"): _parse_array(n) for n in piece.findall("CellData/DataArray")},
            "time": time}


def write_pvd(path, entries: Sequence[tuple[float, str]]) -> Path:
    """Write a ParaView collection (.pvd) listing (time [s], file name relative to the .pvd) pairs."""
    root = ET.Element("VTKFile", {"type": "Collection", "version": "0.1", "byte_order": "LittleEndian"})
    collection = ET.SubElement(root, "Collection")
    for time, name in entries:
        ET.SubElement(collection, "DataSet", {"timestep": repr(float(time)), "group": "",
                                              "part": "0", "file": str(name)})
    ET.indent(root)
    with atomic_write(path, "wb") as handle:
        ET.ElementTree(root).write(handle, encoding="utf-8", xml_declaration=True)
    return Path(path)


def read_pvd(path) -> list[tuple[float, Path]]:
    """(time [s], absolute path of the data file) of every data set in a .pvd collection."""
    path = Path(path)
    root = ET.parse(path).getroot()
    return [(float(node.get("timestep")), path.parent / node.get("file"))
            for node in root.iter("DataSet")]


def write_vtk_series(result, path, *, frames=None) -> Path:
    """Write the centre line at the chosen samples (frames: None all, int count, or indices) as .vtp
    files beside the .pvd collection at path (path_00000.vtp, ...); returns the .pvd path.

    Each .vtp has every vertex of the final layout as a point [m], one polyline per piece
    (pieces split where cracks are open at that time), point data effective_stress_Pa,
    curvature_per_m, twist_density_rad_per_m, arc_length_m, cell data piece, and its TimeValue [s].
    """
    path = Path(path)
    if path.suffix.lower() != ".pvd":
        raise ParameterError(f"path must end in .pvd (the ParaView collection), got {str(path)!r}")
    times = np.asarray(result.times, dtype=float)
    stress = history_stress(result)
    arc = result_arc_length(result)
    opened = open_cracks(result)
    entries = []
    for k in sample_indices(times.size, frames):
        pieces = pieces_at(opened[k])
        name = f"{path.stem}_{k:05d}.vtp"
        write_vtp(path.parent / name, result.positions[k],
                  [np.arange(a, b + 1) for a, b in pieces],
                  point_data={VTK_STRESS: stress[k], VTK_CURVATURE: result.curvature[k],
                              VTK_TWIST_DENSITY: result.twist_density[k], VTK_ARC_LENGTH: arc},
                  cell_data={"piece": np.arange(len(pieces))}, time=float(times[k]))
        entries.append((float(times[k]), name))
    return write_pvd(path, entries)

