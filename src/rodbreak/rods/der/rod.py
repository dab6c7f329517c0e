"""The discrete rod: vertices, edges, reference and material frames, and pieces after fracture."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from . import kernels
from ...errors import ParameterError
from ...model.material import Material
from ..topology import RodTopology
from .state import STATE


def unit(vector) -> np.ndarray:
    """The 3-vector scaled to length 1 (ParameterError if it is zero)."""
    vector = np.asarray(vector, dtype=float).reshape(3)
    norm = np.linalg.norm(vector)
    if not np.isfinite(norm) or norm == 0.0:
        raise ParameterError(f"direction vectors must be finite and non-zero, got {vector.tolist()}")
    return vector / norm


def normal_to(tangent: np.ndarray, hint: np.ndarray) -> np.ndarray:
    """A unit vector normal to the unit tangent, as close as possible to hint (3,)."""
    u = hint - np.dot(hint, tangent) * tangent
    if np.linalg.norm(u) < 1e-8:
        u = np.cross(tangent, [1.0, 0.0, 0.0])
        if np.linalg.norm(u) < 1e-8:
            u = np.cross(tangent, [0.0, 1.0, 0.0])
    return u / np.linalg.norm(u)


@dataclass
class Rod(RodTopology):
    """A discrete elastic rod as a struct of arrays (M vertices, M - 1 links), SI units: its material
    and the fields of its state, declared once in rods.der.state.STATE (positions, velocities
    (M, 3) [m, m/s]; twist, twist_rate (M-1,) [rad, rad/s] material-frame angles of the edges
    against the reference frames d1 (M-1, 3); tangents (M-1, 3); link_on (M-1,) False where a
    fracture left a gap; rest_lengths (M-1,) [m]; reference_twist (M,) [rad]; frozen_vertex (M,),
    frozen_link (M-1,) for fragments held still; derived by update_frames: curvature_binormal
    (M, 3) and edge_lengths (M-1,) [m])."""

    material: Material
    __annotations__.update(STATE.annotations())  # noqa: F821 (the class body's annotations)
    curvature_binormal: np.ndarray = field(init=False, repr=False, compare=False)
    edge_lengths: np.ndarray = field(init=False, repr=False, compare=False)

    #: the rod model whose state this is (rods.rod_model)
    rod_model_name: ClassVar[str] = "kirchhoff"

    def __repr__(self) -> str:
        """Material, vertices, elements, pieces, end-to-end distance and frozen vertices, without arrays."""
        n_pieces = int(np.count_nonzero(~self.link_on)) + 1
        chord = float(np.linalg.norm(self.positions[-1] - self.positions[0]))
        frozen = int(np.count_nonzero(self.frozen_vertex))
        return (f"Rod({self.material.name}, L = {self.material.length * 100:.4g} cm, "
                f"r = {self.material.radius * 1e3:.3g} mm, {self.n_vertices} vertices, {self.n_elements} "
                f"elements in {n_pieces} piece{'s' if n_pieces != 1 else ''}, end to end "
                f"{chord * 100:.4g} cm" + (f", {frozen} frozen vertices" if frozen else "") + ")")

    # --- construction -------------------------------------------------------------------
    @classmethod
    def straight(cls, material: Material, n_elements: int = 50, direction=(1.0, 0.0, 0.0),
                 normal=(0.0, 0.0, 1.0), origin=(0.0, 0.0, 0.0)) -> "Rod":
        """A straight, untwisted rod of material.length along direction, d1 = normal."""
        n_elements = check_elements(n_elements)
        direction = unit(direction)
        s = np.linspace(0.0, material.length, n_elements + 1)
        positions = np.asarray(origin, float)[None, :] + s[:, None] * direction[None, :]
        return cls.from_centerline(material, positions, normal=normal)

    @classmethod
    def from_tangent_angles(cls, material: Material, tangent_angle, twist=None) -> "Rod":
        """A planar rod in the x-y plane from the angle of each edge to the x axis (N,) [rad],
        every edge at its rest length L / N, starting at the origin."""
        angle = np.asarray(tangent_angle, dtype=float).ravel()
        h = material.length / check_elements(angle.size)
        edges = h * np.stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)], axis=1)
        positions = np.vstack([np.zeros(3), np.cumsum(edges, axis=0)])
        return cls.from_centerline(material, positions, twist=twist)

    @classmethod
    def from_centerline(cls, material: Material, positions, twist=None,
                        normal=(0.0, 0.0, 1.0)) -> "Rod":
        """A rod through the given vertices (M, 3); rest lengths L / (M - 1); frames by space-parallel
        transport from the first edge, whose d1 is the given normal made orthogonal to it."""
        positions, tangents, d1 = transported_frames(positions, normal)
        n_links = tangents.shape[0]
        twist = np.zeros(n_links) if twist is None else np.array(twist, dtype=float).reshape(n_links)
        rod = cls(material=material, positions=positions, velocities=np.zeros_like(positions),
                  twist=twist, twist_rate=np.zeros(n_links), d1=d1, tangents=tangents,
                  link_on=np.ones(n_links, dtype=np.bool_),
                  rest_lengths=np.full(n_links, material.length / n_links),
                  reference_twist=np.zeros(n_links + 1),
                  frozen_vertex=np.zeros(n_links + 1, dtype=np.bool_),
                  frozen_link=np.zeros(n_links, dtype=np.bool_))
        rod.update_frames()
        return rod

    # --- derived geometry ---------------------------------------------------------------
    @property
    def link_inertia(self) -> np.ndarray:
        """Polar moment of inertia of each edge about its axis, rho J lbar (M-1,) [kg m^2]."""
        return self.material.density * self.material.polar_moment * self.rest_lengths

    def split_at(self, vertex: int) -> "Rod":
        """A copy of the rod broken at a joint: the vertex is doubled, a gap link put between the
        copies; both new ends are free, mass and momentum are shared by the two sides."""
        i = int(vertex)
        if not (1 <= i < self.n_links and self.link_on[i - 1] and self.link_on[i]):
            raise ParameterError(f"vertex must be a joint of two edges (1..{self.n_links - 1}, not at a crack), got {vertex!r}")
        rod = Rod(
            material=self.material,
            positions=np.insert(self.positions, i + 1, self.positions[i], axis=0),
            velocities=np.insert(self.velocities, i + 1, self.velocities[i], axis=0),
            twist=np.insert(self.twist, i, 0.0),
            twist_rate=np.insert(self.twist_rate, i, 0.0),
            d1=np.insert(self.d1, i, self.d1[i], axis=0),
            tangents=np.insert(self.tangents, i, self.tangents[i], axis=0),
            link_on=np.insert(self.link_on, i, False),
            rest_lengths=np.insert(self.rest_lengths, i, 0.0),
            reference_twist=np.insert(self.reference_twist, i + 1, 0.0),
            frozen_vertex=np.insert(self.frozen_vertex, i + 1, self.frozen_vertex[i]),
            frozen_link=np.insert(self.frozen_link, i, False))
        rod.reference_twist[i] = 0.0
        rod.update_frames()
        return rod

    # --- frames and measures ------------------------------------------------------------
    def update_frames(self) -> None:
        """Recompute tangents, time-parallel-transported d1, edge_lengths (M-1,) [m], curvature
        binormals curvature_binormal (M, 3) (zero at ends and cracks) and reference twist."""
        self.curvature_binormal = np.zeros((self.n_vertices, 3))
        self.edge_lengths = np.zeros(self.n_links)
        kernels.update_frames(self.geometry())

    def geometry(self) -> "kernels.Geometry":
        """The rod's configuration as the compiled code reads it (its own arrays, not copies)."""
        return kernels.geometry(self)

    def inertia(self) -> "kernels.Inertia":
        """Velocities (its own arrays) and masses as the compiled code reads them."""
        return kernels.inertia(self)

    def curvature(self) -> np.ndarray:
        """Curvature 2 |kb| / (lbar_{i-1} + lbar_i) at each vertex (M,) [1/m] (zero at ends and cracks)."""
        curvature, density = np.zeros(self.n_vertices), np.zeros(self.n_vertices)
        kernels.joint_measures(self.geometry(), kernels.stages_only(np.zeros(0), np.zeros((0, 3)),
                                                                    np.zeros(0), np.zeros(0)),
                               curvature, density)
        return curvature

    def material_frames(self) -> tuple[np.ndarray, np.ndarray]:
        """Material directors m1, m2 of every edge (M-1, 3) each."""
        d2 = np.cross(self.tangents, self.d1)
        c, s = np.cos(self.twist)[:, None], np.sin(self.twist)[:, None]
        return c * self.d1 + s * d2, -s * self.d1 + c * d2


