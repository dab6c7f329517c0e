"""The discrete elastic rod's part of the compiled time loop (solvers.loop_template is the loop):
velocity Verlet for the damped Kirchhoff equations (paper Eq. 1), the state on entry, the samples.

The twist damping 4 b rho I omega_3 (Eq. 1b; per edge 2 b times its polar inertia times
d theta / dt) is integrated exactly in two half steps around each Verlet step. Rotary inertia
of bending is neglected (Euler-Bernoulli). Every function takes the named containers of
kernels.arrays: Geometry (geo), Inertia (inr), Constants (const), Boundary (bc), FractureRule
(rule), Openings (op), HistoryBuffers (hist), Clock (clk).
"""

from __future__ import annotations

import math

import numpy as np

from .elastic import internal_forces
from .fracture import cohesive_forces
from .frames import update_frames
from ...jit import inner_kernel, kernel
from ...layout import (E_DISSIPATED, E_KIN_ROT, E_KIN_TRANS, FAST, MAX_STRAIN, STATUS_BLOWUP,
                       STATUS_NONFINITE, STATUS_OK)


@inner_kernel()
def kinetic_energy(inr, energy):
    """Translational and rotational kinetic energy [J] into energy[0:2]."""
    v, omega, vertex_mass, link_inertia = inr.v, inr.omega, inr.vertex_mass, inr.link_inertia
    et = 0.0
    for i in range(v.shape[0]):
        et += 0.5 * vertex_mass[i] * (v[i, 0] ** 2 + v[i, 1] ** 2 + v[i, 2] ** 2)
    er = 0.0
    for j in range(omega.shape[0]):
        er += 0.5 * link_inertia[j] * omega[j] ** 2
    energy[E_KIN_TRANS] = et
    energy[E_KIN_ROT] = er


@kernel()
def apply_constraints(inr, bc):
    """Impose the prescribed velocity components v . n = speed on constrained vertices; zero frozen ones."""
    v, con_vertex, con_normal, con_speed = inr.v, bc.con_vertex, bc.con_normal, bc.con_speed
    for r in range(con_vertex.shape[0]):
        i = con_vertex[r]
        p = (v[i, 0] * con_normal[r, 0] + v[i, 1] * con_normal[r, 1] + v[i, 2] * con_normal[r, 2]
             - con_speed[r])
        for k in range(3):
            v[i, k] -= p * con_normal[r, k]
    for i in range(v.shape[0]):
        if inr.frozen_vertex[i]:
            v[i, 0] = v[i, 1] = v[i, 2] = 0.0


@inner_kernel()
def constrain_velocities(inr, bc, x, drifted):
    """The constraint rows of apply_constraints alone, for the loop, where x was already moved by
    drifted [s] times the unconstrained v: each row's velocity correction moves x by drifted times
    it too. Frozen vertices have inv_mass 0 and keep the zero velocity set on entry."""
    v, con_vertex, con_normal, con_speed = inr.v, bc.con_vertex, bc.con_normal, bc.con_speed
    for r in range(con_vertex.shape[0]):
        i = con_vertex[r]
        if inr.frozen_vertex[i]:
            continue
        p = (v[i, 0] * con_normal[r, 0] + v[i, 1] * con_normal[r, 1] + v[i, 2] * con_normal[r, 2]
             - con_speed[r])
        for k in range(3):
            v[i, k] -= p * con_normal[r, k]
            x[i, k] -= drifted * p * con_normal[r, k]


@inner_kernel()
def state_is_bad(geo):
    """STATUS_NONFINITE if positions are not finite, STATUS_BLOWUP if an edge strain passed MAX_STRAIN."""
    x, length, rest_length, link_on = geo.x, geo.length, geo.rest_length, geo.link_on
    for i in range(x.shape[0]):
        if not (math.isfinite(x[i, 0]) and math.isfinite(x[i, 1]) and math.isfinite(x[i, 2])):
            return STATUS_NONFINITE
    for j in range(link_on.shape[0]):
        if link_on[j] and abs(length[j] / rest_length[j] - 1.0) > MAX_STRAIN:
            return STATUS_BLOWUP
    return STATUS_OK


@inner_kernel(fastmath=FAST)
def verlet_step(geo, inr, const, bc, op, dt, time_next, force, torque, energy):
    """One velocity-Verlet step (twist damping split exactly around it); force/torque hold the old
    values on entry. Gaps, frozen links and frozen vertices have inv_inertia or inv_mass 0 and keep
    the zero omega or velocity that integrate gives them on entry."""
    x, theta = geo.x, geo.theta
    v, omega, link_inertia = inr.v, inr.omega, inr.link_inertia
    inv_mass, inv_inertia = inr.inv_mass, inr.inv_inertia
    stage_angle, stage_rate = bc.stage_angle, bc.stage_rate
    decay = math.exp(-const.twist_damping * dt)  # half step of omega' = -2 b omega
    lost = 0.5 * (1.0 - decay * decay)  # fraction of rotational kinetic energy damped per half step
    damped = 0.0  # twice the rotational kinetic energy removed by the damping, before `lost`
    half = 0.5 * dt
    n = x.shape[0]
    for j in range(theta.shape[0]):
        damped += link_inertia[j] * omega[j] * omega[j]
        omega[j] = omega[j] * decay + half * torque[j] * inv_inertia[j]
        theta[j] += dt * omega[j]
    for i in range(n):
        w = half * inv_mass[i]
        for k in range(3):
            v[i, k] += w * force[i, k]
            x[i, k] += dt * v[i, k]
    constrain_velocities(inr, bc, x, dt)
    for s in range(stage_angle.shape[0]):
        stage_angle[s] += dt * stage_rate[s]
    update_frames(geo)
    internal_forces(geo, const.stiffness, bc, force, torque, energy)
    if op.steps.shape[0] > 0:
        cohesive_forces(op, time_next, geo, const.stiffness, force, torque, energy, np.bool_(True))
    for i in range(n):
        w = half * inv_mass[i]
        for k in range(3):
            v[i, k] += w * force[i, k]
    constrain_velocities(inr, bc, x, 0.0)
    for j in range(theta.shape[0]):
        omega[j] += half * torque[j] * inv_inertia[j]
        damped += link_inertia[j] * omega[j] * omega[j]
        omega[j] *= decay
    energy[E_DISSIPATED] += lost * damped


@inner_kernel()
def force_buffers(geo):
    """Zeroed forces (M, 3) [N] and twist torques (M-1,) [N m] of a Geometry."""
    return np.zeros((geo.x.shape[0], 3)), np.zeros(geo.theta.shape[0])


@inner_kernel()
def prepare(geo, inr, const, bc, op, time, force, torque, energy):
    """The state on entry to the loop: constraints imposed (frozen vertices still, gaps and frozen
    links unturned), frames, forces, torques and energies (opening cracks' moments at time [s])."""
    apply_constraints(inr, bc)  # the steps keep frozen vertices still from here on
    for j in range(geo.theta.shape[0]):
        if inr.inv_inertia[j] == 0.0:
            inr.omega[j] = 0.0  # and gaps and frozen links unturned
    update_frames(geo)
    internal_forces(geo, const.stiffness, bc, force, torque, energy)
    if op.steps.shape[0] > 0:
        cohesive_forces(op, time, geo, const.stiffness, force, torque, energy, np.bool_(False))
