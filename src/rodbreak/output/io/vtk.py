"""VTK files of the rod pieces for ParaView, point data with units in the array names.

Two layouts, chosen by the suffix of the path given to write_vtk_series:

- ``.vtkhdf``: one VTKHDF file (HDF5, written with h5py; VTKHDF 2.0 PolyData with the whole time
  series in its ``Steps`` group), which ParaView >= 5.12 and VTK's vtkHDFReader open as one
  time series; one file however many samples, binary and gzip-compressed;
- ``.pvd``: one binary (zlib, base64) VTK XML PolyData file (.vtp) per sample beside a ParaView
  collection (.pvd) that lists them with their times, for readers without VTKHDF.

Every sample holds every vertex of the final layout as a point [m], one polyline per piece
(pieces split where cracks are open at that time) and the point data effective_stress_Pa,
curvature_per_m, twist_density_rad_per_m, arc_length_m and piece (the polyline a vertex belongs
to), and the cell data piece (0, 1, ... along the rod). In the VTKHDF file each dataset also
carries its SI unit in an HDF5 attribute 'units'.
"""

from __future__ import annotations

import base64
import zlib
from functools import partial
from pathlib import Path
from typing import Sequence

import xml.etree.ElementTree as ET
import numpy as np

from ...solvers.history import history_stress, open_cracks, pieces_at, result_arc_length, sample_indices
from ...errors import ParameterError
from ...rods.der.state import SAMPLES

from .files import atomic_hdf5, atomic_write


#: the sampled fields written as point data: sample name -> VTK name (the rod model's samples)
VTK_SAMPLES = {f.name: f.vtk for f in SAMPLES if f.vtk}
#: VTK point-data array names (units in the names, as ParaView shows them).
VTK_STRESS, VTK_ARC_LENGTH = "effective_stress_Pa", "arc_length_m"
VTK_CURVATURE, VTK_TWIST_DENSITY = VTK_SAMPLES["curvature"], VTK_SAMPLES["twist_density"]

#: point- and cell-data name of the piece index (0, 1, ... along the rod)
VTK_PIECE = "piece"

#: the SI unit of each array, stored as the 'units' attribute of its VTKHDF dataset
VTK_UNITS = {VTK_STRESS: "Pa", **{f.vtk: f.unit for f in SAMPLES if f.vtk}, VTK_ARC_LENGTH: "m",
             VTK_PIECE: "", "Points": "m"}

#: the VTKHDF version written: 2.0 is the first with temporal PolyData (VTK 9.3, ParaView 5.12)
VTKHDF_VERSION = (2, 0)

#: VTKHDF cell topologies of PolyData, in the order of Steps/CellOffsets' columns
POLY_TOPOLOGIES = ("Vertices", "Lines", "Polygons", "Strips")

VTK_SUFFIXES = (".vtkhdf", ".pvd")

#: uncompressed size [bytes] of the zlib blocks of a .vtp's arrays (VTK's own default)
ZLIB_BLOCK = 32768

#: VTK XML DataArray types and their little-endian numpy types
VTK_TYPES = {f"{kind}{bits}": f"<{code}{bits // 8}" for kind, code in (("Int", "i"), ("UInt", "u"))
             for bits in (8, 16, 32, 64)} | {"Float32": "<f4", "Float64": "<f8"}


# --- XML PolyData (.vtp) and collections (.pvd) ------------------------------------------------

def _binary(values: np.ndarray) -> str:
    """Little-endian bytes of values in VTK's zlib-compressed inline 'binary' encoding: the base64 of a
    UInt64 header (blocks, block size, size of the last partial block, compressed size of each block),
    then the base64 of the compressed blocks."""
    data = np.ascontiguousarray(values).tobytes()
    blocks = [zlib.compress(data[i:i + ZLIB_BLOCK]) for i in range(0, len(data), ZLIB_BLOCK)]
    header = np.array([len(blocks), ZLIB_BLOCK, len(data) % ZLIB_BLOCK, *map(len, blocks)], dtype="<u8")
    return (base64.b64encode(header.tobytes()) + base64.b64encode(b"".join(blocks))).decode("ascii")


