"""The Cosserat rod behind the rod-model interface (rods.base.RodModel): its kernels for the loop
template, containers, stable time step and automatic resolution, split at a crack and the crack's
starting moments.

Stable time step. Linearised about the straight rod, the step is velocity Verlet for M x'' = -K x;
it is stable for dt < 2 / sqrt(lambda_max(M^-1 K)). Gershgorin's bound on M^-1/2 K M^-1/2, row of an
element's bending rotation (the largest): the joints give 4 E / (rho h^2), the shear spring
alpha G A / (rho I) = 4 alpha G / (rho r^2), its coupling to the two nodes 4 alpha G / (rho h r)
(5 at a free end's half-mass node); the other rows (stretch 4 E / (rho h^2), shear of the nodes,
twist 4 G / (rho h^2)) are smaller. So

    dt < 1 / sqrt(c_E^2 / h^2 + alpha c_s^2 / r^2 + 1.25 alpha c_s^2 / (h r)),

h / c_E for h << r (the waves' speeds are bounded: the limit falls like h, not h^2 as the discrete
elastic rod's) and r / (sqrt(alpha) c_s) for h >> r, the rotary (shear) mode of one element, which
does not depend on the mesh.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from . import kernels
from ..base import RodModel, StaticsKernels, register_rod_model
from ..der import kernels as der_kernels
from ..der.kernels import COH_EB0, COH_ET0, COH_T0, N_COH_REAL
from .state import SAMPLES, STATE


def stability_limit_of(material, edge_length: float) -> float:
    """The Verlet stability limit [s] of elements of edge_length [m] (the module's bound)."""
    alpha = kernels.shear_coefficient(material.poisson_ratio)
    h, r = edge_length, material.radius
    ce2 = material.youngs_modulus / material.density
    cs2 = alpha * material.shear_modulus / material.density
    return 1.0 / math.sqrt(ce2 / (h * h) + cs2 / (r * r) + 1.25 * cs2 / (h * r))


class CosseratRodModel(RodModel):
    """The Cosserat rod: shear and extension strains, bending and twist curvatures at the joints,
    rotary inertia of all three axes; Lie-group velocity Verlet, the twist damping split exactly
    around each step."""

    has_statics = False  # its loaded states are the discrete elastic rod's, taken over (adopt)

    name = "cosserat"
    description = "Cosserat rod (Simo-Reissner: shear, extension, rotary inertia of all axes)"
    state = STATE
    samples = SAMPLES

    @property
    def rod_class(self) -> type:
        """The class of this model's rods (CosseratRod), for files that rebuild one."""
        from .rod import CosseratRod

        return CosseratRod

    def kernels(self) -> dict[str, object]:
        """The loop template's names bound to kernels.loop and kernels.frames."""
        return {"prepare": kernels.prepare, "advance": kernels.advance, "kinetic_energy": kernels.kinetic_energy,
                "joint_curvatures": kernels.joint_curvatures, "joint_measures": kernels.joint_measures,
                "state_is_bad": kernels.state_is_bad, "force_buffers": kernels.force_buffers,
                "joint_measures_at": kernels.joint_measures_at}

    def kernel_sources(self) -> tuple[Path, ...]:
        """The modules of rodbreak.rods.cosserat.kernels and the discrete elastic rod's kernels it calls."""
        own = sorted(Path(kernels.__file__).parent.glob("*.py"))
        return tuple(own + sorted(Path(der_kernels.__file__).parent.glob("*.py")))

    def containers(self, rod) -> tuple:
        """(Geometry, Inertia, Constants) of a CosseratRod, its own arrays."""
        return rod.geometry(), kernels.inertia(rod), kernels.constants(rod.material)

    def stable_time_step(self, rod) -> float:
        """The stability limit [s] of the rod's shortest element (stability_limit_of)."""
        return stability_limit_of(rod.material, float(np.min(rod.rest_lengths[rod.link_on])))

    def stability_limit(self, material, n_elements: int) -> float:
        """The stability limit [s] of N equal elements."""
        return stability_limit_of(material, material.length / n_elements)

    def resolve(self, material, min_fragment_length: float, n_elements="auto", dt: float | None = None,
                fracture_model=None, warn: bool = True):
        """The discrete elastic rod's mesh rule (resolution.auto_elements: the filter wavelength and
        lambda resolved); dt DT_SAFETY times this model's limit, at most 1 us (the paper model: 1 us
        where stable)."""
        from ..der.resolution import resolve

        return resolve(material, min_fragment_length, n_elements, dt, fracture_model, warn, stacklevel=4,
                       limit_of=self.stability_limit)

    def adopt(self, rod, boundary):
        """A discrete elastic rod's state as a Cosserat rod (CosseratRod.from_der: its shape, frames
        and motion), its shape relaxed to the Cosserat equilibrium nearest it under the boundary
        conditions held still (the two differ by the shear the Cosserat rod takes: relax with
        ADOPT_DAMPING, which settles the shear and short bending modes the difference rings, in
        ADOPT_STEPS steps); the motion the rod had is then given back. A Cosserat rod passes through."""
        if rod.model is self:
            return rod
        from .rod import CosseratRod

        if rod.model.name != "kirchhoff":
            return super().adopt(rod, boundary)
        moving = CosseratRod.from_der(rod)
        mat = moving.material
        rate = ADOPT_DAMPING * math.sqrt(kernels.shear_coefficient(mat.poisson_ratio) * mat.shear_modulus
                                         * mat.area / (mat.density * mat.second_moment))
        settled, _ = relax(moving, still(moving, boundary), rate=rate, steps=ADOPT_STEPS)
        settled.velocities[...] = moving.velocities
        settled.angular_velocity[...] = moving.angular_velocity
        return settled

    def statics(self) -> StaticsKernels:
        """Not yet: the Cosserat rod has dynamics only (dynamic relaxation: relax)."""
        raise NotImplementedError("the cosserat rod model has no statics yet (Newton on its energy): build the "
                                  "loaded state with the kirchhoff model and convert it (CosseratRod.from_der), "
                                  "or relax it dynamically (rodbreak.rods.cosserat.model.relax)")

    def split(self, rod, vertex: int):
        """CosseratRod.split_at: the node doubled, a gap link between the copies."""
        return rod.split_at(vertex)

    def crack_start(self, rod, vertex: int) -> np.ndarray:
        """The crack-start row (kernels.fracture; time slot 0): m0 = EI (phi_1, phi_2) / D, T0 = GJ phi_3 / D
        [N m], the joint's bending and twist energies EI |phi_b|^2 / 2D, GJ phi_3^2 / 2D [J]."""
        mat = rod.material
        w = 2.0 / (rod.rest_lengths[vertex - 1] + rod.rest_lengths[vertex])
        phi = rod.curvature_vector[vertex]
        ei, gj = mat.bending_stiffness, mat.twist_stiffness
        moments = np.zeros(N_COH_REAL)
        moments[0:2] = ei * w * phi[0:2]
        moments[COH_T0] = gj * w * phi[2]
        moments[COH_EB0] = 0.5 * ei * w * float(phi[0:2] @ phi[0:2])
        moments[COH_ET0] = 0.5 * gj * w * phi[2] ** 2
        return moments

    def joint_energy(self, rod, vertex: int) -> float:
        """Bending plus twist energy stored at one joint, phi . B phi / 2D [J]."""
        row = self.crack_start(rod, vertex)
        return float(row[COH_EB0] + row[COH_ET0])

    def joint_measures(self, rod, bc) -> tuple[np.ndarray, np.ndarray]:
        """Curvature [1/m] and twist density [rad/m] at each node (M,) under assembled boundary conditions."""
        return rod.measures(der_kernels.boundary(bc))


#: adopt's damping rate, a fraction of the shear branch's cut-off sqrt(alpha G A / rho I), and its steps
ADOPT_DAMPING = 0.1
ADOPT_STEPS = 4000


def still(rod, boundary):
    """The assembled boundary conditions of a rod with their prescribed speeds and stage rates set to 0."""
    from ...model.boundary import assemble

    bc = assemble(rod, boundary)
    return replace(bc, con_speed=np.zeros_like(bc.con_speed), stage_rate=np.zeros_like(bc.stage_rate))


def relax(rod, boundary=(), load=None, *, rate: float | None = None, decades: float = 16.0,
          steps: int | None = None):
    """The rod (copied) relaxed to rest under its boundary conditions and dead nodal loads load (M, 3)
    [N] by a mass-proportional damping at rate [1/s] (kernels.relax; default 1.5 times the
    cantilever's lowest Euler-Bernoulli rate 3.516 sqrt(EI / rho A) / L^2: near critical for the softest
    mode, every mode then decays at about rate / 2) for as many steps as take the slowest by
    `decades` decades (or `steps` steps); returns (rod, the kinetic energy left [J]). The
    equilibrium does not depend on the inertias, so the relaxation raises the elements' rotary
    inertias to at least rho A h^3 / 12 (I) and twice that (J): the rotary modes then no longer set
    the step (0.8 of the stability limit with the radius of gyration raised to h / sqrt(3))."""
    from ...model.boundary import assemble

    state = rod.copy()
    bc = assemble(state, boundary)
    geo, inr, const = state.model.containers(state)
    mat = state.material
    h = float(np.min(state.rest_lengths[state.link_on]))
    floor = mat.density * mat.area * state.rest_lengths ** 3 / 12.0
    rotary = np.maximum(inr.link_inertia, floor[:, None] * np.array([1.0, 1.0, 2.0])[None, :])
    inv_rotary = np.where(inr.inv_inertia > 0.0, 1.0 / np.where(rotary > 0.0, rotary, 1.0), 0.0)
    inr = inr._replace(link_inertia=rotary, inv_inertia=inv_rotary)
    radius = max(mat.radius, h / math.sqrt(3.0))
    step = 0.8 * stability_limit_of(mat.with_(radius=min(radius, 0.49 * mat.length)), h)
    external = np.zeros((0, 3)) if load is None else np.ascontiguousarray(load, dtype=float)
    if rate is None:
        rate = 1.5 * 3.516 * mat.bending_constant / mat.length ** 2
    n_steps = int(math.ceil(2.0 * decades * math.log(10.0) / (rate * step))) if steps is None else int(steps)
    left = kernels.relax(geo, inr, const, der_kernels.boundary(bc), der_kernels.no_openings(), external,
                         step, n_steps, float(rate))
    state.update_frames()
    return state, float(left)


COSSERAT = register_rod_model(CosseratRodModel())
