"""One cascade window in every protocol, and a quench lead that costs what it needs (issue 21).

The cascade is what breaks within cascade_window (default 2 ms) after the first crack; cracks
after it, where a run goes on, are late_fractures and cut no fragment. The quench starts its
dynamics LEAD_PERIODS fundamental periods before the quasi-static fracture point, and its first
crack is that of a whole period's lead.
"""

import json
import math

import numpy as np
import pytest

import rodbreak as rb
from rodbreak.solvers.cascade.run import counted_pieces, window_events
from rodbreak.solvers.cascade.result import FractureEvent
from rodbreak.cli.entry import main
from rodbreak.experiments.impact import Impact, impact_summary
from rodbreak.experiments import protocols
from rodbreak.experiments.protocols import LEAD_PERIODS, Quench, run_point
from rodbreak.solvers.resources import CASCADE_WINDOW

MAT = rb.spaghetti()
PAPER = dict(fracture_model="paper", n_elements=50)
#: the first crack of the cheaper lead against the full period's: D within this fraction of L ...
LEAD_D_TOLERANCE = 2e-5
#: ... and its time after the ends pass the quasi-static fracture point within this [s] (the
#: dynamic model's incubation time, over which the criterion averages the stress)
LEAD_TIME_TOLERANCE = 1e-5


def _window(summary: dict) -> float:
    return summary["cascade_window_s"]


def _crack_starts(result) -> list[dict]:
    """The counted cracks as they started (their links are in the final layout, which late cracks change)."""
    return [{k: v for k, v in e.as_dict().items() if k != "link"} for e in result.events]


def test_every_protocol_states_the_same_default_window():
    twist = rb.replay(MAT, 0.18, 0.0, min_fragment_length=0.036, **PAPER)
    quench = Quench(MAT, 0.1, **PAPER, cascade={"measure_C": False}).run()
    impact = Impact(MAT, 30.0, n_elements=200, fracture_model="paper", seed=1).run()
    release = rb.Release(MAT, 0.18, n_elements=50, fracture_model="paper", duration=1e-4).run()
    point = run_point({"protocol": "quench", "speed": 0.1, "fracture_model": "paper", "n_elements": 50})
    assert CASCADE_WINDOW == 2e-3
    windows = [_window(twist.summary()), _window(quench.summary()), _window(impact_summary(impact)),
               _window(release.summary()), point["cascade_window_s"]]
    assert windows == [CASCADE_WINDOW] * 5
    for result in (twist, quench, impact):  # every counted crack within the window of the first
        times = [e.time for e in result.events]
        assert times and max(times) - times[0] <= CASCADE_WINDOW and result.late_fractures == []
    assert quench.settings.stop_at_window and impact.settings.stop_at_window and not twist.settings.stop_at_window


def test_the_twist_protocol_counts_what_it_counted_before():
    # the first crack at t = 0 and 2 ms of run: the window is the run, nothing is late
    r = rb.replay(MAT, 0.18, 0.0, min_fragment_length=0.036, **PAPER)
    assert r.settings.duration == CASCADE_WINDOW and r.events[0].time == 0.0
    np.testing.assert_array_equal(r.fragment_lengths, r.final.piece_lengths())
    assert r.n_fragments == len(r.events) + 1 == 4


def test_a_twist_run_that_goes_on_reports_its_late_cracks_apart(tmp_path):
    from rodbreak.output import io

    kwargs = dict(min_fragment_length=0.036, freeze_fragments=False, **PAPER)
    stopped = rb.replay(MAT, 0.18, 0.0, **kwargs)
    going_on = rb.replay(MAT, 0.18, 0.0, duration=2e-2, **kwargs)
    assert going_on.late_fractures and all(e.time > CASCADE_WINDOW for e in going_on.late_fractures)
    assert _crack_starts(going_on) == _crack_starts(stopped)
    np.testing.assert_array_equal(going_on.fragment_lengths, stopped.fragment_lengths)
    assert len(going_on.final.pieces()) == going_on.n_fragments + len(going_on.late_fractures)
    summary = going_on.summary()
    assert summary["n_fragments"] == 4 and len(summary["late_fractures"]) == len(going_on.late_fractures)
    json.dumps(summary, allow_nan=False)
    back = io.load_trajectory(io.save_trajectory(going_on, tmp_path / "t.h5"))   # the file keeps them apart
    assert back.events == going_on.events and back.late_fractures == going_on.late_fractures
    assert back.n_fragments == going_on.n_fragments


