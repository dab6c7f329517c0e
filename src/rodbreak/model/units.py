"""Units at the edges: quantities like "24 cm", "270 deg", "3 mm/s", "19 MPa" parsed with pint to SI floats.

The one input layer for flags, config values and CSV header units: whatever a user types either
becomes a finite SI float or a ParameterError of one line naming the setting. Exponents are
bounded before pint evaluates anything (pint computes ``9**9**9`` exactly, with Python integers),
scaled ratios keep their factor ("2 percent" is 0.02), and a plain number for an angle is radians.
registry() is the package's one pint UnitRegistry; parse_setting converts a setting of any kind
(a quantity, or one of PLAIN_KINDS), and UserError is the error of a wrong input (a flag, a config
key or file): one line, exit code 2 at the command line.
"""

from __future__ import annotations

import math
import numbers
import re
import tokenize
from functools import lru_cache
from io import BytesIO
from typing import TYPE_CHECKING

from ..errors import ParameterError

if TYPE_CHECKING:  # pint itself is imported where it is used (0.5 s with its registry)
    import pint

#: longest quantity text (characters) and number literal (characters) accepted
MAX_TEXT = 200
MAX_NUMBER_CHARS = 40
#: largest power a unit may be raised to ('kg*m^2' needs 2)
MAX_UNIT_EXPONENT = 100
#: most values a 'start:stop:count' range may hold
MAX_RANGE_COUNT = 100_000
#: largest magnitude of a plain number taken as an angle in radians
MAX_PLAIN_RADIANS = 2.0 * math.pi
#: kinds whose quantities must carry exactly this power of radian ('2 percent' is no angle,
#: '0.3 rad' no Poisson ratio, '10 Hz' no angular frequency)
RADIAN_POWER = {"angle": 1, "frequency": 1, "dimensionless": 0}

#: kinds of setting that are not quantities (no units, no 'start:stop:count' ranges)
PLAIN_KINDS = ("str", "bool", "int", "elements")

#: the SI unit each kind of setting is converted to, and an example for error messages
DIMENSIONS = {
    "length": ("m", "18 cm"),
    "angle": ("rad", "270 deg"),
    "speed": ("m/s", "3 mm/s"),
    "stress": ("Pa", "19 MPa"),
    "density": ("kg/m^3", "1.5 g/cm^3"),
    "time": ("s", "2 ms"),
    "rate": ("1/s", "1.68e4 1/s"),
    "mass": ("kg", "12 g"),
    "moment_of_inertia": ("kg*m^2", "2.1e-6 kg*m^2"),
    "frequency": ("rad/s", "62 rad/s"),
    "curvature": ("1/m", "10 1/m"),
    "dimensionless": ("", "0.3"),
}


class UserError(Exception):
    """Something the user gave is wrong: shown as one line, exit code 2."""


@lru_cache(maxsize=1)
def registry() -> pint.UnitRegistry:
    """The package's one pint registry (degrees and radians as angles), made on first use."""
    import pint

    return pint.UnitRegistry()


def _a(kind: str) -> str:
    """'a length', 'an angle', 'a plain number': the kind with its article, for messages."""
    if kind == "dimensionless":
        return "a plain number"
    words = kind.replace("_", " ")
    return ("an " if words[0] in "aeiou" else "a ") + words


def shown(value, limit: int = 60) -> str:
    """repr(value) cut to limit characters, for one-line messages (safe for integers of any size)."""
    try:
        text = repr(value)
    except ValueError:  # an int beyond Python's digit limit for str(), or a list holding one
        if isinstance(value, int):
            return f"an integer of about {int(value.bit_length() * math.log10(2))} digits"
        return f"a {type(value).__name__} holding an integer too long to show"
    text = text.replace("\n", "\\n").replace("\r", "\\r")
    return text if len(text) <= limit else text[:limit - 3] + "..."


