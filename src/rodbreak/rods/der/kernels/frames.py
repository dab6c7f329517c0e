"""Frames of the discrete rod: tangents, time-parallel transport, curvature binormals,
reference twist, rotary stages, and the curvature and twist density at the joints.

A joint is an interior vertex i whose links i-1 and i are both edges; it carries the curvature
binormal kb_i = 2 e_{i-1} x e_i / (|e_{i-1}||e_i| + e_{i-1} . e_i) and the reference twist. Its
curvature is 2 |kb_i| / l_i and its twist density 2 m_i / l_i, l_i = lbar_{i-1} + lbar_i: computed
here once (joint_curvature_squared, joint_curvature, joint_twist_density) for every user.
"""

from __future__ import annotations

import math

from ...jit import inner_kernel, kernel
from ...layout import FAST

#: largest tangent of a reference-twist change per update taken by its series (update_frames)
SMALL_TURN = 1e-2


@inner_kernel(fastmath=FAST)
def cross3(ax, ay, az, bx, by, bz):
    """Cross product of two 3-vectors given by components."""
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@kernel(fastmath=FAST)
def transport(ux, uy, uz, ax, ay, az, bx, by, bz):
    """Parallel transport of u from unit tangent a to unit tangent b (the rotation about a x b):
    R u = c u + k x u + (k . u) k / (1 + c), k = a x b, c = a . b (no square root)."""
    kx, ky, kz = cross3(ax, ay, az, bx, by, bz)
    c = ax * bx + ay * by + az * bz
    wx, wy, wz = cross3(kx, ky, kz, ux, uy, uz)
    f = (kx * ux + ky * uy + kz * uz) / (1.0 + c)
    return c * ux + wx + f * kx, c * uy + wy + f * ky, c * uz + wz + f * kz


@kernel(fastmath=FAST, inline="always")
def transport_normal(ux, uy, uz, ax, ay, az, bx, by, bz):
    """transport for u normal to a: R u = u - (u . b) (a + b) / (1 + a . b), the rotation about
    a x b taking a to b (it keeps |u| and makes R u normal to b; two dot products, no cross)."""
    f = (ux * bx + uy * by + uz * bz) / (1.0 + ax * bx + ay * by + az * bz)
    return ux - f * (ax + bx), uy - f * (ay + by), uz - f * (az + bz)


@inner_kernel(fastmath=FAST)
def signed_angle(ux, uy, uz, wx, wy, wz, tx, ty, tz):
    """Angle from u to w about the axis t [rad], in (-pi, pi]."""
    cx, cy, cz = cross3(ux, uy, uz, wx, wy, wz)
    return math.atan2(cx * tx + cy * ty + cz * tz, ux * wx + uy * wy + uz * wz)


@inner_kernel()
def wrap_near(angle, reference):
    """angle + 2 pi k closest to reference [rad]."""
    diff = angle - reference
    while diff > math.pi:
        diff -= 2.0 * math.pi
    while diff <= -math.pi:
        diff += 2.0 * math.pi
    return reference + diff


@inner_kernel()
def joint_on(link_on, i):
    """True if vertex i joins two material edges."""
    return i >= 1 and i < link_on.shape[0] and link_on[i - 1] and link_on[i]


