"""How an opening crack of the discrete elastic rod sheds its moments (the rule that starts a crack,
model-independent, is in solvers.loop_template; the criteria in model.criteria).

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
from .frames import joint_twist
from ...jit import kernel
from ...layout import E_BEND, E_TWIST, FAST

COH_VERTEX, COH_END_STEP = 0, 1
COH_T0, COH_EB0, COH_ET0, COH_START = 3, 4, 5, 6
N_COH_REAL = 7
COH_WORK, COH_LAST_Q, COH_LAST_SCALE = 0, 1, 2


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
        m = joint_twist(i, theta, ref_twist)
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


