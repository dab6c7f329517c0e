"""The paper's analytic time scales and estimates (text around Eq. 6); SI units."""

from __future__ import annotations

import math

from .material import Material, require_nonnegative, require_positive


def twist_front_time(material: Material, distance: float) -> float:
    """T_theta^0 = distance / c_theta: an undamped zero-twist-stress front crossing distance [m] [s]."""
    return require_nonnegative("distance", distance, "m") / material.twist_wave_speed


def twist_diffusion_time(material: Material, distance: float) -> float:
    """T_theta^l = b l^2 / c_theta^2: the damped twist front crossing distance l [m] [s]."""
    length = require_nonnegative("distance", distance, "m")
    return material.twist_damping * length ** 2 / material.twist_wave_speed ** 2


def twist_dissipation_time(material: Material) -> float:
    """T_theta^diss = L / c_theta: twist has dissipated after this time [s] (for b near pi c_theta / L)."""
    return material.length / material.twist_wave_speed


def bending_wavenumber(min_fragment_length: float) -> float:
    """k_0 = 2 pi / lambda, the largest wavenumber the minimum fragment length allows [1/m]."""
    return 2.0 * math.pi / require_positive("min_fragment_length", min_fragment_length, "m")


def bending_group_speed(material: Material, wavenumber: float) -> float:
    """Group speed 2 k sqrt(EI / rho A) of flexural waves of wavenumber k [1/m] [m/s]."""
    return 2.0 * require_positive("wavenumber", wavenumber, "1/m") * material.bending_constant


def bending_packet_time(material: Material, min_fragment_length: float,
                        distance: float | None = None) -> float:
    """T_b^0 (distance = lambda, the default) or the bound T_k0^l (distance l) [s]: the time a
    bending wave packet at k_0 = 2 pi / lambda takes to travel the distance [m]."""
    distance = min_fragment_length if distance is None else distance
    speed = bending_group_speed(material, bending_wavenumber(min_fragment_length))
    return require_nonnegative("distance", distance, "m") / speed