def require_scalar(value, name: str, what: str = "a single value") -> None:
    """ParameterError naming name where value is a list or a table (a TOML array or inline table)
    where one value is expected."""
    if isinstance(value, dict):
        raise ParameterError(f"{name} must be {what}, got a table {shown(value)}")
    if isinstance(value, (list, tuple, set, frozenset)):
        raise ParameterError(f"{name} must be {what}, got a list {shown(value)}")


def parse_integer(value, name: str) -> int:
    """value (an int, a whole float or a string of one, |value| < 2**63) as an int, exactly; a
    ParameterError naming name for anything else (bools, 2.7, 'abc', lists, 1e400)."""
    bad = f"{name} must be an integer"
    require_scalar(value, name, "an integer")
    number = None
    if isinstance(value, bool):
        pass
    elif isinstance(value, numbers.Integral):
        number = int(value)
    elif isinstance(value, (numbers.Real, str)):
        text = value.strip() if isinstance(value, str) else None
        if text is not None and len(text) > MAX_NUMBER_CHARS:
            raise ParameterError(f"{bad}, got {shown(value)} (longer than {MAX_NUMBER_CHARS} characters)")
        if text is not None and ("," in text or "_" in text):  # int('1_000') is 1000 to Python
            raise ParameterError(f"{bad}, got {shown(value)} (digits only: no commas or underscores)")
        try:
            number = int(text) if text is not None else None
        except ValueError:
            number = None
        if number is None:
            try:
                real = float(text if text is not None else value)
            except (OverflowError, ValueError, TypeError):
                real = math.nan
            number = int(real) if math.isfinite(real) and real.is_integer() else None
    if number is None:
        raise ParameterError(f"{bad}, got {shown(value)}")
    if not -2 ** 63 <= number < 2 ** 63:
        raise ParameterError(f"{bad} in [-2**63, 2**63), got {shown(value)}")
    return number


class _Unbounded(Exception):
    """An expression pint would evaluate to something huge, tiny or slow (the reason as message)."""


class _Estimate:
    """What pint would compute for a sub-expression, in floats: value (units counted as 1, so
    overflows show at once, never an exact huge int) and power (a bound on the unit exponents)."""

    __slots__ = ("value", "power")

    def __init__(self, value: float, power: float = 0.0):
        self.value = value
        self.power = power


def _estimate_token(token) -> _Estimate:
    """The estimate of one token of pint's expression tree (a number or a name)."""
    text = token.string
    if token.type == tokenize.NUMBER:
        if len(text) > MAX_NUMBER_CHARS:
            raise _Unbounded(f"has a number longer than {MAX_NUMBER_CHARS} characters")
        return _Estimate(float(text))  # ValueError where pint's int()/float() fail as well
    if token.type == tokenize.NAME:
        if text.lower() in ("inf", "infinity", "nan"):
            return _Estimate(float(text))
        return _Estimate(1.0, 0.0 if text == "dimensionless" else 1.0)
    raise ValueError(f"unexpected token {text!r}")


def _estimate_power(base: _Estimate, exponent: _Estimate) -> _Estimate:
    """base ** exponent, refused where pint's result would overflow, underflow to zero or raise a
    unit beyond MAX_UNIT_EXPONENT (pint would compute 9**387420489 exactly, for minutes)."""
    if exponent.power:
        raise ValueError("units in an exponent")
    y, x = exponent.value, base.value
    if not math.isfinite(y):
        raise _Unbounded("has a non-finite exponent")
    power = base.power * abs(y)
    if power > MAX_UNIT_EXPONENT:
        raise _Unbounded(f"raises a unit to a power beyond {MAX_UNIT_EXPONENT}")
    try:
        value = x ** y if (x >= 0.0 or y.is_integer()) else abs(x) ** y
    except OverflowError:
        raise _Unbounded("is too large (a power overflows)") from None
    if math.isinf(value) and math.isfinite(x):
        raise _Unbounded("is too large (a power overflows)")
    if value == 0.0 and x != 0.0:
        raise _Unbounded("is too small (a power underflows to zero)")
    return _Estimate(value, power)


def _divide(a: _Estimate, b: _Estimate) -> _Estimate:
    return _Estimate(a.value / b.value, a.power + b.power)  # ZeroDivisionError as in pint


