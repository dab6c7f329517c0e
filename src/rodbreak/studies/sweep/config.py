"""A sweep config (the TOML of ``rodbreak sweep``, as a dict) as the sweep's points, checked whole
before any point is built or run.

Top-level keys: protocol, samples (per grid point), seed, and the tables [grid] (axes: lists or
'start:stop:count' ranges), [fixed] (one value each) and [distributions] (normal / lognormal / weibull /
uniform / fixed, drawn per sample). Setting values carry units, parsed with pint (rodbreak.model.units);
a distribution's parameters carry the setting's unit, except a lognormal's sigma and a Weibull
modulus, which are plain numbers. Every point gets its own seed from the config's seed and its index.
"""

from __future__ import annotations

import json
import math

from ...experiments.registry import point_kinds, protocol_names
from ...errors import ParameterError
from ...experiments.protocols import MATERIAL_KEYS, point_spec, validate_point
from ...model.units import DIMENSIONS, PLAIN_KINDS, UserError, parse_quantity, parse_range, parse_setting, shown
from .points import check_distribution, check_point_count, ensemble_points, grid_points

SWEEP_SECTIONS = ("protocol", "samples", "seed", "grid", "fixed", "distributions")


def setting_kinds() -> dict[str, str]:
    """The kind of each setting a [grid], [fixed] or [distributions] entry may set: the sweep points'
    settings of the registry (experiments_registry.point_kinds: every registered protocol's) less the
    top-level protocol and seed."""
    return {name: kind for name, kind in point_kinds().items() if name not in ("protocol", "seed")}


def __getattr__(name: str):
    """SETTING_KINDS: setting_kinds() as registered now."""
    if name == "SETTING_KINDS":
        return setting_kinds()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

#: the parameters of each distribution of [distributions], in order
DISTRIBUTION_PARAMETERS = {"normal": ("mean", "sd"), "lognormal": ("median", "sigma"), "uniform": ("low", "high"),
                           "weibull": ("scale", "modulus"), "fixed": ("value",)}
#: the distribution parameters that are plain numbers, whatever the setting's kind (the others carry its unit)
PLAIN_PARAMETERS = ("sigma", "modulus")
#: the probability a distribution's draws may leave the range checked before any point runs, at each end:
#: a normal's mean +- 5 sd (scipy.stats.norm.sf(5))
TAIL = 2.866515718791933e-07
#: the settings of a point that a distribution's range is checked with (check_ranges): the protocol,
#: the material and the speed a quench or impact needs (with those a protocol requires: range_context)
RANGE_CONTEXT = ("protocol", "material", *MATERIAL_KEYS, "speed")
#: settings that name one thing twice: giving both would leave one of them unused
ALIASES = (("critical_stress", "sigma_c"),)


def point_value(name: str, value, label: str | None = None) -> object:
    """One sweep setting in SI (units parsed with pint, rodbreak.model.units), messages naming label (default
    the setting); UserError for an unknown setting."""
    kinds = setting_kinds()
    if name not in kinds:
        raise UserError(f"sweep config: unknown setting {name!r}; valid: {', '.join(kinds)}")
    kind = kinds[name]
    if kind in PLAIN_KINDS:
        return parse_setting(value, kind, label or f"--{name}")
    return parse_quantity(value, kind, label or name)


def config_table(config: dict, section: str) -> dict:
    """A [section] of a sweep config as {setting: value} (dashes as underscores); UserError unless a table."""
    table = config.get(section, {})
    if not isinstance(table, dict):
        raise UserError(f"sweep config: {section} must be a table ([{section}] followed by name = value "
                        f"lines), got {section} = {shown(table)}")
    out = {}
    for key, value in table.items():
        name = str(key).replace("-", "_")
        if name in out:
            raise UserError(f"sweep config: [{section}] sets {name} twice; give it once")
        out[name] = value
    return out


def config_integer(config: dict, name: str, default: int, low: int) -> int:
    """A top-level integer of a sweep config (samples, seed): UserError unless an integer >= low."""
    value = config.get(name, default)
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value < 2 ** 63:
        raise UserError(f"sweep config: {name} must be an integer >= {low}, got {shown(value)}")
    return value


def axis_size(name: str, values) -> int:
    """How many values a [grid] entry gives, without building them ('a:b:n' gives n)."""
    if isinstance(values, list):
        return len(values)
    if not isinstance(values, str) or setting_kinds().get(name, "str") in PLAIN_KINDS:
        return 1
    parts = values.strip().split(":")
    if len(parts) == 3:
        count = parts[2].strip()
        if count.isdigit():
            return int(count) if len(count) < 19 else 10 ** 19
        return 1  # parse_range reports the bad count
    return max(1, sum(1 for part in values.split(",") if part.strip()))


def axis_values(name: str, values) -> list:
    """The values of a [grid] entry in SI: a list, one value, or a 'start:stop:count' / comma range."""
    if isinstance(values, str) and setting_kinds().get(name, "str") not in PLAIN_KINDS:
        return parse_range(values, setting_kinds()[name], name)
    return [point_value(name, v) for v in (values if isinstance(values, list) else [values])]