@kernel(fastmath=FAST)
def update_frames(geo):
    """Recompute tangents (M-1,3), lengths and their inverses from x, time-parallel-transport d1,
    then kb and ref_twist at joints (Geometry, in place).

    At a joint, with k = t_{i-1} x t_i and c = t_{i-1} . t_i, kb = 2 k / (1 + c) (the same as
    2 e_{i-1} x e_i / (|e_{i-1}||e_i| + e_{i-1} . e_i)) and the transport of d1_{i-1}, normal to
    t_{i-1}, onto t_i is d1 - (d1 . t_i) (t_{i-1} + t_i) / (1 + c) (transport_normal), sharing
    1 / (1 + c) with kb; no square root. The
    reference twist, the angle phi from that transported director to d1_i, moves little in a
    step: from its cosine and sine and those kept of the old angle, the change is the arctangent
    of a small ratio z (a series to z^7, exact to 1e-19 for |z| < SMALL_TURN); atan2 otherwise."""
    x, link_on, tangent, length, d1, kb, ref_twist = (geo.x, geo.link_on, geo.tangent, geo.length,
                                                      geo.d1, geo.kb, geo.ref_twist)
    ref_cos, ref_sin, inv_length = geo.ref_cos, geo.ref_sin, geo.inv_length
    n_links = link_on.shape[0]
    for j in range(n_links):
        if not link_on[j]:
            continue
        ex = x[j + 1, 0] - x[j, 0]
        ey = x[j + 1, 1] - x[j, 1]
        ez = x[j + 1, 2] - x[j, 2]
        ell = math.sqrt(ex * ex + ey * ey + ez * ez)
        inv = 1.0 / ell
        tx, ty, tz = ex * inv, ey * inv, ez * inv
        ux, uy, uz = transport_normal(d1[j, 0], d1[j, 1], d1[j, 2], tangent[j, 0], tangent[j, 1],
                                      tangent[j, 2], tx, ty, tz)
        p = ux * tx + uy * ty + uz * tz
        ux -= p * tx
        uy -= p * ty
        uz -= p * tz
        u2 = ux * ux + uy * uy + uz * uz
        if abs(u2 - 1.0) < 1e-8:   # one Newton step for 1 / sqrt(u2) is exact to rounding here
            scale = 1.5 - 0.5 * u2
        else:
            scale = 1.0 / math.sqrt(u2)
        d1[j, 0], d1[j, 1], d1[j, 2] = ux * scale, uy * scale, uz * scale
        tangent[j, 0], tangent[j, 1], tangent[j, 2] = tx, ty, tz
        length[j] = ell
        inv_length[j] = inv
    for i in range(1, n_links):
        if not (link_on[i - 1] and link_on[i]):
            kb[i, 0] = kb[i, 1] = kb[i, 2] = 0.0
            ref_twist[i] = 0.0
            ref_cos[i], ref_sin[i] = 1.0, 0.0
            continue
        ax, ay, az = tangent[i - 1, 0], tangent[i - 1, 1], tangent[i - 1, 2]
        bx, by, bz = tangent[i, 0], tangent[i, 1], tangent[i, 2]
        kx, ky, kz = cross3(ax, ay, az, bx, by, bz)
        c = ax * bx + ay * by + az * bz
        g = 2.0 / (1.0 + c)
        kbx, kby, kbz = g * kx, g * ky, g * kz
        kb[i, 0], kb[i, 1], kb[i, 2] = kbx, kby, kbz
        ux, uy, uz = d1[i - 1, 0], d1[i - 1, 1], d1[i - 1, 2]
        f = 0.5 * g * (ux * bx + uy * by + uz * bz)   # transport_normal with 1 / (1 + c) = g / 2
        px, py, pz = ux - f * (ax + bx), uy - f * (ay + by), uz - f * (az + bz)
        qx, qy, qz = d1[i, 0], d1[i, 1], d1[i, 2]
        nx, ny, nz = cross3(px, py, pz, qx, qy, qz)
        sin_phi = nx * bx + ny * by + nz * bz
        cos_phi = px * qx + py * qy + pz * qz
        sin_turn = sin_phi * ref_cos[i] - cos_phi * ref_sin[i]
        cos_turn = cos_phi * ref_cos[i] + sin_phi * ref_sin[i]
        if cos_turn > 0.0 and abs(sin_turn) < SMALL_TURN * cos_turn:
            z = sin_turn / cos_turn
            z2 = z * z
            ref_twist[i] += z * (1.0 - z2 * (1.0 / 3.0 - z2 * (0.2 - z2 / 7.0)))
        else:
            ref_twist[i] = wrap_near(math.atan2(sin_phi, cos_phi), ref_twist[i])
        ref_cos[i], ref_sin[i] = cos_phi, sin_phi


