"""Strains and curvatures of the Cosserat rod, the rotary stages, and the measures at the joints.

Element j has the director frame Q_j (rows d1, d2, d3) and the strain sigma_j = Q_j e_j / h_j - e3
(e_j = x_{j+1} - x_j, h_j its rest length; components 1, 2 shear, 3 extension). Joint i, between
elements i-1 and i, has the rotation vector phi_i = log(Q_{i-1} Q_i^T) in the material frame
(the same vector in both elements' frames: it is the axis of their relative rotation);
phi_i / D_i is the discrete curvature (kappa_1, kappa_2 bending, kappa_3 twist), D_i the joint's
Voronoi length (h_{i-1} + h_i) / 2. Its curvature is |phi_1, phi_2| / D_i and its twist density
phi_3 / D_i, computed here once for every user (joint_measures_at).

A rotary stage on an end element grips its twist: psi = wrap(-alpha - angle), alpha the angle of
the stage axis a in the element's section, atan2(a . d2, a . d1); that is, the angle about d3 from
a (projected into the section) to d1, less the stage angle, as for the discrete elastic rod.
"""

from __future__ import annotations

import math

from ...jit import inner_kernel, kernel
from ...layout import FAST

#: below this sine (or angle) the logarithm and its Jacobian are taken from their series
SMALL_SINE = 0.05


@inner_kernel(fastmath=FAST, inline="always")
def rotation_log(r00, r01, r02, r10, r11, r12, r20, r21, r22):
    """The rotation vector (3 floats) of a rotation matrix R = exp([phi]x) (|phi| < pi)."""
    s1 = 0.5 * (r21 - r12)
    s2 = 0.5 * (r02 - r20)
    s3 = 0.5 * (r10 - r01)
    c = 0.5 * (r00 + r11 + r22 - 1.0)
    sn2 = s1 * s1 + s2 * s2 + s3 * s3
    if sn2 < SMALL_SINE * SMALL_SINE and c > 0.0:
        # theta / sin(theta) for theta = asin(sn), to sn^8 (the next term is below 3e-15 here)
        f = 1.0 + sn2 * (1.0 / 6.0 + sn2 * (3.0 / 40.0 + sn2 * (5.0 / 112.0 + sn2 * (35.0 / 1152.0))))
    else:
        sn = math.sqrt(sn2)
        f = math.atan2(sn, c) / sn
    return f * s1, f * s2, f * s3


@inner_kernel(fastmath=FAST, inline="always")
def cos_sin(angle):
    """(cos, sin) of an angle [rad], by their series to the 8th order below 0.01 rad (a step's turn)."""
    if abs(angle) < 0.01:
        a2 = angle * angle
        return (1.0 - a2 * (0.5 - a2 * (1.0 / 24.0 - a2 / 720.0)),
                angle * (1.0 - a2 * (1.0 / 6.0 - a2 * (1.0 / 120.0 - a2 / 5040.0))))
    return math.cos(angle), math.sin(angle)


@inner_kernel(fastmath=FAST, inline="always")
def log_jacobian_coefficient(theta):
    """c(theta) = 1 / theta^2 - (1 + cos theta) / (2 theta sin theta), the [phi]x^2 coefficient of
    the inverse Jacobians of the rotation's logarithm (1/12 + theta^2 / 720 for small theta)."""
    if theta < SMALL_SINE:
        t2 = theta * theta  # the series to theta^4: the next term is below 1e-14 here
        return 1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 / 30240.0)
    return 1.0 / (theta * theta) - (1.0 + math.cos(theta)) / (2.0 * theta * math.sin(theta))


