"""Files: atomic writing, HDF5 trajectories, result tables (CSV / Parquet), VTK PolyData time series.

Every file is written atomically (atomic_path / atomic_write): under a temporary name in the
target's folder, then os.replace onto the target, so a crash half-way never leaves a truncated
file nor clobbers an existing one. SI units in every file; units are named in HDF5 'units'
attributes and in the VTK array names.

The views of a history that files, figures and movies share are in history.py.

Modules: files (atomic writing, strict JSON), folders (output folders that never lose a file
rodbreak did not write), hdf5 (trajectories), tables (CSV / Parquet), vtk (PolyData time series
for ParaView).
"""

from typing import TYPE_CHECKING

from ...lazy import lazy_exports

if TYPE_CHECKING:  # the names the API docs name, for type checkers and griffe
    from .hdf5 import Trajectory, load_trajectory, save_trajectory

#: each name and its module, imported on first use (rodbreak.lazy): h5py and pandas load with the
#: first HDF5 file or table
_ORIGINS = {
    **dict.fromkeys(("atomic_path", "atomic_write", "dump_json", "json_ready"), ".files"),
    **dict.fromkeys(("EVENT_DTYPE", "EVENT_UNITS", "FORMAT", "FORMAT_VERSION", "HISTORY_UNITS", "MATERIAL_UNITS",
                     "RESERVED_ATTRS", "RESULT_SCALARS", "ROD_ARRAYS", "STATIC_UNITS", "Trajectory",
                     "load_trajectory", "save_trajectory"), ".hdf5"),
    **dict.fromkeys(("TABLE_SUFFIXES", "MissingExtra", "read_table", "unit_column", "with_units", "write_table"),
                    ".tables"),
    **dict.fromkeys(("VTK_ARC_LENGTH", "VTK_CURVATURE", "VTK_PIECE", "VTK_STRESS", "VTK_TWIST_DENSITY", "read_pvd",
                     "read_vtkhdf", "read_vtkhdf_times", "read_vtp", "write_pvd", "write_vtk_series",
                     "write_vtkhdf", "write_vtp"), ".vtk"),
}

__all__ = [*_ORIGINS]

__getattr__, __dir__ = lazy_exports(__name__, _ORIGINS)
