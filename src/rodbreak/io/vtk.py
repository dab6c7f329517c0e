"""VTK PolyData files (.vtp) of the rod pieces with stress, curvature, twist density and arc length
as point data (units in the names), and a ParaView time series (.pvd)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import xml.etree.ElementTree as ET
import numpy as np

from ..history import history_stress, open_cracks, pieces_at, result_arc_length, sample_indices
from ..material import ParameterError

from .files import atomic_write


#: VTK point-data array names (units in the names, as ParaView shows them).
VTK_STRESS, VTK_CURVATURE = "effective_stress_Pa", "curvature_per_m"

VTK_TWIST_DENSITY, VTK_ARC_LENGTH = "twist_density_rad_per_m", "arc_length_m"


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

