"""The Cosserat rod's part of the compiled time loop (solvers.loop_template is the loop).

One step is velocity Verlet on the Lie group: a half kick of the node velocities by the forces and
of the element angular momenta by the couples (at fixed directors, the exact flow of the elastic
energy), a drift, and a half kick. The drift moves the nodes by dt v and each element as a free
symmetric rigid body (rotary inertias rho h (I, I, J)), exactly, by the splitting of Dullweber,
Leimkuhler & McLachlan (J. Chem. Phys. 107, 5840, 1997): with L = J omega the body angular
momentum, the flow of |L|^2 / 2 I_1 turns the directors about the lab vector of
(omega_1, omega_2, J omega_3 / I_1) at fixed omega, and the flow of the remainder turns them about
d3 by omega_3 (1 - J / I_1) dt while (omega_1, omega_2) precess by the opposite angle; both are
rotations (Rodrigues), so the step is symplectic and keeps the frames orthonormal. The twist
damping omega_3' = -2 b omega_3 is integrated exactly in two half steps around the step, as in the
discrete elastic rod.

Boundary conditions: the velocity rows (kernels of the discrete elastic rod: v . n = speed). A
rotary stage on an end element grips its twist by the stage spring (elastic.py); the element's
other turning follows the rows holding its inner node: none (Pinned) leaves it free, one row
(Hinged: the node held along the stage axis) lets it turn only about the axis (and d3), three
(Clamped: the element's both nodes held) hold it (omega_1 = omega_2 = 0): kinematic constraints on
the element's angular velocity, imposed after each kick (the section inertia is isotropic, so the
projection is the constrained update).
"""

from __future__ import annotations

import math

import numpy as np

from .elastic import internal_forces
from .fracture import cohesive_forces
from .frames import cos_sin, held_rows, update_geometry
from ...der.kernels.loop import apply_constraints, constrain_velocities
from ...jit import inner_kernel, kernel
from ...layout import (E_DISSIPATED, E_KIN_ROT, E_KIN_TRANS, FAST, MAX_STRAIN, N_ENERGY, STATUS_BLOWUP,
                       STATUS_NONFINITE, STATUS_OK)


@kernel()
def kinetic_energy(inr, energy):
    """Translational and rotational kinetic energy [J] into energy[0:2]."""
    v, omega, mass, rotary = inr.v, inr.omega, inr.vertex_mass, inr.link_inertia
    et = 0.0
    for i in range(v.shape[0]):
        et += 0.5 * mass[i] * (v[i, 0] ** 2 + v[i, 1] ** 2 + v[i, 2] ** 2)
    er = 0.0
    for j in range(omega.shape[0]):
        er += 0.5 * (rotary[j, 0] * omega[j, 0] ** 2 + rotary[j, 1] * omega[j, 1] ** 2
                     + rotary[j, 2] * omega[j, 2] ** 2)
    energy[E_KIN_TRANS] = et
    energy[E_KIN_ROT] = er


@kernel()
def constrain_rotations(geo, inr, bc):
    """The stages' kinematic constraints on their elements' angular velocities (see the module)."""
    omega = inr.omega
    for s in range(bc.stage_link.shape[0]):
        j = bc.stage_link[s]
        if inr.inv_inertia[j, 0] == 0.0:
            continue
        inner = j + 1 if bc.stage_sign[s] > 0 else j
        rows = held_rows(bc, inner)
        if rows >= 3:
            omega[j, 0] = omega[j, 1] = 0.0
        elif rows >= 1:
            ax, ay, az = bc.stage_axis[s, 0], bc.stage_axis[s, 1], bc.stage_axis[s, 2]
            a1 = ax * geo.d1[j, 0] + ay * geo.d1[j, 1] + az * geo.d1[j, 2]
            a2 = ax * geo.d2[j, 0] + ay * geo.d2[j, 1] + az * geo.d2[j, 2]
            p = math.sqrt(a1 * a1 + a2 * a2)
            if p > 0.0:
                n1, n2 = a2 / p, -a1 / p
                w = omega[j, 0] * n1 + omega[j, 1] * n2
                omega[j, 0] -= w * n1
                omega[j, 1] -= w * n2


