"""The compiled time loop and fracture rule, written once for every rod model and criteria table.

The functions here are templates: solvers.compiled compiles them for one rod model and one
criteria table by binding the names below to that model's kernels and the table's criteria
(each binding a module of its own, cached on disk under a name of its own). Nothing here is
called as it stands.

The rule (fracture.py describes it): a rod breaks at a candidate joint where the effective stress
reaches its critical stress; every candidate is checked before every step, the most overstressed
breaks first. The loop: the model's advance (one step of its integrator, opening cracks' moments
included), samples written into the history buffers, a blow-up check every check_every steps.

Arguments are the named containers of the model (state geo, motion inr, constants const) and the
model-independent ones of kernels.arrays: Boundary (bc), FractureRule (rule), Openings (op),
HistoryBuffers (hist), Clock (clk), the energy row (energy).
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from ..rods.layout import N_ENERGY, STATUS_OK, STATUS_OPENED, STATUS_STOPPED

NO_FRACTURE = -1
COH_END_STEP = 1

# --- names bound per model and criteria table (solvers.compiled.build) ----------------------
#: prepare(geo, inr, const, bc, op, time, force, torque, energy): constraints imposed, frames,
#: forces, torques and energy of the state on entry
prepare = None
#: advance(geo, inr, const, bc, op, dt, time_next, force, torque, energy): one step
advance = None
#: kinetic_energy(inr, energy): translational and rotational kinetic energy into their slots
kinetic_energy = None
#: joint_curvatures(geo, curvature), joint_measures(geo, bc, curvature, twist_density): the
#: curvature [1/m] (and twist density [rad/m]) at every vertex, zero where undefined
joint_curvatures = joint_measures = None
#: state_is_bad(geo) -> status: STATUS_OK unless the state is non-finite or blew up
state_is_bad = None
#: force_buffers(geo) -> (force, torque): zeroed arrays of the model's generalised forces
force_buffers = None
#: joint_measures_at(geo, i) -> (kappa^2 [1/m^2], twist density [rad/m]) at joint i (inline)
joint_measures_at = None
#: the criteria's stress_squared kernels by code (model.criteria), unused slots return NaN
criterion_0 = criterion_1 = criterion_2 = criterion_3 = None
criterion_4 = criterion_5 = criterion_6 = criterion_7 = None


def stress_squared(code, kappa2, tw, E, mu, r):
    """Square of the effective stress [Pa^2] of criterion `code` (its position in model.criteria)
    for kappa^2 [1/m^2] and tw [rad/m]."""
    if code == 0:
        return criterion_0(kappa2, tw, E, mu, r)
    if code == 1:
        return criterion_1(kappa2, tw, E, mu, r)
    if code == 2:
        return criterion_2(kappa2, tw, E, mu, r)
    if code == 3:
        return criterion_3(kappa2, tw, E, mu, r)
    if code == 4:
        return criterion_4(kappa2, tw, E, mu, r)
    if code == 5:
        return criterion_5(kappa2, tw, E, mu, r)
    if code == 6:
        return criterion_6(kappa2, tw, E, mu, r)
    if code == 7:
        return criterion_7(kappa2, tw, E, mu, r)
    return math.nan


def no_criterion(kappa2, tw, E, mu, r):
    """An unused slot of the dispatch: NaN."""
    return math.nan


def stress_array(code, kappa, tw, E, mu, r, out):
    """out[k] = effective stress [Pa] of criterion code for kappa[k] [1/m], tw[k] [rad/m] (1-D arrays)."""
    for k in range(out.shape[0]):
        out[k] = math.sqrt(stress_squared(code, kappa[k] * kappa[k], tw[k], E, mu, r))


def find_fracture(rule, geo):
    """(vertex, stress [Pa]) of the candidate joint most over its critical stress (FractureRule),
    or (NO_FRACTURE, 0) if every candidate is below it."""
    candidate, inv_sigma_c2 = rule.candidate, rule.inv_sigma_c2
    code, E, mu, r = rule.code, rule.youngs, rule.shear, rule.radius
    best = NO_FRACTURE
    best_ratio = 1.0
    best_sq = 0.0
    for i in range(1, candidate.shape[0] - 1):
        if not candidate[i]:
            continue
        kappa2, tw = joint_measures_at(geo, i)
        sq = stress_squared(code, kappa2, tw, E, mu, r)
        ratio = sq * inv_sigma_c2[i]
        if ratio >= best_ratio:
            best, best_ratio, best_sq = i, ratio, sq
    return best, math.sqrt(best_sq)


def find_fracture_averaged(rule, geo, step):
    """As find_fracture, with the incubation-time criterion: the stress averaged over the last
    rule.ring.shape[1] checks (ring (M, n) holds them, ring_sum (M,) their sums; ring_info = (next
    slot, last step recorded)) must reach the critical stress. A single slot is the instantaneous rule."""
    ring, ring_sum, ring_info = rule.ring, rule.ring_sum, rule.ring_info
    n_avg = ring.shape[1]
    if n_avg <= 1:
        return find_fracture(rule, geo)
    candidate, inv_sigma_c2 = rule.candidate, rule.inv_sigma_c2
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
            kappa2, tw = joint_measures_at(geo, i)
            stress = math.sqrt(stress_squared(code, kappa2, tw, E, mu, r))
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


def record_sample(k, time, geo, inr, bc, energy, hist):
    """Store sample k of the history (time, positions, twist, curvature, twist density, energies;
    time and curvature only where hist.full is False)."""
    hist.times[k] = time
    if not hist.full:
        joint_curvatures(geo, hist.curvature[k])
        return
    kinetic_energy(inr, energy)
    x, theta = geo.x, geo.theta
    for i in range(x.shape[0]):
        for c in range(3):
            hist.positions[k, i, c] = x[i, c]
    for j in range(theta.shape[0]):
        hist.twist[k, j] = theta[j]
    joint_measures(geo, bc, hist.curvature[k], hist.twist_density[k])
    for c in range(N_ENERGY):
        hist.energies[k, c] = energy[c]


def integrate(geo, inr, const, bc, rule, op, hist, clk, energy):
    """Steps clk.step0+1 .. clk.n_steps, with the fracture rule checked before every step if rule.on.

    Stops as soon as a candidate joint reaches its critical stress (returns it, the state
    unchanged after the check) or at n_steps. Samples at global steps divisible by sample_every
    (not the entry step if skip_entry_sample); energy's dissipated slot carries over between
    calls. Opening cracks carry their decaying moments; the loop returns STATUS_OPENED with
    vertex = k when crack k is through. The criterion averages the stress over the checks held
    in rule.ring (find_fracture_averaged). Returns (status, step, n_samples, vertex, stress).
    """
    t0, dt, step0, n_steps = clk.t0, clk.dt, clk.step0, clk.n_steps
    force, torque = force_buffers(geo)
    prepare(geo, inr, const, bc, op, t0 + step0 * dt, force, torque, energy)
    step = step0
    n_samples = np.int64(0)  # (an int64 from the start: record_sample compiles once, not for the literal 0 too)
    while True:
        if step % clk.sample_every == 0 and n_samples < hist.times.shape[0] and (
                step > step0 or not clk.skip_entry_sample):
            record_sample(n_samples, t0 + step * dt, geo, inr, bc, energy, hist)
            n_samples += 1
        if rule.on:
            vertex, stress = find_fracture_averaged(rule, geo, step)
            if vertex >= 0:
                status = state_is_bad(geo)
                if status != STATUS_OK:
                    return status, step, n_samples, -1, 0.0
                return STATUS_STOPPED, step, n_samples, vertex, stress
        if step >= n_steps:
            return STATUS_OK, step, n_samples, -1, 0.0
        advance(geo, inr, const, bc, op, dt, t0 + (step + 1) * dt, force, torque, energy)
        step += 1
        if step % clk.check_every == 0 or step == n_steps:
            status = state_is_bad(geo)
            if status != STATUS_OK:
                return status, step, n_samples, -1, 0.0
        for k in range(op.steps.shape[0]):
            if step >= op.steps[k, COH_END_STEP]:
                status = state_is_bad(geo)
                if status != STATUS_OK:
                    return status, step, n_samples, -1, 0.0
                return STATUS_OPENED, step, n_samples, k, 0.0


def integrate_each(runs, out):
    """integrate for every run of a typed list of (geo, inr, const, bc, rule, op, hist, clk,
    energy) tuples, one after the other; out (R, 5) gets each call's (status, step, n_samples,
    vertex, stress)."""
    for k in range(len(runs)):
        geo, inr, const, bc, rule, op, hist, clk, energy = runs[k]
        status, step, n_samples, vertex, stress = integrate(geo, inr, const, bc, rule, op, hist,
                                                           clk, energy)
        out[k, 0], out[k, 1], out[k, 2], out[k, 3], out[k, 4] = status, step, n_samples, vertex, stress


def integrate_each_threaded(runs, out):
    """integrate_each with the runs spread over numba's threads (prange): the same results."""
    for k in prange(len(runs)):
        geo, inr, const, bc, rule, op, hist, clk, energy = runs[np.int64(k)]
        status, step, n_samples, vertex, stress = integrate(geo, inr, const, bc, rule, op, hist,
                                                           clk, energy)
        out[k, 0], out[k, 1], out[k, 2], out[k, 3], out[k, 4] = status, step, n_samples, vertex, stress


#: how each template is compiled: (called from Python, numba options); the others are inner kernels
COMPILED = {
    "stress_squared": (False, {"inline": "always"}),
    "no_criterion": (False, {"inline": "always"}),
    "stress_array": (True, {}),
    "record_sample": (False, {}),
    "find_fracture": (True, {}),
    "find_fracture_averaged": (True, {}),
    "integrate": (True, {}),
    "integrate_each": (True, {}),
    "integrate_each_threaded": (True, {"parallel": True}),
}