def _remainder(a: _Estimate, b: _Estimate) -> _Estimate:
    return _Estimate(math.fmod(a.value, b.value) if b.value else math.nan, max(a.power, b.power))


def _sum(a: _Estimate, b: _Estimate) -> _Estimate:
    return _Estimate(a.value + b.value, max(a.power, b.power))


def _difference(a: _Estimate, b: _Estimate) -> _Estimate:
    return _Estimate(a.value - b.value, max(a.power, b.power))


def _product(a: _Estimate, b: _Estimate) -> _Estimate:
    return _Estimate(a.value * b.value, a.power + b.power)


#: the operators of pint's expression trees (pint_eval), applied to estimates
_ESTIMATE_BINARY = {"**": _estimate_power, "^": _estimate_power, "*": _product, "": _product,
                    "/": _divide, "//": _divide, "%": _remainder, "+": _sum, "-": _difference,
                    "+/-": _sum}
_ESTIMATE_UNARY = {"+": lambda a: a, "-": lambda a: _Estimate(-a.value, a.power)}


def _plain_tokens(text: str):
    """Python's tokens of text (as pint's plain tokenizer), without the ENCODING token."""
    for token in tokenize.tokenize(BytesIO(text.encode("utf-8")).readline):
        if token.type != tokenize.ENCODING:
            yield token


def _expression_tree(text: str, ureg):
    """pint's own expression tree of text (its preprocessing and tokenizer), or None where pint
    cannot tokenize text either (it then refuses text itself, without evaluating anything)."""
    from pint import pint_eval
    from pint.util import string_preprocessor

    try:
        for process in getattr(ureg, "preprocessors", ()) or ():
            text = process(text)
        tokens = getattr(pint_eval, "tokenizer", _plain_tokens)
        return pint_eval.build_eval_tree(tokens(string_preprocessor(text)))
    except Exception:
        return None


#: the pieces of a quantity text as pint reads them: numbers (ASCII digits; underscores caught to
#: refuse them), unit names (letters, '%', '‰', the degree sign, superscript powers), operators
#: (pint's, with '·' and '×' for '*'), and anything else (a character pint would ignore or misread)
_LEXEME = re.compile(r"""
    (?P<space>\s+)
  | (?P<number>(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9][0-9_]*)(?:[eE][+-]?[0-9][0-9_]*)?)
  | (?P<name>[^\W\d]\w*|%|‰|°|⁻?[⁰¹²³⁴-⁹]+)
  | (?P<operator>\*\*|//|\+/-|[*/^()+\-·×])
  | (?P<other>.)
""", re.VERBOSE | re.DOTALL)
#: operators after which a number starts a new factor or term (after anything else pint would
#: multiply the number silently: '19 MPa 3' is 57 MPa, '1 000 m' is 0 m)
_BEFORE_NUMBER = frozenset(("*", "/", "**", "^", "(", "+", "-", "·", "×"))


def _lexemes(text: str) -> list[tuple[str, str, bool]]:
    """(kind, text, spaced) of each piece of text but white space; spaced: white space before it."""
    pieces, spaced = [], False
    for match in _LEXEME.finditer(text):
        if match.lastgroup == "space":
            spaced = True
            continue
        pieces.append((match.lastgroup, match.group(), spaced))
        spaced = False
    return pieces


def _comma_message(text: str, name: str) -> str:
    """Why a quantity text with a comma is refused (pint drops commas: '19,5 MPa' is 195 MPa)."""
    dropped = text.replace(",", "")
    start = f"{name}: {shown(text)} has a comma, which pint drops (it would read {shown(dropped)})"
    point = re.sub(r"(?<=\d),(?=\d)", ".", text)
    decimal = text.count(",") == 1 and "." not in text and point != text  # '19,5 MPa'
    thousands = re.search(r"\d,\d{3}(?!\d)", text) and not re.search(r",(?!\d{3}(?!\d))", text)  # '1,000'
    if decimal and thousands:
        return f"{start}: write a decimal point, {shown(point)}, or no thousands separator, {shown(dropped)}"
    if decimal:
        return f"{start}: write a decimal point: {shown(point)}"
    if thousands:
        return f"{start}: write no thousands separator: {shown(dropped)}"
    return f"{start}: give one value, with a decimal point"


