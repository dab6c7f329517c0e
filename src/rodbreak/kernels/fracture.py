"""The compiled fracture rule: the stress criteria at the joints, which joint breaks (the
instantaneous rule and the incubation-time average) and how an opening crack sheds its moments.

The rule (fracture.py describes it): a rod breaks at a candidate joint where the effective
stress reaches its critical stress; every candidate is checked each step, the most overstressed
breaks first. Candidates (fracture.fracture_candidates) leave two pieces of at least lambda.

Opening cracks (fracture model "dynamic"): joint steps[k, 0] transmits, instead of its elastic
moments, the moments it carried when the crack started, scaled by release_scale; the crack is
through (the vertex is split) at global step steps[k, 1]. start[k] = (m0 (3), T0, Eb0, Et0,
t_start): generalised moments [J], the joint's bending and twist energy [J] at the start and
the start time [s]. state[k] = (work released into the crack [J], last Q, last scale),
Q = m0 . kb + T0 m - Eb0 - Et0.
"""

from __future__ import annotations

import math

from .elastic import add_joint_moment
from .frames import joint_curvature_squared, joint_twist_density
from .jit import kernel
from .layout import E_BEND, E_TWIST, FAST

NO_FRACTURE = -1

COH_VERTEX, COH_END_STEP = 0, 1
COH_T0, COH_EB0, COH_ET0, COH_START = 3, 4, 5, 6
N_COH_REAL = 7
COH_WORK, COH_LAST_Q, COH_LAST_SCALE = 0, 1, 2


@kernel(inline="always")
def stress_squared(code, kappa2, tw, E, mu, r):
    """Square of the effective stress [Pa^2] of criterion `code` (0 paper Eq. 2, 1 von Mises Eq. 4,
    2 principal Eq. 5, see fracture.py) for kappa^2 [1/m^2] and tw [rad/m]: the one place the
    criteria are written."""
    a2 = E * E * kappa2
    b2 = mu * mu * tw * tw
    if code == 0:
        return r * r * (0.25 * a2 + 0.5 * b2)
    elif code == 1:
        return r * r * (0.25 * a2 + 0.75 * b2)
    return r * r * (b2 + a2 + math.sqrt(a2) * math.sqrt(a2 + 2.0 * b2))


@kernel(inline="always")
def joint_stress_squared(code, i, kb, theta, ref_twist, inv_joint_length, E, mu, r):
    """Square of the effective stress [Pa^2] at joint i (arrays of a Geometry: a function called
    per joint takes arrays, not the whole Geometry, which would be copied at every call)."""
    kappa2 = joint_curvature_squared(i, kb, inv_joint_length)
    tw = joint_twist_density(i, theta, ref_twist, inv_joint_length)
    return stress_squared(code, kappa2, tw, E, mu, r)


@kernel()
def find_fracture(rule, geo):
    """(vertex, stress [Pa]) of the candidate joint most over its critical stress (FractureRule),
    or (NO_FRACTURE, 0) if every candidate is below it."""
    candidate, inv_sigma_c2 = rule.candidate, rule.inv_sigma_c2
    kb, theta, ref_twist, inv_joint = geo.kb, geo.theta, geo.ref_twist, geo.inv_joint_length
    code, E, mu, r = rule.code, rule.youngs, rule.shear, rule.radius
    best = NO_FRACTURE
    best_ratio = 1.0
    best_sq = 0.0
    for i in range(1, candidate.shape[0] - 1):
        if not candidate[i]:
            continue
        sq = joint_stress_squared(code, i, kb, theta, ref_twist, inv_joint, E, mu, r)
        ratio = sq * inv_sigma_c2[i]
        if ratio >= best_ratio:
            best, best_ratio, best_sq = i, ratio, sq
    return best, math.sqrt(best_sq)


@kernel()
def find_fracture_averaged(rule, geo, step):
    """As find_fracture, with the incubation-time criterion: the stress averaged over the last
    rule.ring.shape[1] checks (ring (M, n) holds them, ring_sum (M,) their sums; ring_info = (next
    slot, last step recorded)) must reach the critical stress. A single slot is the instantaneous rule."""
    ring, ring_sum, ring_info = rule.ring, rule.ring_sum, rule.ring_info
    n_avg = ring.shape[1]
    if n_avg <= 1:
        return find_fracture(rule, geo)
    candidate, inv_sigma_c2 = rule.candidate, rule.inv_sigma_c2
    kb, theta, ref_twist, inv_joint = geo.kb, geo.theta, geo.ref_twist, geo.inv_joint_length
    code, E, mu, r = rule.code, rule.youngs, rule.shear, rule.radius
    slot = ring_info[0]
    record = step > ring_info[1]
    inv_n = 1.0 / n_avg
    best = NO_FRACTURE
    best_ratio = 1.0
    best_stress = 0.0
    for i in range(1, candidate.shape[0] - 1):
        if not candidate[i]:
            continue
        if record:
            stress = math.sqrt(joint_stress_squared(code, i, kb, theta, ref_twist, inv_joint,
                                                    E, mu, r))
            ring_sum[i] += stress - ring[i, slot]
            ring[i, slot] = stress
        mean = ring_sum[i] * inv_n
        ratio = mean * mean * inv_sigma_c2[i]
        if ratio >= best_ratio:
            best, best_ratio, best_stress = i, ratio, mean
    if record:
        ring_info[0] = (slot + 1) % n_avg
        ring_info[1] = step
    return best, best_stress


@kernel()
def release_scale(time, start, opening_time):
    """Fraction of the crack-start moments still carried at time [s]: 1/2 (1 + cos(pi (t - t0) / tau)), 0 after tau."""
    u = (time - start) / opening_time
    if u <= 0.0:
        return 1.0
    if u >= 1.0:
        return 0.0
    return 0.5 * (1.0 + math.cos(math.pi * u))


@kernel(fastmath=FAST)
def cohesive_forces(op, time, geo, stiffness, force, torque, energy, accumulate):
    """Replace the elastic moments of opening joints (Openings) by their decaying crack-start
    moments (forces, torques and energy[3:5] corrected in place); with accumulate, add the work
    the decay released."""
    coh_int, coh_real, coh_state, opening_time = op.steps, op.start, op.state, op.opening_time
    theta, tangent, length, kb = geo.theta, geo.tangent, geo.length, geo.kb
    ref_twist, rest_length = geo.ref_twist, geo.rest_length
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