@inner_kernel(fastmath=FAST, inline="always")
def rotate_directors(geo, j, u1, u2, u3, angle):
    """Turn element j's directors by angle [rad] about the unit vector with material components u."""
    d1, d2, d3 = geo.d1, geo.d2, geo.d3
    ux = u1 * d1[j, 0] + u2 * d2[j, 0] + u3 * d3[j, 0]
    uy = u1 * d1[j, 1] + u2 * d2[j, 1] + u3 * d3[j, 1]
    uz = u1 * d1[j, 2] + u2 * d2[j, 2] + u3 * d3[j, 2]
    c, s = cos_sin(angle)
    rotate_row(d1, j, ux, uy, uz, u1, c, s)
    rotate_row(d2, j, ux, uy, uz, u2, c, s)
    rotate_row(d3, j, ux, uy, uz, u3, c, s)


@inner_kernel(fastmath=FAST, inline="always")
def rotate_row(d, j, ux, uy, uz, ud, c, s):
    """Rodrigues: d[j] turned about the unit lab vector u (u . d[j] = ud) by the angle of cosine c, sine s."""
    k = (1.0 - c) * ud
    cx = uy * d[j, 2] - uz * d[j, 1]
    cy = uz * d[j, 0] - ux * d[j, 2]
    cz = ux * d[j, 1] - uy * d[j, 0]
    d[j, 0] = c * d[j, 0] + s * cx + k * ux
    d[j, 1] = c * d[j, 1] + s * cy + k * uy
    d[j, 2] = c * d[j, 2] + s * cz + k * uz


@inner_kernel(fastmath=FAST)
def drift_rotations(geo, inr, dt):
    """Each turning element as a free symmetric rigid body for dt [s], exactly (see the module); the
    twist theta gains dt omega_3."""
    omega, rotary, inv_inertia = inr.omega, inr.link_inertia, inr.inv_inertia
    d1, d2 = geo.d1, geo.d2
    for j in range(omega.shape[0]):
        if inv_inertia[j, 0] == 0.0 and inv_inertia[j, 2] == 0.0:
            continue
        ratio = rotary[j, 2] / rotary[j, 0]
        w1, w2, w3 = omega[j, 0], omega[j, 1], omega[j, 2]
        a3 = ratio * w3
        norm = math.sqrt(w1 * w1 + w2 * w2 + a3 * a3)
        if norm > 0.0:
            rotate_directors(geo, j, w1 / norm, w2 / norm, a3 / norm, norm * dt)
        beta = (1.0 - ratio) * w3 * dt
        if beta != 0.0:
            c, s = cos_sin(beta)
            for k in range(3):
                x1, x2 = d1[j, k], d2[j, k]
                d1[j, k] = c * x1 + s * x2
                d2[j, k] = c * x2 - s * x1
            omega[j, 0] = c * w1 + s * w2
            omega[j, 1] = c * w2 - s * w1
        geo.theta[j] += dt * w3


@inner_kernel()
def state_is_bad(geo):
    """STATUS_NONFINITE if positions or directors are not finite, STATUS_BLOWUP if an element's
    length strain passed MAX_STRAIN."""
    x, length, rest_length, link_on = geo.x, geo.length, geo.rest_length, geo.link_on
    for i in range(x.shape[0]):
        if not (math.isfinite(x[i, 0]) and math.isfinite(x[i, 1]) and math.isfinite(x[i, 2])):
            return STATUS_NONFINITE
    for j in range(link_on.shape[0]):
        if link_on[j]:
            if not (math.isfinite(geo.d1[j, 0]) and math.isfinite(geo.d2[j, 1]) and math.isfinite(geo.d3[j, 2])):
                return STATUS_NONFINITE
            if abs(length[j] / rest_length[j] - 1.0) > MAX_STRAIN:
                return STATUS_BLOWUP
    return STATUS_OK


@inner_kernel(fastmath=FAST, inline="always")
def kick(inr, half, force, torque):
    """v += half F / m, omega += half tau / J (componentwise, material frame)."""
    v, omega, inv_mass, inv_inertia = inr.v, inr.omega, inr.inv_mass, inr.inv_inertia
    for i in range(v.shape[0]):
        w = half * inv_mass[i]
        for k in range(3):
            v[i, k] += w * force[i, k]
    for j in range(omega.shape[0]):
        for k in range(3):
            omega[j, k] += half * torque[j, k] * inv_inertia[j, k]


@inner_kernel(fastmath=FAST, inline="always")
def damp_twist(inr, decay):
    """omega_3 *= decay; returns twice the rotational kinetic energy about d3 before [J]."""
    omega, rotary = inr.omega, inr.link_inertia
    twice = 0.0
    for j in range(omega.shape[0]):
        twice += rotary[j, 2] * omega[j, 2] * omega[j, 2]
        omega[j, 2] *= decay
    return twice


