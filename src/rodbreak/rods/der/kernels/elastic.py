"""The elastic energy of the discrete rod, term by term: energy, gradient (internal_forces) and
analytic Hessian (assemble_hessian), for a circular section (bending does not involve the
material frame). a = e_{i-1}, b = e_i are the edges at joint i, t = e / |e|, l_i = lbar_{i-1} + lbar_i.

stretch, edge e:  E = 1/2 EA lbar (|e| / lbar - 1)^2,   g_e = EA (|e| / lbar - 1) t
                  dg_e/de = EA [t t^T / lbar + (|e| / lbar - 1) (I - t t^T) / |e|]   (stretch_block)

bend, joint i:    E = (EI / l_i) |kb|^2,  kb = 2 a x b / den,  den = |a||b| + a . b
                  g = (2 EI / l_i) J^T kb, J = dkb/d(a, b) = [-(2 [b]x + kb p_a^T) / den,
                  (2 [a]x - kb p_b^T) / den], p_a = (|b| / |a|) a + b, p_b = (|a| / |b|) b + a
                  d^2E = (EI / l_i) (2 J^T J + 2 S),   S = sum_k kb_k d^2 kb_k =
                      (2 / den) X - (2 / den^2) (v p^T + p v^T) - (|kb|^2 / den) d^2den
                      + (2 |kb|^2 / den^2) p p^T                                 (bend_hessian)
                  v = (b x kb, kb x a),  p = (p_a, p_b),  X = [[0, -[kb]x], [[kb]x, 0]],
                  d^2den = [[(|b|/|a|)(I - t_a t_a^T), t_a t_b^T + I], [t_b t_a^T + I, (|a|/|b|)(I - t_b t_b^T)]]

twist, joint i:   E = (GJ / l_i) m^2,  m = theta_i - theta_{i-1} + ref_twist_i,
                  dm/d(a, b, theta_{i-1}, theta_i) = w = (kb / (2|a|), kb / (2|b|), -1, 1), g = (2 GJ m / l_i) w
                  dg/dq = (2 GJ / l_i) (w w^T + m Dw),  Dw = Jacobian of (kb / (2|a|), kb / (2|b|)):
                  [[J_a / (2|a|) - kb t_a^T / (2|a|^2), J_b / (2|a|)],
                   [J_a / (2|b|), J_b / (2|b|) - kb t_b^T / (2|b|^2)]]                (twist_hessian)
                  (Dw is not symmetric: the reference twist is not a function of the vertices alone,
                  its holonomy makes the Jacobian of the exact first variation non-symmetric.)

stage s, edge j:  E = GJ psi^2 / lbar_j, psi = theta_j + offset - angle (a rotary stage at a rod end,
                  half a Voronoi cell); g_theta = 2 GJ psi / lbar_j plus the force of the offset
                  turning when the end edge tilts towards the axis; d^2E/dtheta_j^2 = 2 GJ / lbar_j
                  (theta-theta only: the offset does not change under hinged-end motions, where the
                  end edge turns about the stage axis).

Degrees of freedom of the Hessian are interleaved per vertex, q = [x_0, y_0, z_0, theta_0, x_1,
..., theta_{M-2}, x_{M-1}, y_{M-1}, z_{M-1}] (4 M - 1 entries). H[r, c] = d g_r / d q_c, the
Jacobian of g = -(force, torque) with the reference frames carried by time-parallel transport.
Edge blocks map to vertices by a = x_i - x_{i-1}, b = x_{i+1} - x_i. The band layout is that of
scipy.linalg.solve_banded with BANDWIDTH sub- and super-diagonals: band[BANDWIDTH + r - c, c] = H[r, c].
"""

from __future__ import annotations

import math

import numpy as np

from .frames import cross3, joint_twist, stage_twist
from ...jit import inner_kernel, kernel
from ...layout import E_BEND, E_STRETCH, E_TWIST, FAST

#: Sub- and super-diagonals of the banded Hessian (a joint couples DOFs 4(i-1) .. 4(i+1)+2).
BANDWIDTH = 10
DOF_PER_VERTEX = 4


# --- gradients: forces and torques ---------------------------------------------------------

@inner_kernel(fastmath=FAST)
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


