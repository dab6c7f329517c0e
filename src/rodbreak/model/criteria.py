"""The stress criteria as one table (paper Eqs. 2-5): each criterion's stress in terms of a rod
model's joint measures, compiled; its inverse (the critical curvature kappa_c at a twist density,
Eq. 3, and the yield twist density of pure torsion); its axis label and its equation.

Everything that names a criterion reads this table: the compiled fracture rule (solvers.compiled
binds each criterion's kernel to a slot of the stress dispatch, by its position here), the
stress profiles and critical curves (fracture), the figures' labels, the command line's help.
A criterion defined anywhere joins with register_criterion: its stress function (plain Python
that numba can compile) is compiled into the time loop the next time one is built. The table
itself imports no numba, so that the command line's help can read it at once.

The measures a criterion sees are the model's (RodModel.measures): for the rod models here the
squared curvature of the centre line kappa^2 [1/m^2] and the twist density tw = theta' [rad/m];
with E Young's and mu the shear modulus [Pa] and r the radius [m]. The factors are kept exactly
as printed in the paper, because sigma_c = 1.9e7 Pa was fitted with the printed Eq. 2:

  "paper"     (Eq. 2):  sigma^2 = E^2 r^2 kappa^2 / 4 + mu^2 r^2 tw^2 / 2
  "von_mises" (Eq. 4):  sigma^2 = E^2 r^2 kappa^2 / 4 + 3/4 mu^2 r^2 tw^2
  "principal" (Eq. 5):  sigma^2 = mu^2 r^2 tw^2 + E^2 r^2 kappa^2
                                  + E r^2 kappa sqrt(E^2 kappa^2 + 2 mu^2 tw^2)

Notes on the printed factors. At zero twist Eq. 5 gives sigma = sqrt(2) E r kappa, while Eq. 2
gives E r kappa / 2, a ratio 2 sqrt(2) = 2.83, consistent with the paper's fitted
sigma_c^P = 5.3e7 Pa against sigma_c = 1.9e7 Pa (ratio 2.79). Eq. 5 is exactly the largest
principal stress of the surface stress state (normal s_b, shear t = mu r tw) with
s_b = sqrt(2) E r kappa, i.e. with the bending stress sqrt(2) times E r kappa. Likewise the
cross-section average (1 / (2 pi r^2)) int tr(S^T S) dA that defines Eq. 2 gives
E^2 r^2 kappa^2 / 8 for the bending term (the twist term mu^2 r^2 tw^2 / 2 agrees): the printed
bending terms of Eqs. 2 and 4 are twice that. All three printed forms thus share the same
bending scale, and rodbreak keeps them as printed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from ..errors import ParameterError

#: slots of the compiled stress dispatch (solvers.loop_template.stress_squared): criteria a table may hold
MAX_CRITERIA = 8


def paper_stress_squared(kappa2, tw, E, mu, r):
    """Eq. 2 squared [Pa^2] for kappa^2 [1/m^2] and tw [rad/m]."""
    return r * r * (0.25 * (E * E * kappa2) + 0.5 * (mu * mu * tw * tw))


def von_mises_stress_squared(kappa2, tw, E, mu, r):
    """Eq. 4 squared [Pa^2] for kappa^2 [1/m^2] and tw [rad/m]."""
    return r * r * (0.25 * (E * E * kappa2) + 0.75 * (mu * mu * tw * tw))


def principal_stress_squared(kappa2, tw, E, mu, r):
    """Eq. 5 as printed, squared [Pa^2], for kappa^2 [1/m^2] and tw [rad/m]."""
    a2 = E * E * kappa2
    b2 = mu * mu * tw * tw
    return r * r * (b2 + a2 + math.sqrt(a2) * math.sqrt(a2 + 2.0 * b2))


def _quadratic_kappa_c(rest: float, sigma_c: float, E: float, mu: float, r: float) -> float:
    """kappa_c of sigma^2 = E^2 r^2 kappa^2 / 4 + (twist-only stress)^2 (Eqs. 2 and 4): from sigma_c^2
    minus the twist-only part (rest [Pa^2], computed by the caller without cancellation)."""
    return 2.0 * math.sqrt(rest) / (E * r)


def _principal_kappa_c(rest: float, sigma_c: float, E: float, mu: float, r: float) -> float:
    """kappa_c of Eq. 5: with S = sigma_c^2 / r^2 - mu^2 tw^2, (E kappa)^2 = S^2 / (2 sigma_c^2 / r^2)."""
    return rest / (math.sqrt(2.0) * E * r * sigma_c)


@dataclass(frozen=True)
class Criterion:
    """One stress criterion: name, stress_squared(kappa2, tw, E, mu, r) [Pa^2] (plain Python that numba
    compiles: solvers.compiled compiles it into the loop, inline), the twist-only stress factor (sigma = mu r tw / yield_factor in pure
    torsion), its inverse kappa_c(rest, sigma_c, E, mu, r) [1/m] where rest = sigma_c^2 minus the
    twist-only stress squared [Pa^2] (None: solved numerically with scipy), the axis label's
    quantity and description, the equation, and whether the shear strain of a shear-deformable
    rod enters (False for all three: they are written in curvature and twist)."""

    name: str
    stress_squared: Callable
    yield_factor: float
    kappa_c: Callable[[float, float, float, float, float], float] | None
    quantity: str
    description: str
    equation: str
    shear_enters: bool = False


#: the criteria, in the order of their codes (the position in this table)
_TABLE: dict[str, Criterion] = {}


def register_criterion(criterion: Criterion) -> Criterion:
    """Add a criterion to the table (its code: the next free one); ParameterError if the name is
    taken by another criterion or the table is full (MAX_CRITERIA). Returns it."""
    if not isinstance(criterion, Criterion):
        raise ParameterError(f"criterion must be a rodbreak Criterion, got {type(criterion).__name__}")
    if not criterion.name.isidentifier():
        raise ParameterError(f"criterion name must be an identifier (letters, digits, _), got {criterion.name!r}")
    known = _TABLE.get(criterion.name)
    if known is not None and known != criterion:
        raise ParameterError(f"criterion {criterion.name!r} is registered already (with another definition)")
    if known is None and len(_TABLE) >= MAX_CRITERIA:
        raise ParameterError(f"at most {MAX_CRITERIA} criteria can be registered (the compiled dispatch's slots)")
    if not criterion.yield_factor > 0.0:
        raise ParameterError(f"yield_factor must be > 0, got {criterion.yield_factor!r}")
    _TABLE[criterion.name] = criterion
    return criterion


def unregister_criterion(name: str) -> None:
    """Remove a criterion registered after the three of the paper (ParameterError for those)."""
    if name in BUILT_IN:
        raise ParameterError(f"criterion {name!r} is one of the paper's and stays registered")
    _TABLE.pop(name, None)


def criteria() -> tuple[Criterion, ...]:
    """The criteria in the order of their codes."""
    return tuple(_TABLE.values())


def criterion_names() -> tuple[str, ...]:
    """The criteria's names in the order of their codes."""
    return tuple(_TABLE)


