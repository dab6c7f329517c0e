"""Why and when a cascade ended (summary keys stop_reason, stop_time_s): a cascade stops exactly when no
joint is admissible any more, with the fragments and crack times of the run to the full duration."""

import numpy as np
import pytest

import rodbreak as rb
from rodbreak import cascade
from rodbreak.solvers.cascade.run import STOP_NO_JOINT, STOP_REASONS

MAT = rb.spaghetti()


@pytest.fixture(scope="module")
def loaded():
    """The paper's untwisted experiment at D = 18 cm, 50 elements."""
    return rb.equilibrium(MAT, 0.18, 0.0, n_elements=50)


def test_a_cascade_with_no_admissible_joint_left_stops_there_with_the_full_runs_outcome(loaded):
    kwargs = dict(dt=1e-6, fracture_model="paper", duration=2e-3, measure_C=False)
    early = cascade.run_cascade(loaded.rod, loaded.boundary, "replay", 0.03, **kwargs)
    full = cascade.run_cascade(loaded.rod, loaded.boundary, "replay", 0.03, stop_when_done=False, **kwargs)
    summary = early.summary()
    assert summary["stop_reason"] == STOP_NO_JOINT and full.summary()["stop_reason"] == "duration"
    assert summary["stop_time_s"] == pytest.approx(early.events[-1].time, abs=1.5e-6)  # the last split's step
    assert summary["stop_time_s"] < 0.25 * full.summary()["stop_time_s"] == pytest.approx(0.25 * 2e-3)
    assert [e.as_dict() for e in early.events] == [e.as_dict() for e in full.events]
    np.testing.assert_array_equal(early.fragment_lengths, full.fragment_lengths)
    # exactly no joint is admissible: every piece still free to move is shorter than 2 lambda
    moving = [(a, b) for a, b in early.final.pieces() if not np.all(early.final.frozen_vertex[a:b + 1])]
    s = early.final.arc_length
    assert moving and all(s[b] - s[a] < 2 * 0.03 for a, b in moving)


def test_a_run_to_its_duration_or_window_says_so(loaded):
    kwargs = dict(dt=1e-6, fracture_model="paper", measure_C=False)
    long_run = cascade.run_cascade(loaded.rod, loaded.boundary, "replay", 0.01, duration=3e-4, **kwargs)
    assert long_run.summary()["stop_reason"] == "duration"
    assert long_run.summary()["stop_time_s"] == pytest.approx(3e-4, abs=1e-12)
    windowed = cascade.run_cascade(loaded.rod, loaded.boundary, "replay", 0.01, duration=3e-4,
                                   cascade_window=1e-4, stop_at_window=True, **kwargs)
    assert windowed.summary()["stop_reason"] == "cascade window"
    assert windowed.summary()["stop_time_s"] == pytest.approx(windowed.events[0].time + 1e-4, abs=1.5e-6)
    assert set(STOP_REASONS) == {STOP_NO_JOINT, "duration", "cascade window"}
