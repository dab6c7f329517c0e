"""Frames of the discrete rod: tangents, time-parallel transport, curvature binormals,
reference twist, rotary stages, and the curvature and twist density at the joints.

A joint is an interior vertex i whose links i-1 and i are both edges; it carries the curvature
binormal kb_i = 2 e_{i-1} x e_i / (|e_{i-1}||e_i| + e_{i-1} . e_i) and the reference twist. Its
curvature is 2 |kb_i| / l_i and its twist density 2 m_i / l_i, l_i = lbar_{i-1} + lbar_i: computed
here once (joint_curvature, joint_twist_density) for every user.
"""

from __future__ import annotations

import math

from numba import njit

from .layout import FAST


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
def update_frames(geo):
    """Recompute tangents (M-1,3) and lengths from x, time-parallel-transport d1, then kb and ref_twist at joints (Geometry, in place)."""
    x, link_on, tangent, length, d1, kb, ref_twist = (geo.x, geo.link_on, geo.tangent, geo.length,
                                                      geo.d1, geo.kb, geo.ref_twist)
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


@njit(cache=True)
def joint_curvature(i, kb, rest_length):
    """Curvature at joint i, 2 |kb_i| / (lbar_{i-1} + lbar_i) [1/m]."""
    vor = rest_length[i - 1] + rest_length[i]
    return 2.0 * math.sqrt(kb[i, 0] ** 2 + kb[i, 1] ** 2 + kb[i, 2] ** 2) / vor


@njit(cache=True)
def joint_twist_density(i, theta, ref_twist, rest_length):
    """Twist density at joint i, 2 m_i / (lbar_{i-1} + lbar_i) [rad/m], m_i = theta_i - theta_{i-1} + ref_twist_i."""
    vor = rest_length[i - 1] + rest_length[i]
    return 2.0 * (theta[i] - theta[i - 1] + ref_twist[i]) / vor


@njit(cache=True)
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
        curvature[i] = joint_curvature(i, geo.kb, geo.rest_length)
        twist_density[i] = joint_twist_density(i, geo.theta, geo.ref_twist, geo.rest_length)
    for s in range(bc.stage_link.shape[0]):
        j = bc.stage_link[s]
        psi = stage_twist(geo.theta, geo.d1, geo.tangent, bc.stage_link, bc.stage_axis,
                          bc.stage_angle, s)
        vertex = j if bc.stage_sign[s] > 0 else j + 1
        twist_density[vertex] = 2.0 * bc.stage_sign[s] * psi / geo.rest_length[j]