@kernel(fastmath=FAST)
def update_geometry(geo):
    """Element lengths and strains sigma, joint rotation vectors phi (zero at ends and cracks) of a
    Geometry, in place."""
    x, d1, d2, d3, link_on = geo.x, geo.d1, geo.d2, geo.d3, geo.link_on
    strain, length, inv_rest, phi = geo.strain, geo.length, geo.inv_rest_length, geo.phi
    n_links = link_on.shape[0]
    for j in range(n_links):
        if not link_on[j]:
            strain[j, 0] = strain[j, 1] = strain[j, 2] = 0.0
            continue
        ex = x[j + 1, 0] - x[j, 0]
        ey = x[j + 1, 1] - x[j, 1]
        ez = x[j + 1, 2] - x[j, 2]
        length[j] = math.sqrt(ex * ex + ey * ey + ez * ez)
        w = inv_rest[j]
        strain[j, 0] = (d1[j, 0] * ex + d1[j, 1] * ey + d1[j, 2] * ez) * w
        strain[j, 1] = (d2[j, 0] * ex + d2[j, 1] * ey + d2[j, 2] * ez) * w
        strain[j, 2] = (d3[j, 0] * ex + d3[j, 1] * ey + d3[j, 2] * ez) * w - 1.0
    phi[0, 0] = phi[0, 1] = phi[0, 2] = 0.0
    phi[n_links, 0] = phi[n_links, 1] = phi[n_links, 2] = 0.0
    for i in range(1, n_links):
        if not (link_on[i - 1] and link_on[i]):
            phi[i, 0] = phi[i, 1] = phi[i, 2] = 0.0
            continue
        a, b = i - 1, i
        # R = Q_a Q_b^T, R[p, q] = d_p(a) . d_q(b)
        r00 = d1[a, 0] * d1[b, 0] + d1[a, 1] * d1[b, 1] + d1[a, 2] * d1[b, 2]
        r01 = d1[a, 0] * d2[b, 0] + d1[a, 1] * d2[b, 1] + d1[a, 2] * d2[b, 2]
        r02 = d1[a, 0] * d3[b, 0] + d1[a, 1] * d3[b, 1] + d1[a, 2] * d3[b, 2]
        r10 = d2[a, 0] * d1[b, 0] + d2[a, 1] * d1[b, 1] + d2[a, 2] * d1[b, 2]
        r11 = d2[a, 0] * d2[b, 0] + d2[a, 1] * d2[b, 1] + d2[a, 2] * d2[b, 2]
        r12 = d2[a, 0] * d3[b, 0] + d2[a, 1] * d3[b, 1] + d2[a, 2] * d3[b, 2]
        r20 = d3[a, 0] * d1[b, 0] + d3[a, 1] * d1[b, 1] + d3[a, 2] * d1[b, 2]
        r21 = d3[a, 0] * d2[b, 0] + d3[a, 1] * d2[b, 1] + d3[a, 2] * d2[b, 2]
        r22 = d3[a, 0] * d3[b, 0] + d3[a, 1] * d3[b, 1] + d3[a, 2] * d3[b, 2]
        phi[i, 0], phi[i, 1], phi[i, 2] = rotation_log(r00, r01, r02, r10, r11, r12, r20, r21, r22)


@inner_kernel()
def wrap_angle(angle):
    """angle + 2 pi k in (-pi, pi] [rad]."""
    while angle > math.pi:
        angle -= 2.0 * math.pi
    while angle <= -math.pi:
        angle += 2.0 * math.pi
    return angle


@inner_kernel(fastmath=FAST)
def stage_twist(geo, bc, s):
    """(psi [rad], a1, a2, a3): the twist of stage s's element against the stage and the stage axis
    in that element's material frame."""
    j = bc.stage_link[s]
    ax, ay, az = bc.stage_axis[s, 0], bc.stage_axis[s, 1], bc.stage_axis[s, 2]
    d1, d2, d3 = geo.d1, geo.d2, geo.d3
    a1 = ax * d1[j, 0] + ay * d1[j, 1] + az * d1[j, 2]
    a2 = ax * d2[j, 0] + ay * d2[j, 1] + az * d2[j, 2]
    a3 = ax * d3[j, 0] + ay * d3[j, 1] + az * d3[j, 2]
    return wrap_angle(-math.atan2(a2, a1) - bc.stage_angle[s]), a1, a2, a3


@inner_kernel()
def held_rows(bc, vertex):
    """How many velocity-constraint rows hold a node (0 to 3)."""
    count = 0
    for r in range(bc.con_vertex.shape[0]):
        if bc.con_vertex[r] == vertex:
            count += 1
    return count


@kernel(inline="always")
def joint_measures_at(geo, i):
    """(curvature squared [1/m^2], twist density [rad/m]) at joint i of a Geometry: what the stress
    criteria read (model.criteria): (phi_1^2 + phi_2^2) / D_i^2 and phi_3 / D_i."""
    w = geo.inv_voronoi[i]
    return ((geo.phi[i, 0] ** 2 + geo.phi[i, 1] ** 2) * (w * w), geo.phi[i, 2] * w)


@inner_kernel()
def joint_curvatures(geo, curvature):
    """Curvature [1/m] at each node (M,) of a Geometry (zero at ends and cracks: inv_voronoi is 0 there)."""
    for i in range(curvature.shape[0]):
        curvature[i] = math.sqrt(geo.phi[i, 0] ** 2 + geo.phi[i, 1] ** 2) * geo.inv_voronoi[i]


@kernel()
def joint_measures(geo, bc, curvature, twist_density):
    """Curvature [1/m] and twist density [rad/m] at each node (M,) of a Geometry under a Boundary's
    stages (at a stage's end node 2 sign psi / h, as the discrete elastic rod's)."""
    joint_curvatures(geo, curvature)
    for i in range(curvature.shape[0]):
        twist_density[i] = geo.phi[i, 2] * geo.inv_voronoi[i]
    for s in range(bc.stage_link.shape[0]):
        j = bc.stage_link[s]
        psi, _, _, _ = stage_twist(geo, bc, s)
        vertex = j if bc.stage_sign[s] > 0 else j + 1
        twist_density[vertex] = 2.0 * bc.stage_sign[s] * psi * geo.inv_rest_length[j]