def _unit_follows(pieces: list[tuple[str, str, bool]]) -> bool:
    """Whether the pieces after a number '1' make it a unit's '1/...' ('1.68e4 1/s', '10 1/m')."""
    return (len(pieces) >= 2 and pieces[0][1] == "/" and (pieces[1][0] == "name" or pieces[1][1] == "("))


def check_text(text: str, name: str) -> None:
    """Refuse a quantity or unit text that pint would read differently from what it says: a comma
    (a decimal comma or a thousands separator: pint drops it), a character pint ignores ('19 MPa!',
    '19 MPa;', '1 m.s'), a malformed number ('1.5.3 m' is 0.45 m, '1_0' is 10, '05' is 0), a number
    beside another factor without an operator ('19 MPa 3' is 57 MPa, '2 1/2 m' is 1 m; '1.68e4 1/s'
    is fine), a repeated unit ('5 %%'), floor division ('6 // 4 m') or an uncertainty ('+/-').
    ParameterError naming name."""
    if "," in text:
        raise ParameterError(_comma_message(text, name))
    pieces = _lexemes(text)
    previous = None
    for k, (kind, piece, spaced) in enumerate(pieces):
        if kind == "other":
            raise ParameterError(f"{name}: {shown(text)} has {piece!r}, which is no part of a number with "
                                 f"units (pint would ignore or misread it)")
        if kind == "operator" and piece in ("//", "+/-"):
            what = "floor division" if piece == "//" else "an uncertainty: give the value alone"
            raise ParameterError(f"{name}: {shown(text)} has {piece!r} ({what})")
        if kind == "number":
            if previous is not None and previous[0] == "number" and not spaced:
                raise ParameterError(f"{name}: {shown(text)} has {shown(previous[1] + piece)}, which is not "
                                     f"one number")
            if previous is not None and previous[1] not in _BEFORE_NUMBER and not (
                    piece == "1" and _unit_follows(pieces[k + 1:])):
                raise ParameterError(f"{name}: {shown(text)} has the number {piece!r} after {previous[1]!r} "
                                     f"without an operator (pint would multiply them): give one number and "
                                     f"its units")
            if "_" in piece:
                raise ParameterError(f"{name}: {shown(text)} has {piece!r}: write the number without "
                                     f"underscores")
            if re.fullmatch(r"0[0-9]+", piece):
                raise ParameterError(f"{name}: {shown(text)} has {piece!r}, a number with a leading zero, "
                                     f"which pint reads as 0: write {piece.lstrip('0') or '0'!r}, or a "
                                     f"decimal point")
        if kind == "name" and previous == ("name", piece):
            raise ParameterError(f"{name}: {shown(text)} repeats the unit {piece!r} (pint would read "
                                 f"{piece}**2)")
        previous = (kind, piece)


def check_expression(text: str, name: str, ureg=None) -> None:
    """Refuse, before pint evaluates it, a quantity or unit expression text that is over-long, that
    pint would read differently from what it says (check_text: '19,5 MPa' is 195 MPa to pint), or
    whose powers would be huge or non-finite (pint evaluates '9**9**9' exactly and hangs; '10**400 m'
    overflows), tiny, or raise a unit beyond MAX_UNIT_EXPONENT: a ParameterError naming name."""
    text = str(text)
    if len(text) > MAX_TEXT:
        raise ParameterError(f"{name}: {shown(text)} is too long (more than {MAX_TEXT} characters)")
    check_text(text, name)
    tree = _expression_tree(text, ureg if ureg is not None else registry())
    if tree is None:
        return
    try:
        tree.evaluate(_estimate_token, _ESTIMATE_BINARY, _ESTIMATE_UNARY)
    except _Unbounded as reason:
        raise ParameterError(f"{name}: {shown(text)} {reason} (refused before evaluating it)") from None
    except ZeroDivisionError:
        raise ParameterError(f"{name}: {shown(text)} divides by zero") from None
    except Exception:
        raise ParameterError(f"{name}: {shown(text)} is not a number with units") from None


