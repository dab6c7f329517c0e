"""The elastic energy of the Cosserat rod and its exact gradient: forces on the nodes (lab frame)
and couples on the elements (each in its own material frame).

stretch and shear, element j:  U = 1/2 h_j sigma . S sigma, S = diag(alpha G A, alpha G A, E A);
    n = S sigma (material), its lab vector N = sum_k n_k d_k; force +N on node j, -N on node j+1;
    couple q x n on element j, q = Q_j e_j = h_j (sigma + e3) (a rotation w of the directors,
    Q -> exp(-[w]x) Q in material components, changes sigma by (sigma + e3) x w).
bend and twist, joint i:  U = 1/2 phi . B phi / D_i, B = diag(EI, EI, GJ), M = B phi / D_i;
    with R = Q_{i-1} Q_i^T = exp([phi]x), turning element i by w changes R to R exp([w]x) and phi
    by J_r^{-1}(phi) w; turning element i-1 changes R to exp(-[w]x) R and phi by -J_l^{-1}(phi) w.
    Couples: -J_l^{-1}(phi) M = -(M - phi x M / 2 + c phi x (phi x M)) on element i,
    +J_r^{-1}(phi) M = M + phi x M / 2 + c phi x (phi x M) on element i-1
    (c = frames.log_jacobian_coefficient), in the material frame, which both share for phi.
stage s on element j:  U = GJ psi^2 / h_j (half a Voronoi cell, as the discrete elastic rod's);
    dpsi/dw = (-a3 a1 / p^2, -a3 a2 / p^2, 1), p^2 = a1^2 + a2^2, a the stage axis in the material frame.
"""

from __future__ import annotations

from .frames import log_jacobian_coefficient, stage_twist
from ...jit import inner_kernel, kernel
from ...layout import E_BEND, E_STRETCH, E_TWIST, FAST


@inner_kernel(fastmath=FAST, inline="always")
def add_joint_couple(i, m1, m2, m3, phi, torque):
    """Add the couples of a moment (m1, m2, m3) [N m] conjugate to joint i's rotation vector phi_i
    (minus the gradient of m . phi_i): to element i-1 and element i."""
    p1, p2, p3 = phi[i, 0], phi[i, 1], phi[i, 2]
    u1 = p2 * m3 - p3 * m2
    u2 = p3 * m1 - p1 * m3
    u3 = p1 * m2 - p2 * m1
    w1 = p2 * u3 - p3 * u2
    w2 = p3 * u1 - p1 * u3
    w3 = p1 * u2 - p2 * u1
    c = log_jacobian_coefficient((p1 * p1 + p2 * p2 + p3 * p3) ** 0.5)
    torque[i - 1, 0] += m1 + 0.5 * u1 + c * w1
    torque[i - 1, 1] += m2 + 0.5 * u2 + c * w2
    torque[i - 1, 2] += m3 + 0.5 * u3 + c * w3
    torque[i, 0] -= m1 - 0.5 * u1 + c * w1
    torque[i, 1] -= m2 - 0.5 * u2 + c * w2
    torque[i, 2] -= m3 - 0.5 * u3 + c * w3


@kernel(fastmath=FAST)
def internal_forces(geo, const, bc, force, torque, energy):
    """Forces (M, 3) [N] on the nodes and couples (M-1, 3) [N m] on the elements (material frames) of
    all elastic terms of a Geometry (update_geometry done) under a Boundary's stages; energy[2:5]
    gets stretch and shear, bend, twist [J]."""
    d1, d2, d3, link_on = geo.d1, geo.d2, geo.d3, geo.link_on
    strain, rest_length, phi, inv_vor = geo.strain, geo.rest_length, geo.phi, geo.inv_voronoi
    s1, s2, s3 = const.shear[0], const.shear[1], const.shear[2]
    b1, b2, b3 = const.bend[0], const.bend[1], const.bend[2]
    n_links = link_on.shape[0]
    for i in range(force.shape[0]):
        force[i, 0] = force[i, 1] = force[i, 2] = 0.0
    for j in range(n_links):
        torque[j, 0] = torque[j, 1] = torque[j, 2] = 0.0
    e_stretch = 0.0
    e_bend = 0.0
    e_twist = 0.0
    for j in range(n_links):
        if not link_on[j]:
            continue
        h = rest_length[j]
        g1, g2, g3 = strain[j, 0], strain[j, 1], strain[j, 2]
        n1, n2, n3 = s1 * g1, s2 * g2, s3 * g3
        e_stretch += 0.5 * h * (n1 * g1 + n2 * g2 + n3 * g3)
        for k in range(3):
            f = n1 * d1[j, k] + n2 * d2[j, k] + n3 * d3[j, k]
            force[j, k] += f
            force[j + 1, k] -= f
        q1, q2, q3 = h * g1, h * g2, h * (g3 + 1.0)
        torque[j, 0] += q2 * n3 - q3 * n2
        torque[j, 1] += q3 * n1 - q1 * n3
        torque[j, 2] += q1 * n2 - q2 * n1
    for i in range(1, n_links):
        if not (link_on[i - 1] and link_on[i]):
            continue
        w = inv_vor[i]
        p1, p2, p3 = phi[i, 0], phi[i, 1], phi[i, 2]
        m1, m2, m3 = b1 * p1 * w, b2 * p2 * w, b3 * p3 * w
        e_bend += 0.5 * (m1 * p1 + m2 * p2)
        e_twist += 0.5 * m3 * p3
        add_joint_couple(i, m1, m2, m3, phi, torque)
    for s in range(bc.stage_link.shape[0]):
        j = bc.stage_link[s]
        psi, a1, a2, a3 = stage_twist(geo, bc, s)
        c = b3 * geo.inv_rest_length[j]
        e_twist += c * psi * psi
        dedpsi = 2.0 * c * psi
        p2 = a1 * a1 + a2 * a2
        if p2 > 0.0:
            torque[j, 0] += dedpsi * a3 * a1 / p2
            torque[j, 1] += dedpsi * a3 * a2 / p2
        torque[j, 2] -= dedpsi
    energy[E_STRETCH] = e_stretch
    energy[E_BEND] = e_bend
    energy[E_TWIST] = e_twist
