"""Boundary conditions as small composable objects: clamped, hinged (rotary stage), pinned, free.

Each condition names a rod end ("start" = vertex 0, "end" = last vertex) and contributes
velocity constraints (rows v_i . n = speed) and, where it grips the twist, a rotary stage:
a frame at the end vertex turned by twist_angle (+ twist_rate t) about the end tangent,
measured from the stage axis, coupled to the end edge over half a Voronoi cell.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..rods.der.rod import Rod, unit

ENDS = ("start", "end")


def _check_end(end: str) -> str:
    """Validate an end name."""
    if end not in ENDS:
        raise ParameterError(f"end must be one of {ENDS}, got {end!r}")
    return end


def end_vertices(rod: Rod, end: str) -> tuple[int, int, int]:
    """(end vertex, its neighbour, the end edge) of the given end of the rod."""
    if _check_end(end) == "start":
        return 0, 1, 0
    m = rod.n_vertices
    return m - 1, m - 2, m - 2


@dataclass(frozen=True)
class Stage:
    """A rotary stage gripping the twist of edge `link`: angle(t) = angle + rate t about axis; sign +1 at a start."""

    link: int
    axis: np.ndarray
    angle: float
    rate: float
    sign: float


@dataclass(frozen=True)
class Constraint:
    """Velocity constraint v[vertex] . normal = speed (normal a unit vector)."""

    vertex: int
    normal: np.ndarray
    speed: float


def _fixed_vertex(vertex: int, velocity: np.ndarray) -> list[Constraint]:
    """All three components of a vertex prescribed."""
    return [Constraint(vertex, e, float(velocity @ e)) for e in np.eye(3)]


def _twist_stage(end, rod: Rod) -> list[Stage]:
    """The stage gripping the twist of an end's edge at end.twist_angle + end.twist_rate t about
    end.axis (a Pinned or Hinged end); none where twist_angle is None (the twist free)."""
    if end.twist_angle is None:
        return []
    _, _, link = end_vertices(rod, end.end)
    return [Stage(link, unit(end.axis), float(end.twist_angle), float(end.twist_rate),
                  1.0 if end.end == "start" else -1.0)]


@dataclass(frozen=True)
class Free:
    """A free end: no force, no moment, twist free."""

    end: str = "end"

    def constraints(self, rod: Rod) -> list[Constraint]:
        """No constraint."""
        _check_end(self.end)
        return []

    def stages(self, rod: Rod) -> list[Stage]:
        """No stage."""
        return []


@dataclass(frozen=True)
class Pinned:
    """End vertex held (or moved at `velocity` [m/s]); tangent free; twist free, or, with twist_angle
    (+ twist_rate t) [rad, rad/s], gripped by a rotary stage on the end edge, the angle measured from
    `axis` as for Clamped, the edge free to tilt (Greenhill's pinned end: on the straight rod its
    twisting moment acts along the fixed axis)."""

    end: str = "start"
    velocity: tuple = (0.0, 0.0, 0.0)
    twist_angle: float | None = None
    twist_rate: float = 0.0
    axis: tuple = (0.0, 0.0, 1.0)

    def constraints(self, rod: Rod) -> list[Constraint]:
        """The end vertex follows the prescribed velocity."""
        vertex, _, _ = end_vertices(rod, self.end)
        return _fixed_vertex(vertex, np.asarray(self.velocity, float))

    def stages(self, rod: Rod) -> list[Stage]:
        """No stage (twist free), unless twist_angle is given."""
        return _twist_stage(self, rod)


@dataclass(frozen=True)
class Hinged:
    """The experiments' end: held on a rotary stage that pivots about `axis` (normal to the bending
    plane). The end vertex is held (or moved at `velocity`), the end tangent may turn only in the
    plane normal to axis, and the twist is imposed as twist_angle + twist_rate t [rad, rad/s]
    (twist_angle=None leaves the twist free)."""

    end: str = "start"
    axis: tuple = (0.0, 0.0, 1.0)
    velocity: tuple = (0.0, 0.0, 0.0)
    twist_angle: float | None = 0.0
    twist_rate: float = 0.0

    def constraints(self, rod: Rod) -> list[Constraint]:
        """End vertex prescribed; the neighbour moves with it along the axis."""
        vertex, neighbour, _ = end_vertices(rod, self.end)
        velocity = np.asarray(self.velocity, float)
        axis = unit(self.axis)
        return _fixed_vertex(vertex, velocity) + [Constraint(neighbour, axis, float(velocity @ axis))]

    def stages(self, rod: Rod) -> list[Stage]:
        """The rotary stage, unless the twist is left free."""
        return _twist_stage(self, rod)


@dataclass(frozen=True)
class Clamped:
    """End vertex and its neighbour held (or moved together at `velocity`), the end frame turned to
    twist_angle + twist_rate t about the end tangent, measured from `axis`."""

    end: str = "start"
    axis: tuple = (0.0, 0.0, 1.0)
    velocity: tuple = (0.0, 0.0, 0.0)
    twist_angle: float = 0.0
    twist_rate: float = 0.0

    def constraints(self, rod: Rod) -> list[Constraint]:
        """Both vertices of the end edge prescribed."""
        vertex, neighbour, _ = end_vertices(rod, self.end)
        velocity = np.asarray(self.velocity, float)
        return _fixed_vertex(vertex, velocity) + _fixed_vertex(neighbour, velocity)

    def stages(self, rod: Rod) -> list[Stage]:
        """The clamp grips the twist."""
        _, _, link = end_vertices(rod, self.end)
        return [Stage(link, unit(self.axis), float(self.twist_angle), float(self.twist_rate),
                      1.0 if self.end == "start" else -1.0)]


@dataclass
class Assembled:
    """Boundary conditions as the arrays the compiled loop reads."""

    con_vertex: np.ndarray
    con_normal: np.ndarray
    con_speed: np.ndarray
    stage_link: np.ndarray
    stage_axis: np.ndarray
    stage_angle: np.ndarray
    stage_rate: np.ndarray
    stage_sign: np.ndarray
    conditions: tuple = field(default=())


def assemble(rod: Rod, conditions) -> Assembled:
    """Collect the constraint rows (orthonormalised per vertex) and stages of all conditions
    (an Assembled passes through)."""
    if isinstance(conditions, Assembled):
        return conditions
    conditions = tuple(conditions)
    ends = [c.end for c in conditions]
    for end in set(ends):
        if ends.count(end) > 1:
            raise ParameterError(f"boundary conditions: end {end!r} is given more than one condition")
    rows: dict[int, list[tuple[np.ndarray, float]]] = {}
    stages: list[Stage] = []
    for condition in conditions:
        for c in condition.constraints(rod):
            rows.setdefault(c.vertex, []).append((np.asarray(c.normal, float), c.speed))
        stages.extend(condition.stages(rod))
    con_vertex, con_normal, con_speed = [], [], []
    for vertex, items in sorted(rows.items()):
        # Gram-Schmidt so that projections do not interfere; dependent rows must agree in speed
        basis: list[tuple[np.ndarray, float]] = []
        for n, s in items:
            for b, sb in basis:
                proj = n @ b
                n, s = n - proj * b, s - proj * sb
            norm = np.linalg.norm(n)
            if norm > 1e-10:
                basis.append((n / norm, s / norm))
            elif abs(s) > 1e-12:
                raise ParameterError(f"boundary conditions prescribe conflicting velocities at vertex {vertex}")
        for n, s in basis:
            con_vertex.append(vertex)
            con_normal.append(n)
            con_speed.append(s)
    return Assembled(
        con_vertex=np.array(con_vertex, dtype=np.int64),
        con_normal=np.array(con_normal, dtype=float).reshape(-1, 3),
        con_speed=np.array(con_speed, dtype=float),
        stage_link=np.array([s.link for s in stages], dtype=np.int64),
        stage_axis=np.array([s.axis for s in stages], dtype=float).reshape(-1, 3),
        stage_angle=np.array([s.angle for s in stages], dtype=float),
        stage_rate=np.array([s.rate for s in stages], dtype=float),
        stage_sign=np.array([s.sign for s in stages], dtype=float),
        conditions=conditions)