def _unbinary(text: str, header: np.dtype, compressed: bool) -> bytes:
    """The bytes of an inline 'binary' DataArray's text (_binary's encoding, or uncompressed: the
    base64 of a byte count and the data)."""
    text = "".join(text.split())
    if not compressed:
        raw = base64.b64decode(text)
        size = int(np.frombuffer(raw[:header.itemsize], dtype=header)[0])
        return raw[header.itemsize:header.itemsize + size]

    def chars(n_bytes: int) -> int:
        return 4 * -(-n_bytes // 3)

    n_blocks = int(np.frombuffer(base64.b64decode(text[:chars(3 * header.itemsize)]), dtype=header)[0])
    head = chars((3 + n_blocks) * header.itemsize)
    sizes = np.frombuffer(base64.b64decode(text[:head]), dtype=header)[3:].astype(np.int64)
    data = base64.b64decode(text[head:])
    starts = np.concatenate(([0], np.cumsum(sizes)))
    return b"".join(zlib.decompress(data[a:b]) for a, b in zip(starts[:-1], starts[1:]))


def _data_array(parent: ET.Element, name: str | None, values: np.ndarray,
                components: int = 1) -> ET.Element:
    """Append a binary <DataArray> (Float64 or Int64, little-endian) to parent."""
    values = np.asarray(values)
    integer = np.issubdtype(values.dtype, np.integer) or values.dtype == bool
    attrib = {"type": "Int64" if integer else "Float64", "format": "binary"}
    if name:
        attrib["Name"] = name
    if components > 1:
        attrib["NumberOfComponents"] = str(components)
    node = ET.SubElement(parent, "DataArray", attrib)
    node.text = _binary(values.astype("<i8" if integer else "<f8"))
    return node


def write_vtp(path, points: np.ndarray, lines: Sequence[np.ndarray], point_data: dict | None = None,
              cell_data: dict | None = None, time: float | None = None) -> Path:
    """Write one VTK XML PolyData file (binary, zlib-compressed): points (N, 3) [m], polylines as vertex-index arrays, point/cell data arrays, optional TimeValue [s]."""
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ParameterError(f"points must have shape (N, 3), got {points.shape}")
    lines = [np.asarray(line, dtype=np.int64) for line in lines]
    root = ET.Element("VTKFile", {"type": "PolyData", "version": "1.0", "byte_order": "LittleEndian",
                                  "header_type": "UInt64", "compressor": "vtkZLibDataCompressor"})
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


def _parse_array(node: ET.Element, header: np.dtype, compressed: bool) -> np.ndarray:
    """The values of an ASCII or inline binary <DataArray>, shaped (N, components) when it has several components."""
    kind = node.get("type", "Float64")
    if kind not in VTK_TYPES:
        raise ParameterError(f"DataArray type must be one of {', '.join(VTK_TYPES)}, got {kind!r}")
    dtype = np.dtype(VTK_TYPES[kind])
    if node.get("format") == "binary":
        values = np.frombuffer(_unbinary(node.text or "", header, compressed), dtype=dtype)
    elif node.get("format", "ascii") == "ascii":
        values = np.array((node.text or "").split(), dtype=dtype)
    else:
        raise ParameterError(f"DataArray format must be 'ascii' or 'binary', got {node.get('format')!r}")
    values = values.astype(np.int64 if dtype.kind in "iu" else np.float64)
    components = int(node.get("NumberOfComponents", "1"))
    return values.reshape(-1, components) if components > 1 else values


def read_vtp(path) -> dict:
    """Read a VTK XML PolyData file (ASCII or inline binary, zlib-compressed or not): {'points' (N, 3),
    'lines' [index arrays], 'point_data', 'cell_data', 'time'}."""
    root = ET.parse(path).getroot()
    if root.get("type") != "PolyData":
        raise ParameterError(f"path must be a VTK PolyData (.vtp) file, got type {root.get('type')!r}")
    header = np.dtype("<u8" if root.get("header_type") == "UInt64" else "<u4")
    compressor = root.get("compressor")
    if compressor not in (None, "vtkZLibDataCompressor"):
        raise ParameterError(f"compressor must be vtkZLibDataCompressor or none, got {compressor!r}")
    parse = partial(_parse_array, header=header, compressed=compressor is not None)
    poly = root.find("PolyData")
    time = None
    for node in poly.findall("FieldData/DataArray"):
        if node.get("Name") == "TimeValue":
            time = float(parse(node)[0])
    piece = poly.find("Piece")
    arrays = {node.get("Name"): parse(node) for node in piece.findall("Lines/DataArray")}
    connectivity, offsets = arrays["connectivity"], arrays["offsets"]
    starts = np.concatenate(([0], offsets[:-1]))
    return {"points": parse(piece.find("Points/DataArray")),
            "lines": [connectivity[a:b] for a, b in zip(starts, offsets)],
            "point_data": {n.get("Name"): parse(n) for n in piece.findall("PointData/DataArray")},
            "cell_data": {n.get("Name"): parse(n) for n in piece.findall("CellData/DataArray")},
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


# --- VTKHDF (.vtkhdf) ------------------------------------------------------------------------

def _vtkhdf_dataset(group, name: str, data, units: str | None = None):
    """One dataset of a VTKHDF file, gzip-compressed (with shuffle) when large, with a 'units' attribute if given."""
    data = np.ascontiguousarray(data)
    options = {"compression": "gzip", "shuffle": True} if data.size >= 1024 else {}
    dataset = group.create_dataset(name, data=data, **options)
    if units is not None:
        dataset.attrs["units"] = units
    return dataset


def _step_lines(lines: Sequence[Sequence[np.ndarray]]) -> dict:
    """Flattened polylines of S steps (lines[k]: index arrays of step k): per step cell and id
    counts (S,), the per-step Offsets (sum of cells + 1 per step) and Connectivity, and the step
    offsets into cells and ids (S,)."""
    cells = np.array([len(step) for step in lines], dtype=np.int64)
    offsets, connectivity = [], []
    for step in lines:
        sizes = np.array([len(line) for line in step], dtype=np.int64)
        offsets.append(np.concatenate(([0], np.cumsum(sizes))))
        connectivity.extend(np.asarray(line, dtype=np.int64) for line in step)
    ids = np.array([o[-1] for o in offsets], dtype=np.int64)
    return {"cells": cells, "ids": ids, "offsets": np.concatenate(offsets),
            "connectivity": np.concatenate(connectivity) if connectivity else np.zeros(0, dtype=np.int64),
            "cell_start": np.concatenate(([0], np.cumsum(cells)[:-1])),
            "id_start": np.concatenate(([0], np.cumsum(ids)[:-1]))}


def write_vtkhdf(path, times: np.ndarray, points: np.ndarray, lines: Sequence[Sequence[np.ndarray]],
                 point_data: dict | None = None, cell_data: dict | None = None) -> Path:
    """Write a temporal VTKHDF PolyData file (atomically): times (S,) [s], points (S, N, 3) [m],
    lines[k] the polylines of step k as vertex-index arrays; point_data name -> (S, N) per step
    or (N,) the same at every step (stored once); cell_data name -> a (cells of step k,) array per step."""
    import h5py

    times = np.asarray(times, dtype=float)
    points = np.asarray(points, dtype=float)
    n_steps = times.size
    if times.ndim != 1 or n_steps < 1 or np.any(np.diff(times) < 0):
        raise ParameterError(f"times must be a non-empty increasing (S,) array, got shape {times.shape}")
    if points.shape[:1] != (n_steps,) or points.ndim != 3 or points.shape[2] != 3:
        raise ParameterError(f"points must have shape ({n_steps}, N, 3), got {points.shape}")
    if len(lines) != n_steps:
        raise ParameterError(f"lines must hold the polylines of {n_steps} steps, got {len(lines)}")
    n_points = points.shape[1]
    flat = _step_lines(lines)
    steps = np.arange(n_steps, dtype=np.int64)
    data_bytes = points.nbytes + sum(np.asarray(v).nbytes for v in (point_data or {}).values()) + \
        sum(np.asarray(v).nbytes for per_step in (cell_data or {}).values() for v in per_step) + \
        sum(np.asarray(v).nbytes for v in flat.values())
    with atomic_hdf5(path, expected_bytes=data_bytes) as h5:
        root = h5.create_group("VTKHDF")
        root.attrs["Version"] = np.array(VTKHDF_VERSION, dtype=np.int64)
        root.attrs.create("Type", np.bytes_("PolyData"), dtype=h5py.string_dtype("ascii", len("PolyData")))
        _vtkhdf_dataset(root, "NumberOfPoints", np.full(n_steps, n_points, dtype=np.int64))
        _vtkhdf_dataset(root, "Points", points.reshape(-1, 3), VTK_UNITS["Points"])
        for topology in POLY_TOPOLOGIES:
            group = root.create_group(topology)
            if topology == "Lines":
                counts, ids, offsets, connectivity = (flat["cells"], flat["ids"], flat["offsets"],
                                                      flat["connectivity"])
            else:  # no cells: one offset (0) per step
                counts = ids = offsets = np.zeros(n_steps, dtype=np.int64)
                connectivity = np.zeros(0, dtype=np.int64)
            _vtkhdf_dataset(group, "NumberOfCells", counts)
            _vtkhdf_dataset(group, "NumberOfConnectivityIds", ids)
            _vtkhdf_dataset(group, "Offsets", offsets)
            _vtkhdf_dataset(group, "Connectivity", connectivity)
        step_group = root.create_group("Steps")
        step_group.attrs["NSteps"] = np.int64(n_steps)
        _vtkhdf_dataset(step_group, "Values", times)
        _vtkhdf_dataset(step_group, "PartOffsets", steps)
        _vtkhdf_dataset(step_group, "NumberOfParts", np.ones(n_steps, dtype=np.int64))
        _vtkhdf_dataset(step_group, "PointOffsets", steps * n_points)
        cell_offsets = np.zeros((n_steps, len(POLY_TOPOLOGIES)), dtype=np.int64)
        id_offsets = np.zeros_like(cell_offsets)
        cell_offsets[:, 1], id_offsets[:, 1] = flat["cell_start"], flat["id_start"]
        _vtkhdf_dataset(step_group, "CellOffsets", cell_offsets)
        _vtkhdf_dataset(step_group, "ConnectivityIdOffsets", id_offsets)
        pd_group, pd_offsets = root.create_group("PointData"), step_group.create_group("PointDataOffsets")
        for name, values in (point_data or {}).items():
            values = np.asarray(values)
            static = values.shape == (n_points,)
            if not static and values.shape != (n_steps, n_points):
                raise ParameterError(f"point data {name!r} must have shape ({n_points},) or "
                                     f"({n_steps}, {n_points}), got {values.shape}")
            _vtkhdf_dataset(pd_group, name, values.reshape(-1), VTK_UNITS.get(name))
            _vtkhdf_dataset(pd_offsets, name, np.zeros(n_steps, dtype=np.int64) if static else steps * n_points)
        cd_group, cd_offsets = root.create_group("CellData"), step_group.create_group("CellDataOffsets")
        for name, per_step in (cell_data or {}).items():
            per_step = [np.asarray(v) for v in per_step]
            if [v.size for v in per_step] != flat["cells"].tolist():
                raise ParameterError(f"cell data {name!r} must have one value per polyline of each step")
            _vtkhdf_dataset(cd_group, name, np.concatenate(per_step), VTK_UNITS.get(name))
            _vtkhdf_dataset(cd_offsets, name, flat["cell_start"])
        root.create_group("FieldData")
    return Path(path)


def read_vtkhdf_times(path) -> np.ndarray:
    """Time values (S,) [s] of the steps of a temporal VTKHDF file."""
    import h5py

    with h5py.File(path, "r") as h5:
        return np.asarray(h5["VTKHDF/Steps/Values"][...], dtype=float)


def read_vtkhdf(path, step: int = 0) -> dict:
    """One step of a temporal VTKHDF PolyData file with polylines (as write_vtkhdf writes it):
    {'points' (N, 3), 'lines' [index arrays], 'point_data', 'cell_data', 'time'}, like read_vtp."""
    import h5py

    with h5py.File(path, "r") as h5:
        root = h5["VTKHDF"]
        if root.attrs.get("Type", b"") not in (b"PolyData", "PolyData"):
            raise ParameterError(f"path must be a VTKHDF PolyData file, got type {root.attrs.get('Type')!r}")
        steps = root["Steps"]
        n_steps = int(steps.attrs["NSteps"])
        if not 0 <= step < n_steps:
            raise ParameterError(f"step must be in [0, {n_steps}), got {step!r}")
        part = int(steps["PartOffsets"][step])
        p0, n_points = int(steps["PointOffsets"][step]), int(root["NumberOfPoints"][part])
        c0, k0 = int(steps["CellOffsets"][step, 1]), int(steps["ConnectivityIdOffsets"][step, 1])
        lines_group = root["Lines"]
        n_cells, n_ids = int(lines_group["NumberOfCells"][part]), int(lines_group["NumberOfConnectivityIds"][part])
        offsets = lines_group["Offsets"][c0 + part:c0 + part + n_cells + 1]
        connectivity = lines_group["Connectivity"][k0:k0 + n_ids]
        point_data = {name: data[int(steps["PointDataOffsets"][name][step]):][:n_points]
                      for name, data in root["PointData"].items()}
        cell_data = {name: data[int(steps["CellDataOffsets"][name][step]):][:n_cells]
                     for name, data in root["CellData"].items()}
        return {"points": root["Points"][p0:p0 + n_points],
                "lines": [connectivity[a:b] for a, b in zip(offsets[:-1], offsets[1:])],
                "point_data": point_data, "cell_data": cell_data, "time": float(steps["Values"][step])}


# --- a result as a time series ------------------------------------------------------------------

def _series_frames(result, frames) -> list[dict]:
    """Per chosen sample: index k, time [s], polylines (one per piece) and the piece of each vertex."""
    times = np.asarray(result.times, dtype=float)
    opened = open_cracks(result)
    out = []
    for k in sample_indices(times.size, frames):
        pieces = pieces_at(opened[k])
        piece_of = np.zeros(opened.shape[1] + 1, dtype=np.int32)
        for index, (a, b) in enumerate(pieces):
            piece_of[a:b + 1] = index
        out.append({"k": int(k), "time": float(times[k]), "piece": piece_of,
                    "lines": [np.arange(a, b + 1) for a, b in pieces]})
    return out


def _sampled(result, at) -> dict:
    """The point data of the sampled fields (VTK_SAMPLES) at sample index or indices `at`."""
    return {vtk: np.asarray(getattr(result, name))[at] for name, vtk in VTK_SAMPLES.items()}


def write_vtk_series(result, path, *, frames=None) -> Path:
    """Write the centre line at the chosen samples (frames: None all, int count, or indices) for
    ParaView; returns path. path '.vtkhdf': one VTKHDF time series (samples in time order);
    path '.pvd': one binary .vtp per sample beside it (path_00000.vtp, ...) and the collection.

    Each sample has every vertex of the final layout as a point [m], one polyline per piece
    (pieces split where cracks are open at that time), point data effective_stress_Pa,
    curvature_per_m, twist_density_rad_per_m, arc_length_m and piece, and cell data piece.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in VTK_SUFFIXES:
        raise ParameterError(f"path must end in .vtkhdf (one VTKHDF file) or .pvd (a ParaView collection "
                             f"of .vtp files), got {str(path)!r}")
    stress = history_stress(result)
    arc = result_arc_length(result)
    frames = _series_frames(result, frames)
    if suffix == ".vtkhdf":
        frames = sorted({f["k"]: f for f in frames}.values(), key=lambda f: f["k"])
        at = [f["k"] for f in frames]
        return write_vtkhdf(path, [f["time"] for f in frames], np.asarray(result.positions)[at],
                            [f["lines"] for f in frames],
                            point_data={VTK_STRESS: stress[at], **_sampled(result, at),
                                        VTK_ARC_LENGTH: arc, VTK_PIECE: np.stack([f["piece"] for f in frames])},
                            cell_data={VTK_PIECE: [np.arange(len(f["lines"])) for f in frames]})
    entries = []
    for frame in frames:
        k = frame["k"]
        name = f"{path.stem}_{k:05d}.vtp"
        write_vtp(path.parent / name, result.positions[k], frame["lines"],
                  point_data={VTK_STRESS: stress[k], **_sampled(result, k), VTK_ARC_LENGTH: arc,
                              VTK_PIECE: frame["piece"]},
                  cell_data={VTK_PIECE: np.arange(len(frame["lines"]))}, time=frame["time"])
        entries.append((frame["time"], name))
    return write_pvd(path, entries)
