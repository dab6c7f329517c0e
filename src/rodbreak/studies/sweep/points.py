"""Point sets of a sweep: grids, lists and seeded ensembles, and the key that names each point.

Point keys ``index`` and ``sample`` are labels: they go into the table but are neither passed to
the task nor part of the key. ``seed`` (from ensembles) is a parameter. Keys hash values
exactly: 1 and 1.0 are different points.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from ...errors import ParameterError

META_KEYS = ("index", "sample")
DISTRIBUTIONS = ("normal", "lognormal", "uniform", "weibull", "fixed")
#: most points one sweep may have (grid_points, ensemble_points and `rodbreak sweep` refuse more,
#: before building anything): each point costs memory, a record file and a manifest entry
MAX_POINTS = 1_000_000


def check_point_count(n_points: int, detail: str = "") -> int:
    """n_points, or ParameterError if it exceeds MAX_POINTS (detail says where the count comes from)."""
    if n_points > MAX_POINTS:
        raise ParameterError(
            f"the sweep would have {n_points:,} points{f' ({detail})' if detail else ''}, more than the "
            f"limit of {MAX_POINTS:,} points per sweep; use fewer grid values or samples, or split it "
            "into several sweeps (each with its own output folder)")
    return n_points


def plain(value: Any) -> Any:
    """The value in plain JSON types: numpy scalars become numbers, arrays and tuples lists."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


def canonical_json(value: Any) -> str:
    """Canonical JSON text (sorted keys, no spaces, no NaN) of plain(value)."""
    return json.dumps(plain(value), sort_keys=True, separators=(",", ":"), allow_nan=False)


def task_parameters(point: Mapping) -> dict:
    """The point without its labels (META_KEYS): what the task receives and the key hashes."""
    return {k: v for k, v in point.items() if k not in META_KEYS}


def point_key(point: Mapping) -> str:
    """Stable key of a point: 20 hex digits of the SHA-256 of its parameters' canonical JSON."""
    return hashlib.sha256(canonical_json(task_parameters(point)).encode()).hexdigest()[:20]


def grid_points(**axes: Iterable) -> list[dict]:
    """Cartesian product of named value lists, last axis fastest: [{"index": i, name: value}]."""
    if not axes:
        raise ParameterError("grid_points needs at least one axis, e.g. grid_points(twist=[0.0, 3.14])")
    values = {}
    for name, axis in axes.items():
        if name in META_KEYS:
            raise ParameterError(f"grid axis name must not be one of the labels {META_KEYS}, got {name!r}")
        try:
            if isinstance(axis, (str, bytes, Mapping)):
                raise TypeError
            values[name] = [plain(v) for v in axis]
        except TypeError:
            raise ParameterError(f"grid axis {name} must be a list of values, got {axis!r}") from None
        if not values[name]:
            raise ParameterError(f"grid axis {name} must hold at least one value, got none")
    check_point_count(math.prod(len(v) for v in values.values()),
                      " x ".join(f"{len(v)} {name}" for name, v in values.items()))
    combos = itertools.product(*values.values())
    return [{"index": i, **dict(zip(values, combo))} for i, combo in enumerate(combos)]


def list_points(records: Iterable[Mapping] | pd.DataFrame) -> list[dict]:
    """Points from mappings or DataFrame rows (one point each), each with its index."""
    if isinstance(records, pd.DataFrame):
        records = records.to_dict(orient="records")
    points = []
    for i, record in enumerate(records):
        if not isinstance(record, Mapping):
            raise ParameterError(f"records must be mappings of parameter name to value; "
                                 f"record {i} is a {type(record).__name__}")
        points.append({"index": i, **{str(k): plain(v) for k, v in record.items() if k != "index"}})
    return points


def check_distribution(name: str, spec: Any) -> None:
    """Raise ParameterError unless spec is a valid distribution spec for parameter name."""
    forms = {"normal": "('normal', mean, sd) with sd >= 0",
             "lognormal": "('lognormal', median, sigma) with median > 0, sigma >= 0",
             "uniform": "('uniform', low, high) with low <= high",
             "weibull": "('weibull', scale, modulus) with scale > 0, modulus > 0",
             "fixed": "('fixed', value)"}
    if name in META_KEYS or name == "seed":
        raise ParameterError(f"distributions must not set the labels {META_KEYS} or 'seed', got {name!r}")
    if not isinstance(spec, (tuple, list)) or not spec or spec[0] not in forms:
        raise ParameterError(f"distribution for {name} must be one of {'; '.join(forms.values())}, got {spec!r}")
    kind, args = spec[0], spec[1:]
    if kind == "fixed":
        ok = len(args) == 1
    else:
        ok = (len(args) == 2 and all(isinstance(a, (int, float, np.number)) and not isinstance(a, bool)
                                     and math.isfinite(a) for a in args))
        if ok:
            a, b = args
            ok = {"normal": b >= 0, "lognormal": a > 0 and b >= 0, "uniform": a <= b,
                  "weibull": a > 0 and b > 0}[kind]
    if not ok:
        raise ParameterError(f"distribution for {name} must be {forms[kind]}, got {spec!r}")