@kernel(fastmath=FAST)
def internal_forces(geo, stiffness, bc, force, torque, energy):
    """Forces (M,3) [N] and torques (M-1,) [N m] of all elastic terms of a Geometry under a
    Boundary's stages; energy[2:5] gets stretch, bend, twist [J]. stiffness = (EA, EI, GJ).

    The terms are fused into two loops (edges, joints) for speed; their Hessians follow below.
    """
    theta, link_on, tangent, length = geo.theta, geo.link_on, geo.tangent, geo.length
    kb, ref_twist, d1, rest_length = geo.kb, geo.ref_twist, geo.d1, geo.rest_length
    inv_length, inv_rest, inv_joint = geo.inv_length, geo.inv_rest_length, geo.inv_joint_length
    stage_link, stage_axis, stage_angle = bc.stage_link, bc.stage_axis, bc.stage_angle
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
        strain = length[j] * inv_rest[j] - 1.0
        e_stretch += 0.5 * ea * rest_length[j] * strain * strain
        f = ea * strain
        for k in range(3):
            force[j, k] += f * tangent[j, k]
            force[j + 1, k] -= f * tangent[j, k]
    for i in range(1, n_links):
        if not (link_on[i - 1] and link_on[i]):
            continue
        inv_a, inv_b = inv_length[i - 1], inv_length[i]
        tax, tay, taz = tangent[i - 1, 0], tangent[i - 1, 1], tangent[i - 1, 2]
        tbx, tby, tbz = tangent[i, 0], tangent[i, 1], tangent[i, 2]
        kx, ky, kz = kb[i, 0], kb[i, 1], kb[i, 2]
        k2 = kx * kx + ky * ky + kz * kz
        inv_vor = inv_joint[i]
        # bending: gradients of EI |kb|^2 / vor with respect to the edges a = e_{i-1}, b = e_i;
        # with unit tangents (a = |a| t_a, den = |a||b|(1 + t_a . t_b)):
        # dE/da = 2 cb / (|a|(1 + c)) (2 t_b x kb - |kb|^2 (t_a + t_b)), dE/db likewise with kb x t_a;
        # |kb| = 2 tan(phi / 2) for the turning angle phi, so 2 / (1 + c) = 1 + |kb|^2 / 4 (no division)
        cb = ei * inv_vor
        e_bend += cb * k2
        h = cb * (1.0 + 0.25 * k2)
        bkx, bky, bkz = cross3(tbx, tby, tbz, kx, ky, kz)
        kax, kay, kaz = cross3(kx, ky, kz, tax, tay, taz)
        sx, sy, sz = k2 * (tax + tbx), k2 * (tay + tby), k2 * (taz + tbz)
        ga, gb = h * inv_a, h * inv_b
        gax = ga * (2.0 * bkx - sx)
        gay = ga * (2.0 * bky - sy)
        gaz = ga * (2.0 * bkz - sz)
        gbx = gb * (2.0 * kax - sx)
        gby = gb * (2.0 * kay - sy)
        gbz = gb * (2.0 * kaz - sz)
        # twist: m = theta_i - theta_{i-1} + ref_twist_i, dm/de_{i-1} = kb / (2|a|), dm/de_i = kb / (2|b|)
        m = joint_twist(i, theta, ref_twist)
        ct = gj * inv_vor
        e_twist += ct * m * m
        dedm = 2.0 * ct * m
        torque[i] -= dedm
        torque[i - 1] += dedm
        wa = 0.5 * dedm * inv_a
        wb = 0.5 * dedm * inv_b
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
        e_twist += gj * psi * psi * inv_rest[j]
        dedpsi = 2.0 * gj * psi * inv_rest[j]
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




# --- Hessians, term by term, and their assembly into the band -------------------------------

@inner_kernel()
def cross_matrix(v, out):
    """[v]x (3, 3), the matrix with [v]x u = v x u, written into out."""
    out[0, 0] = 0.0
    out[0, 1] = -v[2]
    out[0, 2] = v[1]
    out[1, 0] = v[2]
    out[1, 1] = 0.0
    out[1, 2] = -v[0]
    out[2, 0] = -v[1]
    out[2, 1] = v[0]
    out[2, 2] = 0.0


@inner_kernel()
def stretch_block(tangent, length, rest_length, ea, out):
    """dg_e/de (3, 3) [N/m] of the stretch energy of one edge (gradient EA (|e|/lbar - 1) t)."""
    strain = length / rest_length - 1.0
    c_par = ea / rest_length
    c_perp = ea * strain / length
    for p in range(3):
        for q in range(3):
            tt = tangent[p] * tangent[q]
            out[p, q] = c_par * tt + c_perp * ((1.0 if p == q else 0.0) - tt)


@inner_kernel()
def curvature_binormal_jacobian(a, b, kb, jac):
    """jac (3, 6) = dkb/d(a, b) for kb = 2 a x b / (|a||b| + a.b) [1/m]."""
    la = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    lb = math.sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2])
    den = la * lb + a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    ra, rb = lb / la, la / lb
    cx = np.empty((3, 3))
    cross_matrix(b, cx)
    for p in range(3):
        for q in range(3):
            jac[p, q] = -(2.0 * cx[p, q] + kb[p] * (ra * a[q] + b[q])) / den
    cross_matrix(a, cx)
    for p in range(3):
        for q in range(3):
            jac[p, 3 + q] = (2.0 * cx[p, q] - kb[p] * (rb * b[q] + a[q])) / den