def test_a_shorter_window_counts_fewer_cracks_and_their_pieces_tile_the_rod():
    full = rb.replay(MAT, 0.18, 0.0, min_fragment_length=0.036, **PAPER)
    short = rb.replay(MAT, 0.18, 0.0, min_fragment_length=0.036, cascade_window=1e-4, **PAPER)
    assert [e.time for e in short.events] == [0.0] and len(short.late_fractures) == len(full.events) - 1
    assert short.n_fragments == 2 and short.fragment_lengths.sum() == pytest.approx(MAT.length, rel=1e-12)
    assert short.fragment_lengths[0] == pytest.approx(short.events[0].position, rel=1e-12)
    assert short.summary()["cascade_window_s"] == 1e-4


def test_a_quench_that_goes_on_past_the_window_counts_the_same_fragments():
    for speed, seed in ((1e-3, 2), (0.5, 1)):  # seeds whose pieces crack again after the window
        options = dict(strength_disorder=0.02, seed=seed, measure_C=False)
        stopped = Quench(MAT, speed, **PAPER, cascade=options).run()
        going_on = Quench(MAT, speed, **PAPER, cascade={**options, "duration": 3e-2}).run()
        first = stopped.events[0].time
        assert stopped.times[-1] <= first + CASCADE_WINDOW + 1e-12 < going_on.times[-1]
        assert going_on.late_fractures and all(e.time > first + CASCADE_WINDOW for e in going_on.late_fractures)
        assert _crack_starts(going_on) == _crack_starts(stopped)
        np.testing.assert_array_equal(going_on.fragment_lengths, stopped.fragment_lengths)
        assert going_on.n_fragments == stopped.n_fragments == len(stopped.events) + 1


def test_the_window_is_a_sweep_setting_of_every_protocol():
    base = {"fracture_model": "paper", "n_elements": 50}
    twist = run_point({"protocol": "twist", "end_distance": 0.18, "min_fragment_length": 0.036,
                       "cascade_window": 1e-4, **base})
    quench = run_point({"protocol": "quench", "speed": 0.5, "cascade_window": 1e-4, **base})
    assert twist["cascade_window_s"] == quench["cascade_window_s"] == 1e-4
    assert twist["n_fragments"] == 2 and len(twist["late_fractures_s"]) == 2
    assert quench["last_fracture_s"] - quench["first_fracture_s"] <= 1e-4
    with pytest.raises(rb.ParameterError, match="cascade_window must be > 0 s"):
        protocols.validate_point({"protocol": "impact", "speed": 30.0, "cascade_window": 0.0})


def test_a_release_counts_a_second_fracture_within_the_window_only():
    held = dict(n_elements=50, fracture_model="paper", duration=1e-3, sigma_c=1.9e7)
    counted = rb.Release(MAT, 0.18, **held).run()
    assert counted.second_fracture is not None and counted.late_fractures == []
    assert counted.second_fracture.time == pytest.approx(1.5e-4, abs=2e-6)
    late = rb.Release(MAT, 0.18, **held, cascade_window=0.5 * counted.second_fracture.time).run()
    assert late.second_fracture is None and late.late_fractures == [counted.second_fracture]
    assert late.summary()["late_fractures"] == [counted.second_fracture.as_dict()]


def test_late_cracks_join_the_pieces_they_cut():
    rod = rb.Rod.straight(MAT, 10).split_at(3).split_at(8)   # at 0.3 L, then at 0.7 L (vertex 7 is now 8)
    assert rod.pieces() == [(0, 3), (4, 8), (9, 12)]
    events = [FractureEvent(0.0, rod.arc_length[3], 1.0, 1.0, 0, 0.0, link=3),
              FractureEvent(1.0, rod.arc_length[8], 1.0, 1.0, 0, 0.0, link=8)]
    counted, late = window_events(events, 0, 10, 0.01)   # the window ends at 0.1 s
    assert counted == events[:1] and late == events[1:]
    np.testing.assert_allclose(counted_pieces(rod, late), [0.3 * MAT.length, 0.7 * MAT.length], rtol=1e-12)
    np.testing.assert_array_equal(counted_pieces(rod, []), rod.piece_lengths())


def _first_crack(result, speed: float) -> tuple[float, float, float]:
    """(D [m], time after the ends pass the quasi-static fracture point [s], position [m]) of the first crack."""
    s, e = result.settings, result.events[0]
    return s.end_distance, e.time - (s.switch_end_distance - s.quasi_static_end_distance) / speed, e.position