@inner_kernel(fastmath=FAST)
def add_external(force, external):
    """force += external (a (0, 3) external: nothing)."""
    for i in range(external.shape[0]):
        for k in range(3):
            force[i, k] += external[i, k]


@inner_kernel(fastmath=FAST)
def step_with_load(geo, inr, const, bc, op, dt, time_next, force, torque, energy, external):
    """One step (see the module) under dead nodal loads external (M, 3) or (0, 3) [N]; force/torque
    hold the old values on entry."""
    x, v = geo.x, inr.v
    stage_angle, stage_rate = bc.stage_angle, bc.stage_rate
    decay = math.exp(-const.twist_damping * dt)  # half step of omega_3' = -2 b omega_3
    lost = 0.5 * (1.0 - decay * decay)
    half = 0.5 * dt
    damped = damp_twist(inr, decay)
    kick(inr, half, force, torque)
    constrain_rotations(geo, inr, bc)
    for i in range(x.shape[0]):
        for k in range(3):
            x[i, k] += dt * v[i, k]
    constrain_velocities(inr, bc, x, dt)
    drift_rotations(geo, inr, dt)
    for s in range(stage_angle.shape[0]):
        stage_angle[s] += dt * stage_rate[s]
    update_geometry(geo)
    internal_forces(geo, const, bc, force, torque, energy)
    add_external(force, external)
    if op.steps.shape[0] > 0:
        cohesive_forces(op, time_next, geo, const, torque, energy, np.bool_(True))
    kick(inr, half, force, torque)
    constrain_velocities(inr, bc, x, 0.0)
    constrain_rotations(geo, inr, bc)
    damped += damp_twist(inr, decay)
    energy[E_DISSIPATED] += lost * damped


#: no dead loads (a constant of the compiled step: no array made per step)
NO_LOADS = np.zeros((0, 3))


@inner_kernel(fastmath=FAST)
def advance(geo, inr, const, bc, op, dt, time_next, force, torque, energy):
    """One step of the loop (step_with_load without loads)."""
    step_with_load(geo, inr, const, bc, op, dt, time_next, force, torque, energy, NO_LOADS)


@inner_kernel()
def force_buffers(geo):
    """Zeroed forces (M, 3) [N] and couples (M-1, 3) [N m] of a Geometry."""
    return np.zeros((geo.x.shape[0], 3)), np.zeros((geo.d1.shape[0], 3))


@kernel()
def prepare(geo, inr, const, bc, op, time, force, torque, energy):
    """The state on entry to the loop: constraints imposed (frozen nodes still, gaps and frozen
    elements unturned), strains, forces, couples and energies (opening cracks' moments at time [s])."""
    apply_constraints(inr, bc)
    for j in range(inr.omega.shape[0]):
        for k in range(3):
            if inr.inv_inertia[j, k] == 0.0:
                inr.omega[j, k] = 0.0
    constrain_rotations(geo, inr, bc)
    update_geometry(geo)
    internal_forces(geo, const, bc, force, torque, energy)
    if op.steps.shape[0] > 0:
        cohesive_forces(op, time, geo, const, torque, energy, np.bool_(False))


@kernel()
def relax(geo, inr, const, bc, op, external, dt, n_steps, rate):
    """Dynamic relaxation to rest under dead nodal loads external (M, 3) [N] (op: no openings):
    n_steps steps of dt [s] with a mass-proportional damping at rate [1/s] (every velocity and angular
    velocity scaled by exp(-rate dt) after each step). Returns the kinetic energy at the end [J]."""
    force, torque = np.zeros((geo.x.shape[0], 3)), np.zeros((geo.d1.shape[0], 3))
    energy = np.zeros(N_ENERGY)
    prepare(geo, inr, const, bc, op, 0.0, force, torque, energy)
    add_external(force, external)
    decay = math.exp(-rate * dt)
    for n in range(n_steps):
        step_with_load(geo, inr, const, bc, op, dt, 0.0, force, torque, energy, external)
        for i in range(inr.v.shape[0]):
            for k in range(3):
                inr.v[i, k] *= decay
        for j in range(inr.omega.shape[0]):
            for k in range(3):
                inr.omega[j, k] *= decay
    kinetic_energy(inr, energy)
    return energy[E_KIN_TRANS] + energy[E_KIN_ROT]