def _radian_hint(kind: str, radians) -> str:
    """Why a quantity with radian**radians is not of kind (RADIAN_POWER)."""
    if kind == "angle":
        return "a ratio, not an angle: give deg or rad, e.g. '2 pi rad'"
    if kind == "frequency":
        return "no radians: give rad/s (1 Hz = 2*pi rad/s)"
    if kind == "dimensionless":
        return "an angle, not a ratio"
    return f"radian**{radians:g}, expected radian**{RADIAN_POWER[kind]}"


def _parse_text(raw: str, kind: str, name: str, expected: str) -> tuple[float, bool]:
    """(the SI float of a quantity string, whether it was a plain number without units)."""
    text = raw.strip()
    if not text:
        raise ParameterError(f"{expected}, got an empty value")
    import pint

    ureg = registry()
    check_expression(text, name, ureg)
    try:
        quantity = ureg.Quantity(text)
    except Exception:
        raise ParameterError(f"{expected}, got {shown(text)} (not a number with units)") from None
    unit = DIMENSIONS[kind][0] or "dimensionless"
    try:
        if not isinstance(quantity, pint.Quantity):
            return float(quantity), True
        if quantity.units == ureg.dimensionless:
            return float(quantity.magnitude), True  # a plain number is SI
        number = float(quantity.to(unit).magnitude)  # '2 percent' -> 0.02, '1 mm/m' -> 0.001
        radians = (dict(quantity.to_root_units().unit_items()).get("radian", 0)
                   if kind in RADIAN_POWER else None)
    except pint.DimensionalityError:
        raise ParameterError(f"{expected}, got {shown(text)} (units of {quantity.dimensionality})") from None
    except (ArithmeticError, ValueError, TypeError):
        raise ParameterError(f"{expected}, got {shown(text)} (out of range)") from None
    if radians is not None and radians != RADIAN_POWER[kind]:
        raise ParameterError(f"{expected}, got {shown(text)} ({_radian_hint(kind, radians)})")
    return number, False


def parse_quantity(value, kind: str, name: str) -> float:
    """value (a number, taken as SI, or a string with units) as a float in the SI unit of kind.

    One value only (a list or table is refused), finite, exponents bounded before pint evaluates
    them; scaled ratios keep their factor ('2 percent' is 0.02); a plain number for an angle is
    radians, and one beyond 2 pi is refused (most likely degrees). ParameterError naming name.
    """
    unit, example = DIMENSIONS[kind]
    expected = f"{name} must be {_a(kind)} such as '{example}'"
    require_scalar(value, name, f"{_a(kind)} such as '{example}' (one value)")
    if isinstance(value, bool):
        raise ParameterError(f"{expected}, got {value!r}")
    if isinstance(value, numbers.Real):
        try:
            number = float(value)
        except (OverflowError, ValueError, TypeError):
            raise ParameterError(f"{expected}, got {shown(value)} (out of range)") from None
        plain = True
    elif isinstance(value, str):
        number, plain = _parse_text(value, kind, name, expected)
    else:
        raise ParameterError(f"{expected}, got {type(value).__name__} {shown(value)}")
    if not math.isfinite(number):
        raise ParameterError(f"{name} must be finite, got {shown(value)}")
    if plain and kind == "angle" and abs(number) > MAX_PLAIN_RADIANS:
        raise ParameterError(f"{name}: a plain number is radians; did you mean {number:g} deg? "
                             f"(write '{number:g} rad' for radians)")
    return number