def _same_first_crack(speed: float, **model) -> None:
    options = dict(strength_disorder=0.02, seed=7, measure_C=False)
    full = Quench(MAT, speed, lead_periods=1.0, **model, cascade=options).run()
    cheap = Quench(MAT, speed, **model, cascade=options).run()
    (d_full, t_full, s_full), (d_cheap, t_cheap, s_cheap) = _first_crack(full, speed), _first_crack(cheap, speed)
    assert s_cheap == s_full, (speed, s_cheap, s_full)
    assert abs(d_cheap - d_full) <= LEAD_D_TOLERANCE * MAT.length, (speed, d_cheap, d_full)
    assert abs(t_cheap - t_full) <= LEAD_TIME_TOLERANCE, (speed, t_cheap, t_full)
    assert cheap.events[0].time > 0.5 * LEAD_PERIODS * 2 * math.pi / MAT.bending_mode_frequency(1)
    assert full.settings.duration > 20 * cheap.settings.duration   # what the full lead costs


def test_the_cheaper_lead_breaks_as_the_full_lead_at_the_fastest_speed():
    _same_first_crack(0.5, **PAPER)


@pytest.mark.slow  # the full lead at the converged mesh: 8 to 31 s a speed
@pytest.mark.parametrize("speed", [1e-3, 3e-2, 0.5])
def test_the_cheaper_lead_breaks_as_the_full_lead_on_the_converged_mesh(speed):
    _same_first_crack(speed)


@pytest.mark.parametrize("model", [PAPER, pytest.param({}, marks=pytest.mark.slow)], ids=["paper", "dynamic"])
def test_the_first_crack_comes_after_the_switch_at_every_speed(model):
    for speed in np.geomspace(1e-3, 0.5, 12):   # reproduce --full's speeds, 2 % strength disorder
        r = Quench(MAT, float(speed), **model, cascade=dict(strength_disorder=0.02, seed=3, measure_C=False)).run()
        s = r.settings
        assert s.switch_end_distance > s.quasi_static_end_distance
        assert r.events[0].time > 0.0 and s.end_distance < s.switch_end_distance, speed


def test_the_quench_plan_bounds_its_run():
    q = Quench(MAT, 0.5, **PAPER)
    plan, result = q.plan(), q.run()
    assert result.settings.duration == pytest.approx(plan.duration, rel=1e-12)
    assert result.times[-1] <= plan.duration
    lead = LEAD_PERIODS * 2 * math.pi / MAT.bending_mode_frequency(1)
    assert plan.duration == pytest.approx(1.5 * lead + CASCADE_WINDOW, rel=1e-12)


@pytest.mark.parametrize("args", [
    ["run", "--end-distance", "18cm", "--cascade-window", "-1ms"],
    ["release", "--end-distance", "18cm", "--cascade-window", "0ms"],
    ["impact", "--speed", "30m/s", "--cascade-window", "0s"],
    ["quench", "--out", "{tmp}/q", "--cascade-window", "-2ms"],
    ["phase-diagram", "--out", "{tmp}/p", "--cascade-window", "0ms"],
    ["run", "--end-distance", "18cm", "--cascade-window", "1kg"],
])
def test_a_bad_window_is_refused_in_one_line_naming_the_option(args, capfd, tmp_path):
    code = main([a.format(tmp=tmp_path) for a in args])
    err = capfd.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("rodbreak: error: --cascade-window"), err
    assert not any(tmp_path.iterdir())


def test_run_states_its_window_and_late_cracks(capfd):
    code = main(["run", "--end-distance", "18cm", "--min-fragment-length", "3.6cm", "--fracture-model", "paper",
                 "--elements", "50", "--free-fragments", "--duration", "20ms", "--cascade-window", "2ms", "--json"])
    summary = json.loads(capfd.readouterr().out)
    assert code == 0 and summary["cascade_window_s"] == 2e-3 and summary["n_fragments"] == 4
    assert summary["late_fractures"] and all(e["time_s"] > 2e-3 for e in summary["late_fractures"])


def test_a_sweep_config_sets_the_window_with_its_unit():
    from rodbreak.cli import sweep_points

    points = sweep_points({"protocol": "quench", "grid": {"cascade_window": ["1 ms", "500 us"]},
                           "fixed": {"speed": "0.5 m/s", "fracture_model": "paper", "n_elements": 50}})
    assert [p["cascade_window"] for p in points] == pytest.approx([1e-3, 5e-4], rel=1e-12)
    assert run_point(points[1])["cascade_window_s"] == pytest.approx(5e-4, rel=1e-12)
