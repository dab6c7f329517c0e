"""What the commands print: a result as JSON (machine-readable, strict) or as a readable table."""

from __future__ import annotations

import json

import typer


def emit(payload: dict, as_json: bool, title: str) -> None:
    """Print a result: JSON (machine-readable) or a readable table."""
    if as_json:
        from ..output.io import json_ready

        typer.echo(json.dumps(json_ready(payload), allow_nan=False))
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title, show_header=False)
    for key, value in payload.items():
        if isinstance(value, list) and value and isinstance(value[0], dict):
            value = "\n".join(", ".join(f"{k}={fmt(v)}" for k, v in item.items()) for item in value)
        elif isinstance(value, list):
            value = ", ".join(fmt(v) for v in value)
        table.add_row(key, fmt(value))
    Console().print(table)


def fmt(value) -> str:
    """Short text of a value."""
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def as_list(value) -> list:
    """A value or a list of values as a list."""
    return list(value) if isinstance(value, (list, tuple)) else [value]
