"""Result tables as CSV or Parquet (by the file suffix), written atomically, and the naming of
quantity columns: SI values, the unit at the end of the name (unit_column: 'twist' in rad is
'twist_rad', 'speed' in m/s 'speed_m_s', 'sigma_c' in Pa 'sigma_c_pa', 1/m is 'per_m').

CSV needs nothing beyond pandas; Parquet needs pyarrow, imported only when a Parquet file is
written or read (the 'parquet' extra: pip install "rodbreak[parquet]").
"""

from __future__ import annotations

import importlib
from pathlib import Path

import pandas as pd

from ...errors import ParameterError

from .files import atomic_path


TABLE_SUFFIXES = (".csv", ".parquet", ".pq")

#: what writing or reading Parquet needs, and how to install it
PARQUET_HINT = 'Parquet files need pyarrow: pip install "rodbreak[parquet]"'

#: column-name suffix of each SI unit as units.DIMENSIONS spells it (lower case: 'Pa' is 'pa')
UNIT_SUFFIXES = {"m": "m", "rad": "rad", "m/s": "m_s", "Pa": "pa", "kg/m^3": "kg_m3", "s": "s",
                 "1/s": "per_s", "kg": "kg", "kg*m^2": "kg_m2", "rad/s": "rad_s", "1/m": "per_m",
                 "rad/m": "rad_per_m", "J": "j", "N": "n", "deg": "deg"}


class MissingExtra(ImportError, ParameterError):
    """An optional dependency is not installed; the message is one line naming the extra to install."""


def require_pyarrow() -> None:
    """Import pyarrow, or raise MissingExtra naming the 'parquet' extra."""
    try:
        importlib.import_module("pyarrow")
    except ImportError:
        raise MissingExtra(PARQUET_HINT, name="pyarrow") from None


def unit_column(name: str, unit: str) -> str:
    """The column name of a quantity in unit (a key of UNIT_SUFFIXES; '' for none): name_<suffix>."""
    if not unit:
        return name
    if unit not in UNIT_SUFFIXES:
        raise ParameterError(f"unit must be one of {', '.join(UNIT_SUFFIXES)}, got {unit!r}")
    return f"{name}_{UNIT_SUFFIXES[unit]}"


def with_units(df: pd.DataFrame, units: dict[str, str]) -> pd.DataFrame:
    """A copy of df with each column named in units (name -> unit) renamed by unit_column."""
    return df.rename(columns={name: unit_column(name, unit) for name, unit in units.items() if name in df})


def _table_suffix(path) -> str:
    """The table format suffix of path (ParameterError if it is not CSV or Parquet)."""
    suffix = Path(path).suffix.lower()
    if suffix not in TABLE_SUFFIXES:
        raise ParameterError(f"table path must end in one of {TABLE_SUFFIXES}, got {str(path)!r}")
    return suffix


def write_table(df: pd.DataFrame, path) -> Path:
    """Write a DataFrame as CSV or Parquet by the path's suffix (atomically); a non-default index is kept."""
    suffix = _table_suffix(path)
    if suffix != ".csv":
        require_pyarrow()
    keep_index = not isinstance(df.index, pd.RangeIndex) or df.index.name is not None
    with atomic_path(path) as tmp:
        if suffix == ".csv":
            df.to_csv(tmp, index=keep_index)
        else:
            df.to_parquet(tmp, index=keep_index, engine="pyarrow")
    return Path(path)


def read_table(path) -> pd.DataFrame:
    """Read a table written by write_table (CSV or Parquet by suffix)."""
    if _table_suffix(path) == ".csv":
        return pd.read_csv(path)
    require_pyarrow()
    return pd.read_parquet(path, engine="pyarrow")