def criterion_code(name: str | int) -> int:
    """Integer code of a criterion name; a valid code passes through."""
    names = criterion_names()
    if isinstance(name, int) and not isinstance(name, bool) and 0 <= name < len(names):
        return int(name)
    if hasattr(name, "__index__") and not isinstance(name, (bool, str)) and 0 <= int(name) < len(names):
        return int(name)
    if isinstance(name, str) and name in _TABLE:
        return names.index(name)
    raise ParameterError(f"criterion must be one of {list(names)} (or a code 0-{len(names) - 1}), got {name!r}")


def criterion(name: str | int) -> Criterion:
    """The Criterion of a name or code."""
    return criteria()[criterion_code(name)]


def criterion_name(name: str | int) -> str:
    """The name of a criterion given by name or code."""
    return criterion(name).name


def criteria_help(equations: bool = True) -> str:
    """The criteria for a command's help: 'paper (Eq. 2), von_mises (Eq. 4) or principal (Eq. 5)'
    (equations=False: 'paper, von_mises or principal')."""
    parts = [f"{c.name} ({c.description.split(', ')[-1]})" if equations else c.name for c in criteria()]
    return parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " or " + parts[-1]


register_criterion(Criterion("paper", paper_stress_squared, math.sqrt(2.0), _quadratic_kappa_c,
                             "effective stress σ", "paper criterion, Eq. 2",
                             "σ² = E² r² κ² / 4 + μ² r² θ'² / 2"))
register_criterion(Criterion("von_mises", von_mises_stress_squared, 2.0 / math.sqrt(3.0), _quadratic_kappa_c,
                             "von Mises stress σ", "cross-section, Eq. 4",
                             "σ² = E² r² κ² / 4 + 3 μ² r² θ'² / 4"))
register_criterion(Criterion("principal", principal_stress_squared, 1.0, _principal_kappa_c,
                             "max principal stress σ", "rod surface, Eq. 5",
                             "σ² = μ² r² θ'² + E² r² κ² + E r² κ √(E² κ² + 2 μ² θ'²)"))

#: the paper's criteria, always the first three codes
BUILT_IN = ("paper", "von_mises", "principal")
