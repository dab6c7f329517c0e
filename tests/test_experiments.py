"""Experiments end to end: sweeps of the protocols into the paper's phase diagram and quench scaling."""

import json

import numpy as np
import pytest

import rodbreak as rb
from rodbreak.studies import analysis
from rodbreak.model import theory
from rodbreak.studies.sweep import ensemble_points, grid_points, run_sweep

MAT = rb.spaghetti()


@pytest.fixture(scope="module")
def phase_table(tmp_path_factory):
    points = grid_points(protocol=["twist"], twist=list(np.radians([0, 90, 180, 250, 300, 345])),
                         end_distance=[0.17, 0.19, 0.21, 0.225, 0.235], min_fragment_length=[0.03])
    return run_sweep("rodbreak.experiments.protocols:run_point", points, tmp_path_factory.mktemp("phase"),
                     workers=2, progress=False)


@pytest.mark.slow  # a 2-worker phase diagram (8 s)
def test_phase_diagram_binary_at_large_twist_and_theory_line_separates(phase_table):
    table = phase_table
    assert (table["status"] == "ok").all()
    small_twist = table[table["twist"] < np.radians(100)]
    assert (small_twist["n_fragments"] >= 3).all()  # Feynman at small twist
    # at large twist a rod of the paper's sigma_c breaks barely bent: binary there (Fig. 1e)
    large_twist = table[(table["twist"] > np.radians(290)) & (table["end_distance"] >= 0.225)]
    assert len(large_twist) == 4 and (large_twist["n_fragments"] == 2).all()
    # the Eq. 7 line with C measured in the same sweep separates binary from the rest (Fig. 1e)
    C = analysis.estimate_C(table)
    # the paper finds C = 1.5 (instantaneous curvature); the dynamic model's C is the curvature
    # averaged over the incubation time, as its criterion sees it, which is lower. README: 1.37-1.40
    # for untwisted rods (D = 15-21 cm) and C = 1.354 over the quick phase-diagram sweep
    assert C.count == len(table) and C.stderr == pytest.approx(table["C"].std() / np.sqrt(len(table)), rel=1e-12)
    untwisted = table[table["twist"] == 0.0]["C"]
    assert len(untwisted) == 5 and untwisted.between(1.37, 1.40).all(), list(untwisted)
    assert abs(C.value - 1.354) < 2 * C.stderr
    assert (table["C"] < 1.5).all()  # below the paper's instantaneous value everywhere
    predicted = table["kappa_c_per_m"] < theory.binary_curvature_limit(table["twist"], MAT, C.value)
    actual = table["n_fragments"] == 2
    assert predicted.sum() >= 5 and (~predicted).sum() >= 5
    assert (predicted == actual).mean() >= 0.95  # README: Eq. 7 right at 95 % of the quick set's points
    diagram = analysis.phase_diagram(table, twist="twist", kappa="kappa_c_per_m",
                                     fragments="n_fragments", twist_bins=3, kappa_bins=3)
    assert diagram["count"].sum() == len(table)


@pytest.mark.slow  # a quench sweep (4 s); test_protocols covers the quench in the default set
def test_quench_sweep_fragment_number_grows_with_speed(tmp_path):
    # the sweep machinery with the paper's fracture model and mesh (fast); the converged quench
    # is tested in test_fracture_model.py
    speeds = [1e-3, 2e-2, 4e-1]
    points = ensemble_points(grid_points(protocol=["quench"], speed=speeds, fracture_model=["paper"],
                                         n_elements=[50]), 2, seed=5,
                             distributions={"strength_disorder": ("fixed", 0.01)})
    table = run_sweep("rodbreak.experiments.protocols:run_point", points, tmp_path, workers=2, progress=False)
    assert (table["status"] == "ok").all()
    # N(v) is the prediction (lambda(v) is the input): each row's pieces tile the rod, none shorter than
    # its lambda(v), and the mean grows with the speed
    for _, row in table.iterrows():
        lengths = row["fragment_lengths_m"]
        lengths = np.asarray(json.loads(lengths) if isinstance(lengths, str) else lengths)  # a JSON column
        assert len(lengths) == row["n_fragments"] and lengths.sum() == pytest.approx(MAT.length, rel=1e-12)
        assert row["min_fragment_length_m"] == pytest.approx(theory.quench_fragment_length(row["speed"]), rel=1e-12)
        assert lengths.min() == row["smallest_fragment_m"] >= row["min_fragment_length_m"] - 1e-12
    mean_n = table.groupby("speed")["n_fragments"].mean()
    assert list(mean_n.index) == sorted(speeds)
    assert np.all(np.diff(mean_n.values) > 0)
    fit = analysis.fit_power_law(mean_n.index.values, mean_n.values)
    # README: the paper model at 50 elements gives N ~ v^(0.142 +- 0.019) (paper: 1/4); this smaller
    # sweep must agree with that within two combined standard errors
    assert abs(fit.exponent - 0.142) < 2 * np.hypot(fit.exponent_stderr, 0.019)