def _draw(rng: np.random.Generator, spec: Sequence) -> Any:
    """One value from a checked distribution spec."""
    kind, args = spec[0], spec[1:]
    if kind == "normal":
        return float(rng.normal(args[0], args[1]))
    if kind == "lognormal":
        return float(rng.lognormal(math.log(args[0]), args[1]))
    if kind == "uniform":
        return float(rng.uniform(args[0], args[1]))
    if kind == "weibull":   # a per-rod strength: scale (at the rod's length) times a Weibull(m) draw
        return float(args[0] * rng.weibull(args[1]))
    return plain(args[0])


def _integer_seed(sequence: np.random.SeedSequence) -> int:
    """A 63-bit integer seed (fits int64 columns) from a SeedSequence."""
    return int(sequence.generate_state(1, np.uint64)[0] >> np.uint64(1))


def ensemble_points(base: Mapping | Sequence[Mapping], n_samples: int, seed: int,
                    distributions: Mapping[str, Sequence] | None = None) -> list[dict]:
    """n_samples points per base point (a dict, or a list of dicts such as a grid) with drawn parameters and their own seed.

    distributions maps a parameter to ("normal", mean, sd), ("lognormal", median, sigma),
    ("uniform", low, high), ("weibull", scale, modulus) (e.g. a per-rod critical_stress) or
    ("fixed", value); drawn values replace the base's. Sample i of
    base point b uses SeedSequence(seed).spawn(n_samples)[i] (single dict) or
    SeedSequence(seed).spawn(len(base))[b].spawn(n_samples)[i] (list), split in two: one
    stream draws the parameters (in sorted name order), the other gives the point's integer
    "seed". So more samples or more base points keep the earlier ones unchanged.
    """
    if isinstance(n_samples, bool) or not isinstance(n_samples, (int, np.integer)) or n_samples < 1:
        raise ParameterError(f"n_samples must be an integer >= 1, got {n_samples!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ParameterError(f"seed must be an integer >= 0, got {seed!r}")
    distributions = dict(distributions or {})
    for name, spec in distributions.items():
        check_distribution(name, spec)
    root = np.random.SeedSequence(int(seed))
    single = isinstance(base, Mapping)
    bases = [base] if single else list(base)
    if not bases:
        raise ParameterError("base must be a dict or a non-empty list of dicts, got an empty list")
    check_point_count(len(bases) * int(n_samples), f"{len(bases)} base point(s) x {int(n_samples)} samples")
    sequences = [root] if single else root.spawn(len(bases))
    points = []
    for base_point, base_sequence in zip(bases, sequences):
        params = {str(k): plain(v) for k, v in task_parameters(base_point).items()}
        if "seed" in params:
            raise ParameterError("base points must not have a 'seed'; ensemble_points gives each sample its own")
        for sample, sample_sequence in enumerate(base_sequence.spawn(int(n_samples))):
            draw_sequence, seed_sequence = sample_sequence.spawn(2)
            rng = np.random.default_rng(draw_sequence)
            drawn = {name: _draw(rng, distributions[name]) for name in sorted(distributions)}
            points.append({"index": len(points), "sample": sample, **params, **drawn,
                           "seed": _integer_seed(seed_sequence)})
    return points


def normalise_points(points: Iterable[Mapping] | pd.DataFrame) -> list[dict]:
    """Points as plain-JSON dicts with index = position; ParameterError for bad or repeated points."""
    if isinstance(points, pd.DataFrame):
        points = list_points(points)
    normalised, seen = [], {}
    for i, point in enumerate(points):
        if not isinstance(point, Mapping):
            raise ParameterError(f"points must be dicts of parameters; point {i} is a {type(point).__name__}")
        point = {"index": i, **{str(k): plain(v) for k, v in point.items() if k != "index"}}
        try:
            key = point_key(point)
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"point {i} must hold plain JSON values (numbers, strings, lists; "
                                 f"no NaN or inf): {exc}") from None
        if key in seen:
            raise ParameterError(f"points {seen[key]} and {i} have the same parameters; each point must be unique")
        seen[key] = i
        normalised.append(point)
    if not normalised:
        raise ParameterError("points must hold at least one point, got none")
    return normalised