def distribution(name: str, spec) -> tuple:
    """A [distributions] entry ['kind', a, b] with its values in SI: each parameter of the kind of its
    DISTRIBUTION_PARAMETERS entry (the setting's own kind, or a plain number: a lognormal's sigma, a
    Weibull modulus), checked (points.check_distribution); UserError naming the entry."""
    where = f"sweep config: [distributions] {name}"
    forms = "; ".join(f"['{kind}', {', '.join(names)}]" for kind, names in DISTRIBUTION_PARAMETERS.items())
    if not isinstance(spec, list) or not spec or not isinstance(spec[0], str) \
            or spec[0] not in DISTRIBUTION_PARAMETERS:
        raise UserError(f"{where} must be a list, one of {forms}, got {shown(spec)}")
    kind, names = spec[0], DISTRIBUTION_PARAMETERS[spec[0]]
    if len(spec) != len(names) + 1:
        raise UserError(f"{where}: a {kind} distribution takes {len(names)} value(s), "
                        f"['{kind}', {', '.join(names)}], got {shown(spec)}")
    if kind != "fixed" and setting_kinds().get(name, "str") in PLAIN_KINDS:
        point_value(name, spec[1])  # an unknown setting is named as such
        raise UserError(f"{where}: {name} is not a quantity, so it can only be ['fixed', value], got {shown(spec)}")
    values = tuple(parse_quantity(value, "dimensionless", f"{where}: the {kind} {parameter} (a plain number)")
                   if parameter in PLAIN_PARAMETERS else point_value(name, value, f"{where}: the {kind} {parameter}")
                   for parameter, value in zip(names, spec[1:]))
    try:
        check_distribution(name, (kind, *values))
    except ParameterError as exc:
        raise UserError(f"{where}: {exc}") from None
    return (kind, *values)


def distribution_range(spec: tuple) -> tuple[float, float]:
    """(low, high) that a checked distribution draws outside of with probability at most TAIL each
    (its TAIL and 1 - TAIL quantiles, scipy.stats; a uniform's bounds; a fixed value twice)."""
    from scipy import stats

    kind, args = spec[0], spec[1:]
    if kind == "fixed":
        return args[0], args[0]
    if kind == "uniform":
        return float(args[0]), float(args[1])
    law = {"normal": lambda: stats.norm(args[0], args[1]),
           "lognormal": lambda: stats.lognorm(args[1], scale=args[0]),
           "weibull": lambda: stats.weibull_min(args[1], scale=args[0])}[kind]()
    return float(law.ppf(TAIL)), float(law.isf(TAIL))


def check_ranges(bases: list[dict], distributions: dict[str, tuple], given: dict) -> None:
    """UserError unless each distribution's range (distribution_range) holds valid values of its
    setting: protocols.validate_point with the value at either end on each distinct base point's
    RANGE_CONTEXT, so a normal that can draw a negative critical stress or Weibull modulus is refused,
    not truncated (given: the entries as written). How a drawn value goes with the point's other
    settings (a low sigma_c with a high twist) is checked on each drawn point (validate_points)."""
    contexts = {json.dumps(context, sort_keys=True, default=str): context
                for context in ({k: v for k, v in base.items() if k in range_context(base)} for base in bases)}
    for name, spec in distributions.items():
        if spec[0] == "fixed":
            continue
        unit = DIMENSIONS[setting_kinds()[name]][0]
        for end, value in zip(("low", "high"), distribution_range(spec)):
            for context in contexts.values():
                try:
                    validate_point({**context, name: value})
                except ParameterError as exc:
                    raise UserError(
                        f"sweep config: [distributions] {name} = {shown(given[name])} can draw {name} = "
                        f"{value:.4g}{f' {unit}' if unit else ''} (its {end} end: probability {TAIL:.1e} "
                        f"beyond): {exc}; narrow it, or draw from one that stays in range (lognormal or "
                        "weibull for a positive setting)") from None


def range_context(base: dict) -> tuple[str, ...]:
    """The settings of a base point a distribution's range is checked with: RANGE_CONTEXT and the
    settings its protocol requires (Protocol.required)."""
    from ...experiments.registry import protocol_class

    return RANGE_CONTEXT + protocol_class(base.get("protocol", "twist")).required


def describe(point: dict, names) -> str:
    """' (name=value, ...)' of a point's varying settings, or '' when none vary."""
    parts = [f"{k}={point[k]:.6g}" if isinstance(point[k], float) else f"{k}={point[k]}"
             for k in names if k in point]
    return f" ({', '.join(parts)})" if parts else ""


def check_count(sizes: dict[str, int], samples: int, ensemble: bool) -> None:
    """UserError if the grid's axes (sizes) times the samples exceed sweep.MAX_POINTS."""
    detail = " x ".join([f"{n} {name}" for name, n in sizes.items()] + ([f"{samples} samples"] if ensemble else []))
    try:
        check_point_count(math.prod(sizes.values()) * (samples if ensemble else 1), detail)
    except ParameterError as exc:
        raise UserError(f"sweep config: {exc}") from None


