"""Compiled inner loops of the discrete elastic rod (Bergou et al. 2008/2010), isotropic section.

Layout (a struct of arrays): M vertices x (M, 3); M - 1 links between consecutive vertices,
each either a material edge (link_on[j] = True) or a gap left by a fracture. Each edge j has a
twist angle theta[j] of its material frame against a reference frame (d1[j], t[j] x d1[j])
carried by time-parallel transport. A joint is an interior vertex i whose two links i-1 and i
are both edges; it carries the curvature binormal kb[i] and the reference twist ref_twist[i].

Energies (circular section, so bending does not involve the material frame):
  stretch  sum_j 1/2 EA lbar_j (|e_j| / lbar_j - 1)^2
  bend     sum_i EI |kb_i|^2 / l_i,          l_i = lbar_{i-1} + lbar_i
  twist    sum_i GJ m_i^2 / l_i,             m_i = theta_i - theta_{i-1} + ref_twist_i
  stages   sum_s GJ psi_s^2 / lbar_{j_s}     (rotary stage at a rod end, half a Voronoi cell)
Curvature at a joint is 2 |kb| / l_i [1/m], twist density 2 m / l_i [rad/m].
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .fracture import find_fracture_averaged

# fast arithmetic without assuming finite values (blow-up detection must still see NaN and inf)
FAST = {"contract", "arcp", "nsz", "reassoc"}

# indices into the per-sample energy rows
# (E_DISSIPATED accumulates the work of the twist damping since the start of the loop)
E_KIN_TRANS, E_KIN_ROT, E_STRETCH, E_BEND, E_TWIST, E_DISSIPATED = 0, 1, 2, 3, 4, 5
N_ENERGY = 6

STATUS_OK, STATUS_NONFINITE, STATUS_BLOWUP, STATUS_STOPPED, STATUS_OPENED = 0, 1, 2, 3, 4
MAX_STRAIN = 0.5  # an edge stretched or compressed by more than this means the run blew up


@njit(cache=True, fastmath=FAST)
def cross3(ax, ay, az, bx, by, bz):
    """Cross product of two 3-vectors given by components."""
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(cache=True, fastmath=FAST)
def transport(ux, uy, uz, ax, ay, az, bx, by, bz):
    """Parallel transport of u from unit tangent a to unit tangent b (rotation about a x b)."""
    nx, ny, nz = cross3(ax, ay, az, bx, by, bz)
    s = math.sqrt(nx * nx + ny * ny + nz * nz)
    if s < 1e-14:
        return ux, uy, uz
    c = ax * bx + ay * by + az * bz
    nx /= s
    ny /= s
    nz /= s
    wx, wy, wz = cross3(nx, ny, nz, ux, uy, uz)
    nu = (nx * ux + ny * uy + nz * uz) * (1.0 - c)
    return (ux * c + wx * s + nx * nu, uy * c + wy * s + ny * nu, uz * c + wz * s + nz * nu)


@njit(cache=True, fastmath=FAST)
def signed_angle(ux, uy, uz, wx, wy, wz, tx, ty, tz):
    """Angle from u to w about the axis t [rad], in (-pi, pi]."""
    cx, cy, cz = cross3(ux, uy, uz, wx, wy, wz)
    return math.atan2(cx * tx + cy * ty + cz * tz, ux * wx + uy * wy + uz * wz)


@njit(cache=True)
def wrap_near(angle, reference):
    """angle + 2 pi k closest to reference [rad]."""
    diff = angle - reference
    while diff > math.pi:
        diff -= 2.0 * math.pi
    while diff <= -math.pi:
        diff += 2.0 * math.pi
    return reference + diff


@njit(cache=True)
def joint_on(link_on, i):
    """True if vertex i joins two material edges."""
    return i >= 1 and i < link_on.shape[0] and link_on[i - 1] and link_on[i]


@njit(cache=True, fastmath=FAST)
def update_frames(x, link_on, tangent, length, d1, kb, ref_twist):
    """Recompute tangents (M-1,3) and lengths from x, time-parallel-transport d1, then kb and ref_twist at joints."""
    n_links = link_on.shape[0]
    for j in range(n_links):
        if not link_on[j]:
            continue
        ex = x[j + 1, 0] - x[j, 0]
        ey = x[j + 1, 1] - x[j, 1]
        ez = x[j + 1, 2] - x[j, 2]
        ell = math.sqrt(ex * ex + ey * ey + ez * ez)
        tx, ty, tz = ex / ell, ey / ell, ez / ell
        ux, uy, uz = transport(d1[j, 0], d1[j, 1], d1[j, 2], tangent[j, 0], tangent[j, 1],
                               tangent[j, 2], tx, ty, tz)
        p = ux * tx + uy * ty + uz * tz
        ux -= p * tx
        uy -= p * ty
        uz -= p * tz
        un = math.sqrt(ux * ux + uy * uy + uz * uz)
        d1[j, 0], d1[j, 1], d1[j, 2] = ux / un, uy / un, uz / un
        tangent[j, 0], tangent[j, 1], tangent[j, 2] = tx, ty, tz
        length[j] = ell
    for i in range(1, n_links):
        if not (link_on[i - 1] and link_on[i]):
            kb[i, 0] = kb[i, 1] = kb[i, 2] = 0.0
            ref_twist[i] = 0.0
            continue
        ax = tangent[i - 1, 0] * length[i - 1]
        ay = tangent[i - 1, 1] * length[i - 1]
        az = tangent[i - 1, 2] * length[i - 1]
        bx = tangent[i, 0] * length[i]
        by = tangent[i, 1] * length[i]
        bz = tangent[i, 2] * length[i]
        cx, cy, cz = cross3(ax, ay, az, bx, by, bz)
        den = length[i - 1] * length[i] + ax * bx + ay * by + az * bz
        kb[i, 0], kb[i, 1], kb[i, 2] = 2.0 * cx / den, 2.0 * cy / den, 2.0 * cz / den
        px, py, pz = transport(d1[i - 1, 0], d1[i - 1, 1], d1[i - 1, 2], tangent[i - 1, 0],
                               tangent[i - 1, 1], tangent[i - 1, 2], tangent[i, 0],
                               tangent[i, 1], tangent[i, 2])
        ang = signed_angle(px, py, pz, d1[i, 0], d1[i, 1], d1[i, 2], tangent[i, 0],
                           tangent[i, 1], tangent[i, 2])
        ref_twist[i] = wrap_near(ang, ref_twist[i])


@njit(cache=True)
def stage_offset(axis, d1, tangent, j):
    """Angle from the stage axis (projected normal to edge j) to d1[j] about t[j] [rad]."""
    tx, ty, tz = tangent[j, 0], tangent[j, 1], tangent[j, 2]
    p = axis[0] * tx + axis[1] * ty + axis[2] * tz
    ax, ay, az = axis[0] - p * tx, axis[1] - p * ty, axis[2] - p * tz
    return signed_angle(ax, ay, az, d1[j, 0], d1[j, 1], d1[j, 2], tx, ty, tz)


@njit(cache=True)
def stage_twist(theta, d1, tangent, stage_link, stage_axis, stage_angle, s):
    """Twist psi of stage s: material angle of its edge minus the stage angle [rad]."""
    j = stage_link[s]
    return theta[j] + stage_offset(stage_axis[s], d1, tangent, j) - stage_angle[s]


@njit(cache=True, fastmath=FAST)
def add_joint_moment(i, mx, my, mz, tmom, tangent, length, kb, force, torque):
    """Add the forces and torques of a generalised moment at joint i: (mx, my, mz) [J] conjugate to
    kb_i and tmom [J] conjugate to the joint's twist m_i, i.e. minus the gradient of m . kb_i + tmom m_i.

    internal_forces writes the same arithmetic inline for the elastic moments m = 2 EI kb / l,
    tmom = 2 GJ m / l (a call per joint costs about 30 % of a step); both are tested against
    finite differences."""
    la, lb = length[i - 1], length[i]
    ax, ay, az = tangent[i - 1, 0] * la, tangent[i - 1, 1] * la, tangent[i - 1, 2] * la
    bx, by, bz = tangent[i, 0] * lb, tangent[i, 1] * lb, tangent[i, 2] * lb
    kx, ky, kz = kb[i, 0], kb[i, 1], kb[i, 2]
    den = la * lb + ax * bx + ay * by + az * bz
    # d(m . kb)/da = (2 b x m - (m . kb)(|b|/|a| a + b)) / den, and likewise for b
    mk = mx * kx + my * ky + mz * kz
    bmx, bmy, bmz = cross3(bx, by, bz, mx, my, mz)
    max_, may, maz = cross3(mx, my, mz, ax, ay, az)
    inv = 1.0 / den
    two = 2.0 * inv
    mka, mkb = mk * inv * lb / la, mk * inv * la / lb
    mkd = mk * inv
    gax = two * bmx - mka * ax - mkd * bx
    gay = two * bmy - mka * ay - mkd * by
    gaz = two * bmz - mka * az - mkd * bz
    gbx = two * max_ - mkb * bx - mkd * ax
    gby = two * may - mkb * by - mkd * ay
    gbz = two * maz - mkb * bz - mkd * az
    # twist: m = theta_i - theta_{i-1} + ref_twist_i, dm/de_{i-1} = kb / (2|a|), dm/de_i = kb / (2|b|)
    torque[i] -= tmom
    torque[i - 1] += tmom
    wa = tmom / (2.0 * la)
    wb = tmom / (2.0 * lb)
    gax += wa * kx
    gay += wa * ky
    gaz += wa * kz
    gbx += wb * kx
    gby += wb * ky
    gbz += wb * kz
    force[i - 1, 0] += gax
    force[i - 1, 1] += gay
    force[i - 1, 2] += gaz
    force[i, 0] += gbx - gax
    force[i, 1] += gby - gay
    force[i, 2] += gbz - gaz
    force[i + 1, 0] -= gbx
    force[i + 1, 1] -= gby
    force[i + 1, 2] -= gbz


@njit(cache=True, fastmath=FAST)
def internal_forces(x, theta, link_on, tangent, length, kb, ref_twist, d1, rest_length,
                    stiffness, stage_link, stage_axis, stage_angle, force, torque, energy):
    """Forces (M,3) [N] and torques (M-1,) [N m] of all elastic terms; energy[2:5] gets stretch, bend, twist [J].

    stiffness = (EA, EI, GJ); stage_angle (S,) are the current rotary-stage angles.
    """
    ea, ei, gj = stiffness[0], stiffness[1], stiffness[2]
    n_links = link_on.shape[0]
    for i in range(force.shape[0]):
        force[i, 0] = force[i, 1] = force[i, 2] = 0.0
    for j in range(torque.shape[0]):
        torque[j] = 0.0
    e_stretch = 0.0
    e_bend = 0.0
    e_twist = 0.0
    for j in range(n_links):
        if not link_on[j]:
            continue
        strain = length[j] / rest_length[j] - 1.0
        e_stretch += 0.5 * ea * rest_length[j] * strain * strain
        f = ea * strain
        for k in range(3):
            force[j, k] += f * tangent[j, k]
            force[j + 1, k] -= f * tangent[j, k]
    for i in range(1, n_links):
        if not (link_on[i - 1] and link_on[i]):
            continue
        la, lb = length[i - 1], length[i]
        ax, ay, az = tangent[i - 1, 0] * la, tangent[i - 1, 1] * la, tangent[i - 1, 2] * la
        bx, by, bz = tangent[i, 0] * lb, tangent[i, 1] * lb, tangent[i, 2] * lb
        kx, ky, kz = kb[i, 0], kb[i, 1], kb[i, 2]
        k2 = kx * kx + ky * ky + kz * kz
        vor = rest_length[i - 1] + rest_length[i]
        den = la * lb + ax * bx + ay * by + az * bz
        # bending: gradients of EI |kb|^2 / vor with respect to the edges a = e_{i-1}, b = e_i
        cb = ei / vor
        e_bend += cb * k2
        g = 2.0 * cb / den
        bkx, bky, bkz = cross3(bx, by, bz, kx, ky, kz)
        kax, kay, kaz = cross3(kx, ky, kz, ax, ay, az)
        ra, rb = lb / la, la / lb
        gax = g * (2.0 * bkx - k2 * (ra * ax + bx))
        gay = g * (2.0 * bky - k2 * (ra * ay + by))
        gaz = g * (2.0 * bkz - k2 * (ra * az + bz))
        gbx = g * (2.0 * kax - k2 * (rb * bx + ax))
        gby = g * (2.0 * kay - k2 * (rb * by + ay))
        gbz = g * (2.0 * kaz - k2 * (rb * bz + az))
        # twist: m = theta_i - theta_{i-1} + ref_twist_i, dm/de_{i-1} = kb / (2|a|), dm/de_i = kb / (2|b|)
        m = theta[i] - theta[i - 1] + ref_twist[i]
        ct = gj / vor
        e_twist += ct * m * m
        dedm = 2.0 * ct * m
        torque[i] -= dedm
        torque[i - 1] += dedm
        wa = dedm / (2.0 * la)
        wb = dedm / (2.0 * lb)
        gax += wa * kx
        gay += wa * ky
        gaz += wa * kz
        gbx += wb * kx
        gby += wb * ky
        gbz += wb * kz
        force[i - 1, 0] += gax
        force[i - 1, 1] += gay
        force[i - 1, 2] += gaz
        force[i, 0] += gbx - gax
        force[i, 1] += gby - gay
        force[i, 2] += gbz - gaz
        force[i + 1, 0] -= gbx
        force[i + 1, 1] -= gby
        force[i + 1, 2] -= gbz
    for s in range(stage_link.shape[0]):
        j = stage_link[s]
        psi = stage_twist(theta, d1, tangent, stage_link, stage_axis, stage_angle, s)
        e_twist += gj * psi * psi / rest_length[j]
        dedpsi = 2.0 * gj * psi / rest_length[j]
        torque[j] -= dedpsi
        # the stage offset changes when the end edge tilts towards the axis:
        # d(offset)/de = (a . t) (t x a) / ((1 - (a . t)^2) |e|)
        ax, ay, az = stage_axis[s, 0], stage_axis[s, 1], stage_axis[s, 2]
        tx, ty, tz = tangent[j, 0], tangent[j, 1], tangent[j, 2]
        at = ax * tx + ay * ty + az * tz
        if at != 0.0:
            cx, cy, cz = cross3(tx, ty, tz, ax, ay, az)
            w = dedpsi * at / ((1.0 - at * at) * length[j])
            force[j, 0] += w * cx
            force[j, 1] += w * cy
            force[j, 2] += w * cz
            force[j + 1, 0] -= w * cx
            force[j + 1, 1] -= w * cy
            force[j + 1, 2] -= w * cz
    energy[E_STRETCH] = e_stretch
    energy[E_BEND] = e_bend
    energy[E_TWIST] = e_twist


# Cracks that are opening (fracture model "dynamic", fracture.py section 3): joint coh_int[k, 0] transmits,
# instead of its elastic moments, the moments it carried when the crack started, scaled by
# release_scale; the crack is through (the vertex is split) at global step coh_int[k, 1].
# coh_real[k] = (m0 (3), T0, Eb0, Et0, t_start): generalised moments [J], the joint's bending and
# twist energy [J] at the start and the start time [s]. coh_state[k] = (work released into the
# crack [J], last Q, last scale), Q = m0 . kb + T0 m - Eb0 - Et0.
COH_VERTEX, COH_END_STEP = 0, 1
COH_T0, COH_EB0, COH_ET0, COH_START = 3, 4, 5, 6
N_COH_REAL = 7
COH_WORK, COH_LAST_Q, COH_LAST_SCALE = 0, 1, 2


@njit(cache=True)
def release_scale(time, start, opening_time):
    """Fraction of the crack-start moments still carried at time [s]: 1/2 (1 + cos(pi (t - t0) / tau)), 0 after tau."""
    u = (time - start) / opening_time
    if u <= 0.0:
        return 1.0
    if u >= 1.0:
        return 0.0
    return 0.5 * (1.0 + math.cos(math.pi * u))


@njit(cache=True, fastmath=FAST)
def cohesive_forces(coh_int, coh_real, coh_state, time, opening_time, theta, tangent, length, kb,
                    ref_twist, rest_length, stiffness, force, torque, energy, accumulate):
    """Replace the elastic moments of opening joints by their decaying crack-start moments (forces,
    torques and energy[3:5] corrected in place); with accumulate, add the work the decay released."""
    ei, gj = stiffness[1], stiffness[2]
    for k in range(coh_int.shape[0]):
        i = coh_int[k, COH_VERTEX]
        kx, ky, kz = kb[i, 0], kb[i, 1], kb[i, 2]
        vor = rest_length[i - 1] + rest_length[i]
        cb, ct = ei / vor, gj / vor
        m = theta[i] - theta[i - 1] + ref_twist[i]
        g = release_scale(time, coh_real[k, COH_START], opening_time)
        mx = g * coh_real[k, 0] - 2.0 * cb * kx
        my = g * coh_real[k, 1] - 2.0 * cb * ky
        mz = g * coh_real[k, 2] - 2.0 * cb * kz
        add_joint_moment(i, mx, my, mz, g * coh_real[k, COH_T0] - 2.0 * ct * m, tangent, length,
                         kb, force, torque)
        q_bend = coh_real[k, 0] * kx + coh_real[k, 1] * ky + coh_real[k, 2] * kz - coh_real[k, COH_EB0]
        q_twist = coh_real[k, COH_T0] * m - coh_real[k, COH_ET0]
        energy[E_BEND] += g * q_bend - cb * (kx * kx + ky * ky + kz * kz)
        energy[E_TWIST] += g * q_twist - ct * m * m
        q = q_bend + q_twist
        if accumulate:
            coh_state[k, COH_WORK] += (coh_state[k, COH_LAST_SCALE] - g) * 0.5 * (q + coh_state[k, COH_LAST_Q])
        coh_state[k, COH_LAST_Q] = q
        coh_state[k, COH_LAST_SCALE] = g


@njit(cache=True)
def kinetic_energy(v, omega, vertex_mass, link_inertia, energy):
    """Translational and rotational kinetic energy [J] into energy[0:2]."""
    et = 0.0
    for i in range(v.shape[0]):
        et += 0.5 * vertex_mass[i] * (v[i, 0] ** 2 + v[i, 1] ** 2 + v[i, 2] ** 2)
    er = 0.0
    for j in range(omega.shape[0]):
        er += 0.5 * link_inertia[j] * omega[j] ** 2
    energy[E_KIN_TRANS] = et
    energy[E_KIN_ROT] = er


@njit(cache=True)
def joint_measures(link_on, kb, ref_twist, theta, rest_length, d1, tangent, stage_link,
                   stage_axis, stage_angle, stage_sign, curvature, twist_density):
    """Curvature [1/m] and twist density [rad/m] at each vertex (M,); zero where undefined."""
    n_links = link_on.shape[0]
    for i in range(curvature.shape[0]):
        curvature[i] = 0.0
        twist_density[i] = 0.0
    for i in range(1, n_links):
        if not (link_on[i - 1] and link_on[i]):
            continue
        vor = rest_length[i - 1] + rest_length[i]
        curvature[i] = 2.0 * math.sqrt(kb[i, 0] ** 2 + kb[i, 1] ** 2 + kb[i, 2] ** 2) / vor
        twist_density[i] = 2.0 * (theta[i] - theta[i - 1] + ref_twist[i]) / vor
    for s in range(stage_link.shape[0]):
        j = stage_link[s]
        psi = stage_twist(theta, d1, tangent, stage_link, stage_axis, stage_angle, s)
        vertex = j if stage_sign[s] > 0 else j + 1
        twist_density[vertex] = 2.0 * stage_sign[s] * psi / rest_length[j]


@njit(cache=True)
def apply_constraints(v, con_vertex, con_normal, con_speed, frozen_vertex):
    """Impose the prescribed velocity components v . n = speed on constrained vertices; zero frozen ones."""
    for r in range(con_vertex.shape[0]):
        i = con_vertex[r]
        p = (v[i, 0] * con_normal[r, 0] + v[i, 1] * con_normal[r, 1] + v[i, 2] * con_normal[r, 2]
             - con_speed[r])
        for k in range(3):
            v[i, k] -= p * con_normal[r, k]
    for i in range(v.shape[0]):
        if frozen_vertex[i]:
            v[i, 0] = v[i, 1] = v[i, 2] = 0.0


@njit(cache=True)
def state_is_bad(x, length, rest_length, link_on):
    """STATUS_NONFINITE if positions are not finite, STATUS_BLOWUP if an edge strain passed MAX_STRAIN."""
    for i in range(x.shape[0]):
        if not (math.isfinite(x[i, 0]) and math.isfinite(x[i, 1]) and math.isfinite(x[i, 2])):
            return STATUS_NONFINITE
    for j in range(link_on.shape[0]):
        if link_on[j] and abs(length[j] / rest_length[j] - 1.0) > MAX_STRAIN:
            return STATUS_BLOWUP
    return STATUS_OK


@njit(cache=True, fastmath=FAST)
def verlet_step(x, v, theta, omega, d1, tangent, length, kb, ref_twist, link_on, rest_length,
                vertex_mass, link_inertia, stiffness, twist_damping, con_vertex, con_normal,
                con_speed, frozen_vertex, frozen_link, stage_link, stage_axis, stage_angle,
                stage_rate, dt, force, torque, energy, coh_int, coh_real, coh_state, opening_time,
                time_next):
    """One velocity-Verlet step (twist damping split exactly around it); force/torque hold the old values on entry."""
    decay = math.exp(-twist_damping * dt)  # half step of omega' = -2 b omega
    lost = 0.5 * (1.0 - decay * decay)  # fraction of rotational kinetic energy damped per half step
    damped = 0.0  # twice the rotational kinetic energy removed by the damping, before `lost`
    n = x.shape[0]
    for j in range(theta.shape[0]):
        damped += link_inertia[j] * omega[j] * omega[j]
        omega[j] *= decay
        if frozen_link[j] or not link_on[j]:
            omega[j] = 0.0
        else:
            omega[j] += 0.5 * dt * torque[j] / link_inertia[j]
        theta[j] += dt * omega[j]
    for i in range(n):
        if vertex_mass[i] > 0.0:
            for k in range(3):
                v[i, k] += 0.5 * dt * force[i, k] / vertex_mass[i]
    apply_constraints(v, con_vertex, con_normal, con_speed, frozen_vertex)
    for i in range(n):
        for k in range(3):
            x[i, k] += dt * v[i, k]
    for s in range(stage_angle.shape[0]):
        stage_angle[s] += dt * stage_rate[s]
    update_frames(x, link_on, tangent, length, d1, kb, ref_twist)
    internal_forces(x, theta, link_on, tangent, length, kb, ref_twist, d1, rest_length, stiffness,
                    stage_link, stage_axis, stage_angle, force, torque, energy)
    if coh_int.shape[0] > 0:
        cohesive_forces(coh_int, coh_real, coh_state, time_next, opening_time, theta, tangent,
                        length, kb, ref_twist, rest_length, stiffness, force, torque, energy, True)
    for i in range(n):
        if vertex_mass[i] > 0.0:
            for k in range(3):
                v[i, k] += 0.5 * dt * force[i, k] / vertex_mass[i]
    apply_constraints(v, con_vertex, con_normal, con_speed, frozen_vertex)
    for j in range(theta.shape[0]):
        if frozen_link[j] or not link_on[j]:
            omega[j] = 0.0
        else:
            omega[j] += 0.5 * dt * torque[j] / link_inertia[j]
        damped += link_inertia[j] * omega[j] * omega[j]
        omega[j] *= decay
    energy[E_DISSIPATED] += lost * damped


@njit(cache=True)
def record_sample(k, time, x, theta, link_on, kb, ref_twist, rest_length, d1, tangent,
                  stage_link, stage_axis, stage_angle, stage_sign, v, omega, vertex_mass,
                  link_inertia, energy, out_t, out_x, out_theta, out_kappa, out_tw, out_energy):
    """Store sample k of the history (time, positions, twist, curvature, twist density, energies)."""
    kinetic_energy(v, omega, vertex_mass, link_inertia, energy)
    out_t[k] = time
    for i in range(x.shape[0]):
        for c in range(3):
            out_x[k, i, c] = x[i, c]
    for j in range(theta.shape[0]):
        out_theta[k, j] = theta[j]
    joint_measures(link_on, kb, ref_twist, theta, rest_length, d1, tangent, stage_link,
                   stage_axis, stage_angle, stage_sign, out_kappa[k], out_tw[k])
    for c in range(N_ENERGY):
        out_energy[k, c] = energy[c]


@njit(cache=True)
def integrate(x, v, theta, omega, d1, tangent, length, kb, ref_twist, link_on,
                             rest_length, vertex_mass, link_inertia, stiffness, twist_damping,
                             con_vertex, con_normal, con_speed, frozen_vertex, frozen_link,
                             stage_link, stage_axis, stage_angle, stage_rate, stage_sign,
                             t0, dt, step0, n_steps, sample_every, check_every,
                             out_t, out_x, out_theta, out_kappa, out_tw, out_energy,
                             skip_entry_sample, energy, fracture_on, candidate, inv_sigma_c2,
                             code, youngs, shear, radius, coh_int, coh_real, coh_state,
                             opening_time, ring, ring_sum, ring_info):
    """Verlet steps step0+1 .. n_steps, with the fracture rule checked before every step if fracture_on.

    Stops as soon as a candidate joint (M,) reaches its critical stress, inv_sigma_c2 = 1 / sigma_c^2
    per vertex (returns it, the state unchanged after
    the check) or at n_steps. Samples at global steps divisible by sample_every (not the entry
    step if skip_entry_sample); energy[E_DISSIPATED] carries over between calls.
    Opening cracks (coh_int, coh_real, coh_state, opening_time [s]; see cohesive_forces) carry
    their decaying moments; the loop returns STATUS_OPENED with vertex = k when crack k is through.
    The criterion averages the stress over the checks held in ring (M, n) (fracture.find_fracture_averaged).
    Returns (status, step, n_samples, vertex, stress).
    """
    n = x.shape[0]
    force = np.zeros((n, 3))
    torque = np.zeros(theta.shape[0])
    update_frames(x, link_on, tangent, length, d1, kb, ref_twist)
    internal_forces(x, theta, link_on, tangent, length, kb, ref_twist, d1, rest_length, stiffness,
                    stage_link, stage_axis, stage_angle, force, torque, energy)
    if coh_int.shape[0] > 0:
        cohesive_forces(coh_int, coh_real, coh_state, t0 + step0 * dt, opening_time, theta,
                        tangent, length, kb, ref_twist, rest_length, stiffness, force, torque,
                        energy, False)
    step = step0
    n_samples = 0
    while True:
        if step % sample_every == 0 and n_samples < out_t.shape[0] and (
                step > step0 or not skip_entry_sample):
            record_sample(n_samples, t0 + step * dt, x, theta, link_on, kb, ref_twist,
                          rest_length, d1, tangent, stage_link, stage_axis, stage_angle,
                          stage_sign, v, omega, vertex_mass, link_inertia, energy, out_t, out_x,
                          out_theta, out_kappa, out_tw, out_energy)
            n_samples += 1
        if fracture_on:
            vertex, stress = find_fracture_averaged(candidate, kb, ref_twist, theta, rest_length,
                                                    inv_sigma_c2, code, youngs, shear, radius,
                                                    ring, ring_sum, ring_info, step)
            if vertex >= 0:
                status = state_is_bad(x, length, rest_length, link_on)
                if status != STATUS_OK:
                    return status, step, n_samples, -1, 0.0
                return STATUS_STOPPED, step, n_samples, vertex, stress
        if step >= n_steps:
            return STATUS_OK, step, n_samples, -1, 0.0
        verlet_step(x, v, theta, omega, d1, tangent, length, kb, ref_twist, link_on, rest_length,
                    vertex_mass, link_inertia, stiffness, twist_damping, con_vertex, con_normal,
                    con_speed, frozen_vertex, frozen_link, stage_link, stage_axis, stage_angle,
                    stage_rate, dt, force, torque, energy, coh_int, coh_real, coh_state,
                    opening_time, t0 + (step + 1) * dt)
        step += 1
        if step % check_every == 0 or step == n_steps:
            status = state_is_bad(x, length, rest_length, link_on)
            if status != STATUS_OK:
                return status, step, n_samples, -1, 0.0
        for k in range(coh_int.shape[0]):
            if step >= coh_int[k, COH_END_STEP]:
                status = state_is_bad(x, length, rest_length, link_on)
                if status != STATUS_OK:
                    return status, step, n_samples, -1, 0.0
                return STATUS_OPENED, step, n_samples, k, 0.0
