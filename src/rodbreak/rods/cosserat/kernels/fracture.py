"""How an opening crack of the Cosserat rod sheds its joint couple (fracture model "dynamic"; the
rule that starts a crack is solvers.loop_template's, the row layout the discrete elastic rod's,
rods.der.kernels.fracture).

Opening joint steps[k, 0] transmits, instead of its elastic moment B phi / D, the moment it carried
when the crack started scaled by release_scale: start[k] = (m0_1, m0_2, 0, T0, Eb0, Et0, t_start),
m0 = EI (phi_1, phi_2) / D and T0 = GJ phi_3 / D [N m] (conjugate to phi), Eb0, Et0 the joint's
bending and twist energies at the start [J]. Its potential is g Q, Q = m0 . phi + T0 phi_3 - Eb0 - Et0
(equal to the elastic energy at the start); state[k] = (work released [J], last Q, last scale).
"""

from __future__ import annotations

from .elastic import add_joint_couple
from ...der.kernels.fracture import COH_EB0, COH_ET0, COH_LAST_Q, COH_LAST_SCALE, COH_START, COH_T0, \
    COH_VERTEX, COH_WORK, release_scale
from ...jit import kernel
from ...layout import E_BEND, E_TWIST, FAST


@kernel(fastmath=FAST)
def cohesive_forces(op, time, geo, const, torque, energy, accumulate):
    """Replace the elastic couples of opening joints (Openings) by their decaying crack-start moments
    (couples and energy[3:5] corrected in place); with accumulate, add the work the decay released."""
    steps, start, state, opening_time = op.steps, op.start, op.state, op.opening_time
    phi, inv_vor = geo.phi, geo.inv_voronoi
    ei1, ei2, gj = const.bend[0], const.bend[1], const.bend[2]
    for k in range(steps.shape[0]):
        i = steps[k, COH_VERTEX]
        w = inv_vor[i]
        p1, p2, p3 = phi[i, 0], phi[i, 1], phi[i, 2]
        g = release_scale(time, start[k, COH_START], opening_time)
        add_joint_couple(i, g * start[k, 0] - ei1 * p1 * w, g * start[k, 1] - ei2 * p2 * w,
                         g * start[k, COH_T0] - gj * p3 * w, phi, torque)
        q_bend = start[k, 0] * p1 + start[k, 1] * p2 - start[k, COH_EB0]
        q_twist = start[k, COH_T0] * p3 - start[k, COH_ET0]
        energy[E_BEND] += g * q_bend - 0.5 * w * (ei1 * p1 * p1 + ei2 * p2 * p2)
        energy[E_TWIST] += g * q_twist - 0.5 * w * gj * p3 * p3
        q = q_bend + q_twist
        if accumulate:
            state[k, COH_WORK] += (state[k, COH_LAST_SCALE] - g) * 0.5 * (q + state[k, COH_LAST_Q])
        state[k, COH_LAST_Q] = q
        state[k, COH_LAST_SCALE] = g