def transported_frames(positions, normal=(0.0, 0.0, 1.0)
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(positions (M, 3), unit tangents (M-1, 3), d1 (M-1, 3)) of a centreline through the given
    points, checked (ParameterError: shape, finite, no repeated point), d1 by space-parallel
    transport from the first edge's, the given normal made orthogonal to it."""
    positions = np.array(positions, dtype=float)
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise ParameterError(f"positions must have shape (M, 3), got {positions.shape}")
    check_elements(positions.shape[0] - 1)
    if not np.all(np.isfinite(positions)):
        raise ParameterError("positions must be finite")
    edges = np.diff(positions, axis=0)
    lengths = np.linalg.norm(edges, axis=1)
    if np.any(lengths <= 0.0):
        raise ParameterError("positions must not repeat a vertex (zero-length edge)")
    tangents = edges / lengths[:, None]
    d1 = np.empty_like(tangents)
    d1[0] = normal_to(tangents[0], unit(normal))
    for j in range(1, tangents.shape[0]):
        u = np.array(kernels.transport(*d1[j - 1], *tangents[j - 1], *tangents[j]))
        d1[j] = normal_to(tangents[j], u)
    return positions, tangents, d1


def check_elements(n_elements: int) -> int:
    """Validate the number of elements (>= 2, i.e. at least 3 vertices)."""
    if int(n_elements) != n_elements or n_elements < 2:
        raise ParameterError(f"n_elements must be an integer >= 2 (at least 3 vertices), got {n_elements!r}")
    return int(n_elements)