@kernel()
def stage_offset(axis, d1, tangent, j):
    """Angle from the stage axis (projected normal to edge j) to d1[j] about t[j] [rad]."""
    tx, ty, tz = tangent[j, 0], tangent[j, 1], tangent[j, 2]
    p = axis[0] * tx + axis[1] * ty + axis[2] * tz
    ax, ay, az = axis[0] - p * tx, axis[1] - p * ty, axis[2] - p * tz
    return signed_angle(ax, ay, az, d1[j, 0], d1[j, 1], d1[j, 2], tx, ty, tz)


@inner_kernel()
def stage_twist(theta, d1, tangent, stage_link, stage_axis, stage_angle, s):
    """Twist psi of stage s: material angle of its edge minus the stage angle [rad]."""
    j = stage_link[s]
    return theta[j] + stage_offset(stage_axis[s], d1, tangent, j) - stage_angle[s]


@kernel(inline="always")
def joint_curvature_squared(i, kb, inv_joint_length):
    """Square of the curvature at joint i, (2 |kb_i| / (lbar_{i-1} + lbar_i))^2 [1/m^2]
    (inv_joint_length of a Geometry)."""
    inv = 2.0 * inv_joint_length[i]
    return (kb[i, 0] ** 2 + kb[i, 1] ** 2 + kb[i, 2] ** 2) * (inv * inv)


@kernel(inline="always")
def joint_curvature(i, kb, inv_joint_length):
    """Curvature at joint i, 2 |kb_i| / (lbar_{i-1} + lbar_i) [1/m]."""
    return math.sqrt(joint_curvature_squared(i, kb, inv_joint_length))


@kernel(inline="always")
def joint_twist(i, theta, ref_twist):
    """The twist m_i = theta_i - theta_{i-1} + ref_twist_i at joint i [rad]: the one place it is written."""
    return theta[i] - theta[i - 1] + ref_twist[i]


@kernel(inline="always")
def joint_twist_density(i, theta, ref_twist, inv_joint_length):
    """Twist density at joint i, 2 m_i / (lbar_{i-1} + lbar_i) [rad/m] (m_i: joint_twist)."""
    return 2.0 * joint_twist(i, theta, ref_twist) * inv_joint_length[i]


@kernel(inline="always")
def joint_measures_at(geo, i):
    """(curvature squared [1/m^2], twist density [rad/m]) at joint i of a Geometry: what the
    stress criteria read (model.criteria)."""
    return (joint_curvature_squared(i, geo.kb, geo.inv_joint_length),
            joint_twist_density(i, geo.theta, geo.ref_twist, geo.inv_joint_length))


@inner_kernel()
def joint_curvatures(geo, curvature):
    """Curvature [1/m] at each vertex (M,) of a Geometry, zero where undefined (joint_measures
    without the twist)."""
    link_on = geo.link_on
    curvature[0] = 0.0
    for i in range(1, link_on.shape[0]):
        if link_on[i - 1] and link_on[i]:
            curvature[i] = joint_curvature(i, geo.kb, geo.inv_joint_length)
        else:
            curvature[i] = 0.0
    curvature[link_on.shape[0]] = 0.0


@kernel()
def joint_measures(geo, bc, curvature, twist_density):
    """Curvature [1/m] and twist density [rad/m] at each vertex (M,) of a Geometry under a
    Boundary's stages; zero where undefined."""
    link_on = geo.link_on
    n_links = link_on.shape[0]
    for i in range(curvature.shape[0]):
        curvature[i] = 0.0
        twist_density[i] = 0.0
    for i in range(1, n_links):
        if not (link_on[i - 1] and link_on[i]):
            continue
        curvature[i] = joint_curvature(i, geo.kb, geo.inv_joint_length)
        twist_density[i] = joint_twist_density(i, geo.theta, geo.ref_twist, geo.inv_joint_length)
    for s in range(bc.stage_link.shape[0]):
        j = bc.stage_link[s]
        psi = stage_twist(geo.theta, geo.d1, geo.tangent, bc.stage_link, bc.stage_axis,
                          bc.stage_angle, s)
        vertex = j if bc.stage_sign[s] > 0 else j + 1
        twist_density[vertex] = 2.0 * bc.stage_sign[s] * psi / geo.rest_length[j]