@inner_kernel()
def bend_hessian(a, b, kb, cb, jac, out):
    """d^2/d(a, b)^2 (6, 6) [N/m] of cb |kb|^2 (cb = EI / l_i [N m]); jac = dkb/d(a, b) (3, 6)."""
    la = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    lb = math.sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2])
    den = la * lb + a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    k2 = kb[0] * kb[0] + kb[1] * kb[1] + kb[2] * kb[2]
    ra, rb = lb / la, la / lb
    p = np.empty(6)
    v = np.empty(6)
    for k in range(3):
        p[k] = ra * a[k] + b[k]
        p[3 + k] = rb * b[k] + a[k]
    v[0] = b[1] * kb[2] - b[2] * kb[1]
    v[1] = b[2] * kb[0] - b[0] * kb[2]
    v[2] = b[0] * kb[1] - b[1] * kb[0]
    v[3] = kb[1] * a[2] - kb[2] * a[1]
    v[4] = kb[2] * a[0] - kb[0] * a[2]
    v[5] = kb[0] * a[1] - kb[1] * a[0]
    ta = np.empty(3)
    tb = np.empty(3)
    for k in range(3):
        ta[k] = a[k] / la
        tb[k] = b[k] / lb
    kx = np.empty((3, 3))
    cross_matrix(kb, kx)
    c1 = 2.0 / (den * den)
    c2 = k2 / den
    c3 = 2.0 * k2 / (den * den)
    for r in range(6):
        for c in range(6):
            jj = jac[0, r] * jac[0, c] + jac[1, r] * jac[1, c] + jac[2, r] * jac[2, c]
            # second derivative of den, block by block
            pr, pc = r % 3, c % 3
            eye = 1.0 if pr == pc else 0.0
            if r < 3 and c < 3:
                dd = ra * (eye - ta[pr] * ta[pc])
                xx = 0.0
            elif r >= 3 and c >= 3:
                dd = rb * (eye - tb[pr] * tb[pc])
                xx = 0.0
            elif r < 3:
                dd = ta[pr] * tb[pc] + eye
                xx = -kx[pr, pc]
            else:
                dd = tb[pr] * ta[pc] + eye
                xx = kx[pr, pc]
            s = (2.0 / den) * xx - c1 * (v[r] * p[c] + p[r] * v[c]) - c2 * dd + c3 * p[r] * p[c]
            out[r, c] = cb * (2.0 * jj + 2.0 * s)


@inner_kernel()
def twist_hessian(a, b, kb, m, ct, jac, out):
    """Jacobian (8, 8) of the gradient of ct m^2 over (a, b, theta_{i-1}, theta_i), ct = GJ / l_i [N m]."""
    la = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    lb = math.sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2])
    w = np.empty(8)
    for k in range(3):
        w[k] = kb[k] / (2.0 * la)
        w[3 + k] = kb[k] / (2.0 * lb)
    w[6] = -1.0
    w[7] = 1.0
    c = 2.0 * ct
    for r in range(8):
        for q in range(8):
            out[r, q] = c * w[r] * w[q]
    cm = c * m
    for p in range(3):
        for q in range(3):
            out[p, q] += cm * (jac[p, q] / (2.0 * la) - kb[p] * a[q] / (2.0 * la * la * la))
            out[p, 3 + q] += cm * jac[p, 3 + q] / (2.0 * la)
            out[3 + p, q] += cm * jac[p, q] / (2.0 * lb)
            out[3 + p, 3 + q] += cm * (jac[p, 3 + q] / (2.0 * lb) - kb[p] * b[q] / (2.0 * lb * lb * lb))


@inner_kernel()
def joint_to_vertices(h_local, out):
    """Map a (8, 8) block over (a, b, theta_{i-1}, theta_i) to (11, 11) over
    (x_{i-1}, x_i, x_{i+1}, theta_{i-1}, theta_i) with a = x_i - x_{i-1}, b = x_{i+1} - x_i."""
    t = np.empty((8, 11))
    for r in range(8):
        for k in range(3):
            t[r, k] = -h_local[r, k]
            t[r, 3 + k] = h_local[r, k] - h_local[r, 3 + k]
            t[r, 6 + k] = h_local[r, 3 + k]
        t[r, 9] = h_local[r, 6]
        t[r, 10] = h_local[r, 7]
    for c in range(11):
        for k in range(3):
            out[k, c] = -t[k, c]
            out[3 + k, c] = t[k, c] - t[3 + k, c]
            out[6 + k, c] = t[3 + k, c]
        out[9, c] = t[6, c]
        out[10, c] = t[7, c]


