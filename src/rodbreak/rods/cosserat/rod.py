"""The discrete Cosserat rod: nodes, elements with director frames, and pieces after fracture."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from . import kernels
from ...errors import ParameterError
from ...model.material import Material
from ..topology import RodTopology
from ..der import kernels as der_kernels
from ..der.rod import check_elements, transported_frames, unit
from .state import STATE


@dataclass
class CosseratRod(RodTopology):
    """A Cosserat rod as a struct of arrays (M nodes, M - 1 links), SI units: its material and the
    fields of its state, declared once in rods.cosserat.state.STATE (positions, velocities (M, 3);
    directors d1, d2, d3 (M-1, 3), the rows of each element's Q; angular_velocity (M-1, 3) in the
    material frame [rad/s]; twist (M-1,) [rad], the accumulated rotation about d3; link_on,
    rest_lengths, frozen_vertex, frozen_link as the discrete elastic rod's; derived by
    update_frames: curvature_vector (M, 3), the joints' rotation vectors, and edge_lengths (M-1,))."""

    material: Material
    __annotations__.update(STATE.annotations())  # noqa: F821 (the class body's annotations)
    curvature_vector: np.ndarray = field(init=False, repr=False, compare=False)
    edge_lengths: np.ndarray = field(init=False, repr=False, compare=False)

    #: the rod model whose state this is (rods.rod_model)
    rod_model_name: ClassVar[str] = "cosserat"

    def __repr__(self) -> str:
        """Material, nodes, elements and pieces, without arrays."""
        n_pieces = int(np.count_nonzero(~self.link_on)) + 1
        return (f"CosseratRod({self.material.name}, L = {self.material.length * 100:.4g} cm, "
                f"r = {self.material.radius * 1e3:.3g} mm, {self.n_vertices} nodes, {self.n_elements} "
                f"elements in {n_pieces} piece{'s' if n_pieces != 1 else ''})")

    # --- construction -------------------------------------------------------------------
    @classmethod
    def straight(cls, material: Material, n_elements: int = 50, direction=(1.0, 0.0, 0.0),
                 normal=(0.0, 0.0, 1.0), origin=(0.0, 0.0, 0.0)) -> "CosseratRod":
        """A straight, untwisted, unstrained rod of material.length along direction, d1 = normal."""
        n_elements = check_elements(n_elements)
        direction = unit(direction)
        s = np.linspace(0.0, material.length, n_elements + 1)
        positions = np.asarray(origin, float)[None, :] + s[:, None] * direction[None, :]
        return cls.from_centerline(material, positions, normal=normal)

    @classmethod
    def from_centerline(cls, material: Material, positions, twist=None, normal=(0.0, 0.0, 1.0)) -> "CosseratRod":
        """A rod through the given nodes (M, 3), rest lengths L / (M - 1), unsheared (d3 along each
        element); d1 by space-parallel transport from the first element's (the given normal made
        orthogonal to it), turned about d3 by twist (M-1,) [rad] if given (which the twist field starts at)."""
        positions, tangents, d1 = transported_frames(positions, normal)
        n_links = tangents.shape[0]
        twist = np.zeros(n_links) if twist is None else np.array(twist, dtype=float).reshape(n_links)
        d2 = np.cross(tangents, d1)
        c, s = np.cos(twist)[:, None], np.sin(twist)[:, None]
        return cls.from_frames(material, positions, c * d1 + s * d2, -s * d1 + c * d2, twist=twist)

    @classmethod
    def from_frames(cls, material: Material, positions, d1, d2, velocities=None, angular_velocity=None,
                    twist=None) -> "CosseratRod":
        """A rod from its nodes (M, 3), directors d1, d2 (M-1, 3) (d3 = d1 x d2; orthonormalised),
        velocities (M, 3), angular velocities (M-1, 3) in the material frame, twist (M-1,); rest
        lengths L / (M - 1)."""
        positions = np.array(positions, dtype=float)
        n_links = positions.shape[0] - 1
        d1 = np.array(d1, dtype=float).reshape(n_links, 3)
        d1 /= np.linalg.norm(d1, axis=1)[:, None]
        d2 = np.array(d2, dtype=float).reshape(n_links, 3)
        d2 -= np.sum(d2 * d1, axis=1)[:, None] * d1
        d2 /= np.linalg.norm(d2, axis=1)[:, None]
        zeros = np.zeros((n_links, 3))
        rod = cls(material=material, positions=positions,
                  velocities=np.zeros_like(positions) if velocities is None else np.array(velocities, float),
                  d1=d1, d2=d2, d3=np.cross(d1, d2),
                  angular_velocity=zeros if angular_velocity is None else np.array(angular_velocity, float),
                  twist=np.zeros(n_links) if twist is None else np.array(twist, float).reshape(n_links),
                  link_on=np.ones(n_links, dtype=np.bool_),
                  rest_lengths=np.full(n_links, material.length / n_links),
                  frozen_vertex=np.zeros(n_links + 1, dtype=np.bool_),
                  frozen_link=np.zeros(n_links, dtype=np.bool_))
        rod.update_frames()
        return rod

    @classmethod
    def from_der(cls, rod) -> "CosseratRod":
        """The Cosserat rod of a discrete elastic rod's state: its vertices, velocities, gaps, rest
        lengths and frozen parts; the material frames of its edges as the directors (so unsheared);
        angular velocities from its twist rates and the turning of its tangents, t x (v_{j+1} - v_j) / |e_j|."""
        m1, m2 = rod.material_frames()
        t = rod.tangents
        turning = np.cross(t, np.diff(rod.velocities, axis=0)) / np.maximum(rod.edge_lengths, 1e-300)[:, None]
        omega = np.stack([np.sum(turning * m1, axis=1), np.sum(turning * m2, axis=1), rod.twist_rate], axis=1)
        omega[~rod.link_on] = 0.0
        twin = cls(material=rod.material, positions=rod.positions.copy(), velocities=rod.velocities.copy(),
                   d1=m1.copy(), d2=m2.copy(), d3=np.cross(m1, m2), angular_velocity=omega,
                   twist=rod.twist.copy(), link_on=rod.link_on.copy(), rest_lengths=rod.rest_lengths.copy(),
                   frozen_vertex=rod.frozen_vertex.copy(), frozen_link=rod.frozen_link.copy())
        twin.update_frames()
        return twin

    # --- sizes and pieces ---------------------------------------------------------------
    @property
    def link_inertia(self) -> np.ndarray:
        """Rotary inertia of each element about d1, d2, d3, rho h (I, I, J) (M-1, 3) [kg m^2] (0 at gaps)."""
        mat = self.material
        h = np.where(self.link_on, self.rest_lengths, 0.0)
        moments = np.array([mat.second_moment, mat.second_moment, mat.polar_moment])
        return mat.density * h[:, None] * moments[None, :]

    @property
    def twist_rate(self) -> np.ndarray:
        """The elements' turning rates as the generic code reads them beside link_inertia: the angular
        velocities (M-1, 3) [rad/s] themselves (0.5 sum link_inertia twist_rate^2 is the rotational energy)."""
        return self.angular_velocity

    def split_at(self, vertex: int) -> "CosseratRod":
        """A copy broken at a joint: the node doubled, a gap link between the copies (its directors
        those of the element after it, unused); both new ends free, mass and momentum shared."""
        i = int(vertex)
        if not (1 <= i < self.n_links and self.link_on[i - 1] and self.link_on[i]):
            raise ParameterError(f"vertex must be a joint of two elements (1..{self.n_links - 1}, not at a crack), "
                                 f"got {vertex!r}")
        rod = CosseratRod(
            material=self.material,
            positions=np.insert(self.positions, i + 1, self.positions[i], axis=0),
            velocities=np.insert(self.velocities, i + 1, self.velocities[i], axis=0),
            d1=np.insert(self.d1, i, self.d1[i], axis=0),
            d2=np.insert(self.d2, i, self.d2[i], axis=0),
            d3=np.insert(self.d3, i, self.d3[i], axis=0),
            angular_velocity=np.insert(self.angular_velocity, i, 0.0, axis=0),
            twist=np.insert(self.twist, i, 0.0),
            link_on=np.insert(self.link_on, i, False),
            rest_lengths=np.insert(self.rest_lengths, i, 0.0),
            frozen_vertex=np.insert(self.frozen_vertex, i + 1, self.frozen_vertex[i]),
            frozen_link=np.insert(self.frozen_link, i, False))
        rod.update_frames()
        return rod

    # --- frames and measures ------------------------------------------------------------
    def update_frames(self) -> None:
        """Recompute edge_lengths (M-1,) [m] and the joints' rotation vectors curvature_vector (M, 3)."""
        self.curvature_vector = np.zeros((self.n_vertices, 3))
        self.edge_lengths = np.zeros(self.n_links)
        kernels.update_geometry(self.geometry())

    def geometry(self) -> "kernels.Geometry":
        """The rod's configuration as the compiled code reads it (its own arrays; strains computed)."""
        geo = kernels.geometry(self)
        kernels.update_geometry(geo)
        return geo

    def inertia(self) -> "kernels.Inertia":
        """Velocities (its own arrays) and masses as the compiled code reads them."""
        return kernels.inertia(self)

    def measures(self, bc) -> tuple[np.ndarray, np.ndarray]:
        """Curvature [1/m] and twist density [rad/m] at each node (M,) under a kernel Boundary."""
        curvature, density = np.zeros(self.n_vertices), np.zeros(self.n_vertices)
        kernels.joint_measures(self.geometry(), bc, curvature, density)
        return curvature, density

    def curvature(self) -> np.ndarray:
        """Bending curvature |phi_1, phi_2| / D_i at each node (M,) [1/m] (zero at ends and cracks)."""
        return self.measures(der_kernels.stages_only(np.zeros(0), np.zeros((0, 3)), np.zeros(0), np.zeros(0)))[0]

    def strains(self) -> np.ndarray:
        """Shear and extension strains sigma of each element (M-1, 3) in its material frame."""
        return self.geometry().strain.copy()
