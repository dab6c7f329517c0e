"""Result tables as CSV or Parquet (by the file suffix), written atomically."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from ..material import ParameterError

from .files import atomic_path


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

