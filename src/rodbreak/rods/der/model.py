"""The discrete elastic rod behind the rod-model interface (rods.base.RodModel): its kernels for the
loop template, its containers, stable time step, split at a crack and the crack's starting moments."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..base import RodModel, StaticsKernels, register_rod_model
from .state import SAMPLES, STATE


class DiscreteElasticRod(RodModel):
    """The discrete elastic rod: velocity Verlet on vertex positions and edge twist angles, the
    twist damping split exactly around each step; inextensible in the limit EA -> inf, unshearable,
    no rotary inertia of bending (Euler-Bernoulli)."""

    name = "kirchhoff"
    description = "discrete elastic rod (Kirchhoff: unshearable, no rotary inertia of bending)"
    state = STATE
    samples = SAMPLES

    def kernels(self) -> dict[str, object]:
        """The loop template's names bound to kernels.loop and kernels.frames."""
        from . import kernels

        return {"prepare": kernels.prepare, "advance": kernels.verlet_step, "kinetic_energy": kernels.kinetic_energy,
                "joint_curvatures": kernels.joint_curvatures, "joint_measures": kernels.joint_measures,
                "state_is_bad": kernels.state_is_bad, "force_buffers": kernels.force_buffers,
                "joint_measures_at": kernels.joint_measures_at}

    def kernel_sources(self) -> tuple[Path, ...]:
        """The modules of rodbreak.rods.der.kernels."""
        from . import kernels

        return tuple(sorted(Path(kernels.__file__).parent.glob("*.py")))

    def containers(self, rod) -> tuple:
        """(Geometry, Inertia, Constants) of a Rod, its own arrays."""
        from . import kernels

        return kernels.geometry(rod), kernels.inertia(rod), kernels.constants(rod.material)

    def stable_time_step(self, rod) -> float:
        """Largest stable Verlet step [s]: min over edges of stretch h / c_E, twist h / c_theta,
        bending h^2 / (2 sqrt(EI / rho A)) (Material.stable_time_step of the shortest edge)."""
        return rod.material.stable_time_step(float(np.min(rod.rest_lengths[rod.link_on])))

    def stability_limit(self, material, n_elements: int) -> float:
        """Verlet stability limit [s] of N equal edges (resolution.stability_limit)."""
        from .resolution import stability_limit

        return stability_limit(material, n_elements)

    def resolve(self, material, min_fragment_length: float, n_elements="auto", dt: float | None = None,
                fracture_model=None, warn: bool = True):
        """resolution.resolve: N resolving the fracture model's filter wavelength and lambda, dt a
        safe fraction of the Verlet limit."""
        from .resolution import resolve

        return resolve(material, min_fragment_length, n_elements, dt, fracture_model, warn, stacklevel=4)

    def statics(self) -> StaticsKernels:
        """4 unknowns per vertex (x, y, z, and the twist of the edge that follows), bandwidth 10."""
        from . import kernels

        return StaticsKernels(kernels.DOF_PER_VERTEX, kernels.BANDWIDTH, kernels.update_frames,
                              kernels.internal_forces, kernels.assemble_hessian)

    def split(self, rod, vertex: int):
        """Rod.split_at: the vertex doubled, a gap link between the copies."""
        return rod.split_at(vertex)

    def joint_twist(self, rod, vertex: int) -> float:
        """The twist m_i = theta_i - theta_{i-1} + ref_twist_i of a joint [rad] (as kernels.joint_twist)."""
        return float(rod.twist[vertex] - rod.twist[vertex - 1] + rod.reference_twist[vertex])

    def crack_start(self, rod, vertex: int) -> np.ndarray:
        """The crack-start row of kernels.fracture (time slot 0): moments 2 EI kb / l and 2 GJ m / l
        [J], the joint's bending and twist energies EI |kb|^2 / l, GJ m^2 / l [J], l = lbar_{i-1} + lbar_i."""
        from . import kernels

        mat = rod.material
        vor = rod.rest_lengths[vertex - 1] + rod.rest_lengths[vertex]
        kb = rod.curvature_binormal[vertex]
        twist = self.joint_twist(rod, vertex)
        cb, ct = mat.bending_stiffness / vor, mat.twist_stiffness / vor
        moments = np.zeros(kernels.N_COH_REAL)
        moments[0:3] = 2.0 * cb * kb
        moments[kernels.COH_T0] = 2.0 * ct * twist
        moments[kernels.COH_EB0] = cb * float(kb @ kb)
        moments[kernels.COH_ET0] = ct * twist * twist
        return moments

    def joint_energy(self, rod, vertex: int) -> float:
        """Bending plus twist energy stored at one joint, EI |kb|^2 / l + GJ m^2 / l [J]."""
        mat = rod.material
        vor = rod.rest_lengths[vertex - 1] + rod.rest_lengths[vertex]
        kb2 = float(np.sum(rod.curvature_binormal[vertex] ** 2))
        m = self.joint_twist(rod, vertex)
        return float((mat.bending_stiffness * kb2 + mat.twist_stiffness * m * m) / vor)


KIRCHHOFF = register_rod_model(DiscreteElasticRod())