def parse_range(text: str, kind: str, name: str) -> list[float]:
    """'a:b:n' (n values from a to b) or 'a,b,c' (a list) as SI floats."""
    import numpy as np

    require_scalar(text, name, "'start:stop:count' or a comma list")
    text = str(text).strip()
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ParameterError(f"{name} must be 'start:stop:count' or a comma list, got {shown(text)}")
        start, stop = (parse_quantity(p, kind, name) for p in parts[:2])
        try:
            count = int(parts[2]) if len(parts[2].strip()) <= MAX_NUMBER_CHARS else 0
        except ValueError:
            raise ParameterError(f"{name}: count must be an integer >= 1, got {shown(parts[2])}") from None
        if not 1 <= count <= MAX_RANGE_COUNT:
            raise ParameterError(f"{name}: count must be an integer in [1, {MAX_RANGE_COUNT}], "
                                 f"got {shown(parts[2].strip())}")
        return [float(x) for x in np.linspace(start, stop, count)]
    pieces = [piece.strip() for piece in text.split(",") if piece.strip()]
    check_list(text, pieces, kind, name)
    return [parse_quantity(piece, kind, name) for piece in pieces]


#: a plain number (no units), as a piece of a comma list
_PLAIN_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


def check_list(text: str, pieces: list[str], kind: str, name: str) -> None:
    """Refuse a comma list text (split into pieces) that a decimal comma most likely broke: a piece
    '05' after a digit ('0,05': 0 and 0?), or plain numbers (SI) beside numbers with units in a list
    of a dimensional kind ('1,5mm/s' is 1 m/s and 5 mm/s). ParameterError naming name."""
    raw = text.split(",")
    for before, after in zip(raw, raw[1:]):
        if re.search(r"[0-9]$", before) and re.match(r"0[0-9]", after):
            pair = re.search(r"[0-9.]*$", before).group() + "," + re.match(r"[0-9]*", after).group()
            thousands = len(pair.split(",")[1]) == 3 and "." not in pair
            raise ParameterError(f"{name}: {shown(text)} has {shown(pair)}: a decimal comma? write a decimal point, "
                                 f"{shown(pair.replace(',', '.'))}"
                                 + (f", or no thousands separator, {shown(pair.replace(',', ''))}" if thousands else "")
                                 + "; the values of a list are separated by commas")
    if kind == "dimensionless":
        return
    plain = [piece for piece in pieces if _PLAIN_NUMBER.fullmatch(piece)]
    if not plain or len(plain) == len(pieces):
        return
    fix = ""
    for before, after in zip(raw, raw[1:]):
        if re.fullmatch(r"\s*[+-]?[0-9]+", before) and re.match(r"[0-9]", after) \
                and not _PLAIN_NUMBER.fullmatch(after.strip()):
            fix = f"a decimal comma? write a decimal point, {shown(before.strip() + '.' + after.strip())}; else "
            break
    raise ParameterError(f"{name}: {shown(text)} mixes plain numbers ({', '.join(plain)}, read as "
                         f"{DIMENSIONS[kind][0]}) with numbers with units: {fix}give every value its unit")


def parse_setting(value, kind: str, name: str) -> object:
    """One setting's value as the Python object the API wants: an SI float for a quantity kind
    (DIMENSIONS), else by PLAIN_KINDS: str, bool, int, or 'auto' / an element count >= 2.
    ParameterError or UserError naming name."""
    if kind in ("str", "bool", "elements"):
        require_scalar(value, name, "a string" if kind == "str" else "a single value")
    if kind == "str":
        return str(value)
    if kind == "bool":
        if isinstance(value, bool):
            return value
        raise UserError(f"{name} must be true or false, got {shown(value)}")
    if kind == "elements":
        return _parse_elements(value, name)
    if kind == "int":
        return parse_integer(value, name)
    return parse_quantity(value, kind, name)


def _parse_elements(value, name: str) -> int | str:
    """'auto' or an element count >= 2 (resolution.parse_elements); UserError naming name."""
    from ..rods.der.resolution import parse_elements

    try:
        return parse_elements(value)
    except ParameterError as exc:
        raise UserError(f"{name}: {exc}") from None
    except (ArithmeticError, ValueError, TypeError):  # inf, or an int too long to show
        raise UserError(f"{name} must be 'auto' or an integer >= 2, got {shown(value)}") from None