def validate_points(points: list[dict], varying: list[str], where: str = "sweep config",
                    error: type[Exception] = UserError) -> float:
    """protocols.validate_point on each distinct point (ensemble samples may differ only in their
    seed): the most memory one of them needs [bytes] (resources.RunPlan.memory_bytes), or error
    (UserError, or ParameterError for the library) naming where and the first bad point by its
    index and varying settings."""
    checked, largest = set(), 0.0
    for point in points:
        signature = json.dumps({k: v for k, v in point.items() if k not in ("index", "sample", "seed")},
                               sort_keys=True, default=str)
        if signature in checked:
            continue
        checked.add(signature)
        try:
            largest = max(largest, point_memory(point))
        except ParameterError as exc:
            raise error(f"{where}: point {point['index']}{describe(point, varying)}: {exc}") from None
    return largest


def point_memory(point: dict) -> float:
    """The most memory [bytes] the point's run needs (its plan: resources.RunPlan.memory_bytes),
    after the checks of protocols.validate_point (ParameterError as it raises)."""
    try:
        return float(point_spec(point).plan().memory_bytes)
    except ParameterError:
        raise
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"bad setting: {exc}") from None


def sweep_points(config: dict) -> list[dict]:
    """The points of a sweep config (sweep_plan)."""
    return sweep_plan(config)[0]


def sweep_plan(config: dict) -> tuple[list[dict], float]:
    """(the points of a sweep config, the most memory one of them needs [bytes]): protocol, [grid]
    axes (lists or 'a:b:n' ranges), [fixed] settings, samples per grid point with [distributions]
    (normal/lognormal/uniform/weibull/fixed) and a seed.

    Every point gets its own seed, derived from the config's seed and the point's grid index and
    sample (points.ensemble_points), so that a sweep with disorder gives the same fragments on every
    run; the seed is a column of the table. The whole config is checked before any point is built
    or run: the sections' types, samples (an integer >= 1) and seed (>= 0), the protocol, settings
    given twice (in two sections, or under two names: critical_stress and sigma_c), the number of
    points (at most sweep.MAX_POINTS, estimated before the grid is built), each distribution's
    parameters (their units: a Weibull modulus and a lognormal's sigma are plain numbers) and its
    range (check_ranges: mean +- 5 sd of a normal must be valid values of the setting), and every
    distinct point's settings and plan (validate_points: the material, the protocol's required
    settings, ranges, what its run would take); UserError naming the first problem."""
    config = {str(k).replace("-", "_"): v for k, v in config.items()}
    unknown = sorted(set(config) - set(SWEEP_SECTIONS))
    if unknown:
        raise UserError(f"sweep config: unknown key(s) {', '.join(unknown)}; valid: {', '.join(SWEEP_SECTIONS)}")
    protocol = config.get("protocol", "twist")
    if not isinstance(protocol, str) or protocol not in protocol_names():
        raise UserError(f"sweep config: protocol must be one of {', '.join(map(repr, protocol_names()))}, "
                        f"got {shown(protocol)}")
    samples = config_integer(config, "samples", 1, 1)
    seed = config_integer(config, "seed", 0, 0)
    sections = {section: config_table(config, section) for section in ("grid", "fixed", "distributions")}
    check_given_once(sections)
    grid, fixed, distribution_specs = sections["grid"], sections["fixed"], sections["distributions"]
    ensemble = samples > 1 or bool(distribution_specs)
    sizes = {name: axis_size(name, values) for name, values in grid.items()}
    check_count(sizes, samples, ensemble)
    axes = {"protocol": [protocol], **{name: axis_values(name, values) for name, values in grid.items()},
            **{name: [point_value(name, value)] for name, value in fixed.items()}}
    bases = grid_points(**axes)
    distributions = {name: distribution(name, spec) for name, spec in distribution_specs.items()}
    check_ranges(bases, distributions, distribution_specs)
    points = ensemble_points(bases, samples, seed, distributions)
    if not ensemble:  # one sample per grid point: no sample label
        points = [{k: v for k, v in point.items() if k != "sample"} for point in points]
    varying = [name for name in grid if sizes[name] > 1] + sorted(distributions) + (["sample"] if ensemble else [])
    return points, validate_points(points, varying)


def check_given_once(sections: dict[str, dict]) -> None:
    """UserError where a setting is in two of the sections [grid], [fixed] and [distributions], or is
    given under two names of one thing (ALIASES): one of them would go unused."""
    where = {}
    for section, table in sections.items():
        for name in table:
            if name in where:
                raise UserError(f"sweep config: {name} in both [{where[name]}] and [{section}]; "
                                "give each setting once")
            where[name] = section
    for names in ALIASES:
        given = [name for name in names if name in where]
        if len(given) > 1:
            raise UserError(f"sweep config: {' and '.join(f'{n} (in [{where[n]}])' for n in given)} are one "
                            f"setting under {len(given)} names; give one of them")
