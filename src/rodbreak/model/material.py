"""Material constants of a uniform circular rod, in SI units, and derived quantities."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from ..errors import ParameterError, require_nonnegative, require_positive  # noqa: F401 (re-exported)


@dataclass(frozen=True)
class Material:
    """A uniform, naturally straight rod of circular cross-section; SI units throughout.

    length [m], radius [m], density [kg/m^3], youngs_modulus E [Pa], poisson_ratio nu
    (shear modulus mu = E / (2 (1 + nu))), twist_damping b [1/s] (the b of paper Eq. 1b),
    critical_stress sigma_c [Pa] and min_fragment_length lambda [m] for fracture
    (None when not set).
    """

    length: float
    radius: float
    density: float
    youngs_modulus: float
    poisson_ratio: float = 0.3
    twist_damping: float = 0.0
    critical_stress: float | None = None
    min_fragment_length: float | None = None
    name: str = field(default="custom", compare=False)

    def __post_init__(self) -> None:
        for attr, unit in (("length", "m"), ("radius", "m"), ("density", "kg/m^3"),
                           ("youngs_modulus", "Pa")):
            object.__setattr__(self, attr, require_positive(attr, getattr(self, attr), unit))
        nu = float(self.poisson_ratio)
        if not math.isfinite(nu) or not (-1.0 < nu <= 0.5):
            raise ParameterError(f"poisson_ratio must be in (-1, 0.5], got {nu!r}")
        object.__setattr__(self, "poisson_ratio", nu)
        object.__setattr__(self, "twist_damping",
                           require_nonnegative("twist_damping", self.twist_damping, "1/s"))
        if self.radius >= self.length / 2:
            raise ParameterError(
                f"radius must be < length / 2 = {self.length / 2:g} m for a rod, got {self.radius:g} m")
        if self.critical_stress is not None:
            object.__setattr__(self, "critical_stress",
                               require_positive("critical_stress", self.critical_stress, "Pa"))
        if self.min_fragment_length is not None:
            lam = require_nonnegative("min_fragment_length", self.min_fragment_length, "m")
            if lam >= self.length:
                raise ParameterError(
                    f"min_fragment_length must be in [0, length = {self.length:g} m), got {lam:g} m")
            object.__setattr__(self, "min_fragment_length", lam)

    @classmethod
    def from_shear_modulus(cls, length: float, radius: float, density: float,
                           youngs_modulus: float, shear_modulus: float, **kwargs) -> "Material":
        """Build a Material from E and mu [Pa] instead of E and nu."""
        mu = require_positive("shear_modulus", shear_modulus, "Pa")
        nu = require_positive("youngs_modulus", youngs_modulus, "Pa") / (2.0 * mu) - 1.0
        return cls(length, radius, density, youngs_modulus, nu, **kwargs)

    def with_(self, **changes) -> "Material":
        """A copy with some constants changed (validated again)."""
        return replace(self, **changes)

    @property
    def shear_modulus(self) -> float:
        """mu = E / (2 (1 + nu)) [Pa]."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def area(self) -> float:
        """Cross-section area A = pi r^2 [m^2]."""
        return math.pi * self.radius ** 2

    @property
    def second_moment(self) -> float:
        """Area moment of inertia I = pi r^4 / 4 [m^4]."""
        return math.pi * self.radius ** 4 / 4.0

    @property
    def polar_moment(self) -> float:
        """Polar (twist) moment J = 2 I = pi r^4 / 2 [m^4]."""
        return 2.0 * self.second_moment

    @property
    def bending_stiffness(self) -> float:
        """EI [N m^2]."""
        return self.youngs_modulus * self.second_moment

    @property
    def twist_stiffness(self) -> float:
        """mu J [N m^2]."""
        return self.shear_modulus * self.polar_moment

    @property
    def stretch_stiffness(self) -> float:
        """EA [N]."""
        return self.youngs_modulus * self.area

    @property
    def stiffnesses(self) -> tuple[float, float, float]:
        """(EA [N], EI [N m^2], GJ [N m^2]), in the order the compiled kernels take them."""
        return (self.stretch_stiffness, self.bending_stiffness, self.twist_stiffness)

    @property
    def mass_per_length(self) -> float:
        """rho A [kg/m]."""
        return self.density * self.area

    @property
    def mass(self) -> float:
        """Total mass rho A L [kg]."""
        return self.mass_per_length * self.length

    @property
    def twist_wave_speed(self) -> float:
        """c_theta = sqrt(mu / rho) [m/s]."""
        return math.sqrt(self.shear_modulus / self.density)

    @property
    def axial_wave_speed(self) -> float:
        """sqrt(E / rho) [m/s]."""
        return math.sqrt(self.youngs_modulus / self.density)

    @property
    def rayleigh_wave_speed(self) -> float:
        """Rayleigh surface-wave speed c_R ~ c_s (0.862 + 1.14 nu) / (1 + nu) [m/s] (Viktorov's approximation)."""
        nu = self.poisson_ratio
        return self.twist_wave_speed * (0.862 + 1.14 * nu) / (1.0 + nu)

    @property
    def bending_constant(self) -> float:
        """sqrt(EI / (rho A)) [m^2/s]; bending waves obey omega = k^2 times this."""
        return math.sqrt(self.bending_stiffness / self.mass_per_length)

    def stable_time_step(self, edge_length: float) -> float:
        """Verlet stability limit [s] for edges of edge_length [m]: min of h / c_E, h / c_theta, h^2 / (2 sqrt(EI / rho A))."""
        h = edge_length
        return min(h / self.axial_wave_speed, h / self.twist_wave_speed, h * h / (2.0 * self.bending_constant))

    @property
    def critical_twist_damping(self) -> float:
        """b at which the fundamental twist mode of the whole rod is critically damped: pi c_theta / L [1/s]."""
        return math.pi * self.twist_wave_speed / self.length

    def bending_mode_frequency(self, n: int) -> float:
        """Angular frequency of the n-th bending mode of a pinned-pinned rod [rad/s]."""
        return (n * math.pi / self.length) ** 2 * self.bending_constant

    def twist_mode_frequency(self, n: int) -> float:
        """Angular frequency of the n-th undamped twist mode with both ends held (or both free) [rad/s]."""
        return n * math.pi * self.twist_wave_speed / self.length

    def summary(self) -> dict:
        """Constants and derived quantities as a flat dict of floats (SI)."""
        return {
            "name": self.name, "length_m": self.length, "radius_m": self.radius,
            "density_kg_m3": self.density, "youngs_modulus_pa": self.youngs_modulus,
            "poisson_ratio": self.poisson_ratio, "shear_modulus_pa": self.shear_modulus,
            "twist_damping_per_s": self.twist_damping,
            "critical_stress_pa": self.critical_stress,
            "min_fragment_length_m": self.min_fragment_length,
            "area_m2": self.area, "second_moment_m4": self.second_moment,
            "polar_moment_m4": self.polar_moment,
            "twist_wave_speed_m_s": self.twist_wave_speed,
            "bending_constant_m2_s": self.bending_constant,
        }


def spaghetti(**changes) -> Material:
    """The paper's dry spaghetti (Barilla no. 3): L = 24 cm, 2r = 1.4 mm, rho = 1.5 g/cm^3,
    E = 3.8 GPa, nu = 0.3, b = 1.68e4 1/s (about 1.3 times the critical pi c_theta / L, as in
    the authors' code), sigma_c = 1.9e7 Pa (fitted with Eq. 2), lambda = 3 cm (paper, at 3 mm/s).
    """
    base = Material(length=0.24, radius=0.7e-3, density=1500.0, youngs_modulus=3.8e9,
                    poisson_ratio=0.3, twist_damping=1.68e4, critical_stress=1.9e7,
                    min_fragment_length=0.03, name="spaghetti")
    return base.with_(**changes) if changes else base


PRESETS = {"spaghetti": spaghetti}


def preset(name: str, **changes) -> Material:
    """Look up a material preset by name (e.g. 'spaghetti'), with optional changes."""
    try:
        factory = PRESETS[name]
    except KeyError:
        raise ParameterError(f"material must be one of {sorted(PRESETS)}, got {name!r}") from None
    return factory(**changes)