@inner_kernel()
def add_to_band(band, rows, block, n):
    """band[BANDWIDTH + rows[r] - rows[c], rows[c]] += block[r, c] for an (n, n) block."""
    for r in range(n):
        for c in range(n):
            band[BANDWIDTH + rows[r] - rows[c], rows[c]] += block[r, c]


@kernel()
def assemble_hessian(geo, stiffness, stage_link, band):
    """Banded Hessian (2 BANDWIDTH + 1, 4M - 1) of stretch, bend, twist and stage energies of a
    Geometry (SI units; stages on the edges stage_link (S,))."""
    link_on, tangent, length, kb = geo.link_on, geo.tangent, geo.length, geo.kb
    ref_twist, theta, rest_length = geo.ref_twist, geo.theta, geo.rest_length
    ea, ei, gj = stiffness[0], stiffness[1], stiffness[2]
    n_links = link_on.shape[0]
    band[:, :] = 0.0
    block3 = np.empty((3, 3))
    rows3 = np.empty(6, dtype=np.int64)
    edge_block = np.empty((6, 6))
    jac = np.empty((3, 6))
    hb = np.empty((6, 6))
    ht = np.empty((8, 8))
    hv = np.empty((11, 11))
    rows11 = np.empty(11, dtype=np.int64)
    tj = np.empty(3)
    a = np.empty(3)
    b = np.empty(3)
    kv = np.empty(3)
    for j in range(n_links):
        if not link_on[j]:
            continue
        for k in range(3):
            tj[k] = tangent[j, k]
        stretch_block(tj, length[j], rest_length[j], ea, block3)
        for p in range(3):
            for q in range(3):
                edge_block[p, q] = block3[p, q]
                edge_block[3 + p, 3 + q] = block3[p, q]
                edge_block[p, 3 + q] = -block3[p, q]
                edge_block[3 + p, q] = -block3[p, q]
        for k in range(3):
            rows3[k] = 4 * j + k
            rows3[3 + k] = 4 * (j + 1) + k
        add_to_band(band, rows3, edge_block, rows3.shape[0])  # (a count, not a literal: one compile)
    for i in range(1, n_links):
        if not (link_on[i - 1] and link_on[i]):
            continue
        for k in range(3):
            a[k] = tangent[i - 1, k] * length[i - 1]
            b[k] = tangent[i, k] * length[i]
            kv[k] = kb[i, k]
        vor = rest_length[i - 1] + rest_length[i]
        curvature_binormal_jacobian(a, b, kv, jac)
        bend_hessian(a, b, kv, ei / vor, jac, hb)
        m = joint_twist(i, theta, ref_twist)
        twist_hessian(a, b, kv, m, gj / vor, jac, ht)
        for p in range(6):
            for q in range(6):
                ht[p, q] += hb[p, q]
        joint_to_vertices(ht, hv)
        for k in range(3):
            rows11[k] = 4 * (i - 1) + k
            rows11[3 + k] = 4 * i + k
            rows11[6 + k] = 4 * (i + 1) + k
        rows11[9] = 4 * (i - 1) + 3
        rows11[10] = 4 * i + 3
        add_to_band(band, rows11, hv, rows11.shape[0])
    for s in range(stage_link.shape[0]):
        j = stage_link[s]
        band[BANDWIDTH, 4 * j + 3] += 2.0 * gj / rest_length[j]


@kernel()
def interleave(vertex_values, link_values, out):
    """Pack (M, 3) vertex and (M-1,) link values into the DOF vector (4M - 1,)."""
    n = vertex_values.shape[0]
    for i in range(n):
        for k in range(3):
            out[4 * i + k] = vertex_values[i, k]
        if i < n - 1:
            out[4 * i + 3] = link_values[i]


@kernel()
def deinterleave(dofs, vertex_values, link_values):
    """Unpack the DOF vector (4M - 1,) into (M, 3) vertex and (M-1,) link values."""
    n = vertex_values.shape[0]
    for i in range(n):
        for k in range(3):
            vertex_values[i, k] = dofs[4 * i + k]
        if i < n - 1:
            link_values[i] = dofs[4 * i + 3]


@kernel()
def eliminate_dofs(band, fixed):
    """Replace the rows and columns of the fixed DOFs (K,) by those of the identity, in place."""
    n = band.shape[1]
    for f in range(fixed.shape[0]):
        c = fixed[f]
        for r in range(max(0, c - BANDWIDTH), min(n, c + BANDWIDTH + 1)):
            band[BANDWIDTH + r - c, c] = 0.0   # column c
            band[BANDWIDTH + c - r, r] = 0.0   # row c
        band[BANDWIDTH, c] = 1.0


