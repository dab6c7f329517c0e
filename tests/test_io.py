"""Files: atomic writing, HDF5 trajectories, tables, VTK PolyData series (rodbreak.output.io)."""

import dataclasses
import os
from types import SimpleNamespace

import h5py
import numpy as np
import pandas as pd
import pytest

import rodbreak as rb
from rodbreak.solvers import history
from rodbreak.output import io
from rodbreak.solvers.cascade import FractureEvent, replay
from rodbreak.errors import ParameterError
from rodbreak.solvers.statics import equilibrium

HISTORY = ("times", "positions", "twist", "curvature", "twist_density", "stress", "energies",
           "arc_length", "fragment_lengths")


@pytest.fixture(scope="module")
def cascade():
    """Zero-twist replay with the paper's model and mesh (fast): 4 pieces, 3 cracks."""
    return replay(rb.spaghetti(), 0.18, 0.0, min_fragment_length=0.036, seed=11,
                  fracture_model="paper", n_elements=50)


@pytest.fixture(scope="module")
def dynamics():
    """A plain dynamics run: a bent, held rod released into damped motion, no fracture."""
    eq = equilibrium(rb.spaghetti(), 0.2, 1.0, n_elements=16)
    rod = eq.rod.copy()
    rod.velocities[1:-1, 1] = 0.05
    return rb.simulate(rod, eq.boundary, n_steps=400, sample_interval=2e-5)


def only_files(folder):
    return sorted(p.name for p in folder.iterdir())


def assert_same_cascade(loaded, result):
    """A loaded trajectory holds the in-memory result it was saved from: every history array, the
    events, the pieces and the fracture parameters, field by field."""
    for name in HISTORY:
        original, back = np.asarray(getattr(result, name)), getattr(loaded, name)
        assert back.dtype == original.dtype and back.shape == original.shape, name
        np.testing.assert_array_equal(back, original, err_msg=name)  # NaNs on cracks included
    assert loaded.events == result.events
    assert loaded.n_fragments == result.n_fragments == len(result.events) + 1
    assert loaded.final.pieces() == result.final.pieces()
    np.testing.assert_array_equal(loaded.link_on, result.final.link_on)
    assert loaded.sigma_c == result.sigma_c and loaded.kappa_c == result.kappa_c and loaded.C == result.C


# --- atomic writing --------------------------------------------------------------------

def test_atomic_write_replaces_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "out.txt"
    with io.atomic_write(target) as handle:
        handle.write("hello")
        assert not target.exists()  # not visible before the block ends
    assert target.read_text() == "hello"
    assert only_files(tmp_path) == ["out.txt"]


def test_atomic_write_failure_keeps_the_old_file(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="half-way"):
        with io.atomic_write(target) as handle:
            handle.write("new and partial")
            raise RuntimeError("crash half-way")
    assert target.read_text() == "old"
    assert only_files(tmp_path) == ["out.txt"]


def test_atomic_path_keeps_the_suffix_and_file_mode(tmp_path):
    target = tmp_path / "deep" / "data.h5"
    with io.atomic_path(target) as tmp:
        assert tmp.parent == target.parent and tmp.suffix == ".h5" and tmp != target
        tmp.write_bytes(b"x")
    assert target.read_bytes() == b"x"
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask  # not mkstemp's private 0600


def test_failing_save_trajectory_does_not_clobber(cascade, tmp_path, monkeypatch):
    target = tmp_path / "run.h5"
    io.save_trajectory(cascade, target)
    before = target.read_bytes()

    def broken(*args, **kwargs):
        raise OSError("disk full half-way")

    monkeypatch.setattr(io.hdf5, "_write_rod", broken)
    with pytest.raises(OSError, match="disk full"):
        io.save_trajectory(cascade, target)
    assert target.read_bytes() == before
    assert only_files(tmp_path) == ["run.h5"]
    assert_same_cascade(io.load_trajectory(target), cascade)  # the first save, intact


# --- HDF5 trajectories -----------------------------------------------------------------

def test_cascade_round_trip_is_exact(cascade, tmp_path):
    path = io.save_trajectory(cascade, tmp_path / "cascade.h5", attrs={"operator": "ada"})
    loaded = io.load_trajectory(path)
    assert len(cascade.events) >= 2  # a cascade: several events and pieces to carry over
    assert_same_cascade(loaded, cascade)
    assert np.isnan(loaded.twist).any()
    assert loaded.kind == "cascade"
    assert loaded.version == rb.__version__
    assert loaded.seed == 11
    assert loaded.criterion == cascade.criterion == "paper"
    assert loaded.attrs["min_fragment_length"] == 0.036
    assert loaded.attrs["frozen_kinetic_energy"] == cascade.frozen_kinetic_energy
    assert loaded.extra == {"operator": "ada"}
    assert loaded.material == cascade.final.material and loaded.material.name == "spaghetti"
    assert loaded.settings == dict(cascade.settings)  # a plain dict on loading, field by field
    assert loaded.event_table["time"].tolist() == [e.time for e in cascade.events]
    assert loaded.event_table["position"].tolist() == [e.position for e in cascade.events]
    assert loaded.energy_names == rb.dynamics.ENERGY_NAMES
    for which in ("final", "initial"):
        for name in io.ROD_ARRAYS:
            np.testing.assert_array_equal(getattr(getattr(loaded, which), name),
                                          getattr(getattr(cascade, which), name), err_msg=name)
    assert loaded.final.pieces() == cascade.final.pieces()
    np.testing.assert_allclose(loaded.final.curvature(), cascade.final.curvature(), atol=1e-9)


def test_file_layout_names_units_and_parameters(cascade, tmp_path):
    path = io.save_trajectory(cascade, tmp_path / "cascade.h5")
    with h5py.File(path, "r") as h5:
        assert h5.attrs["format"] == io.FORMAT
        assert h5["positions"].attrs["units"] == "m" and h5["stress"].attrs["units"] == "Pa"
        # one column per field of a fracture event, in order
        assert h5["events"].dtype.names == tuple(f.name for f in dataclasses.fields(FractureEvent))
        assert h5["material"].attrs["youngs_modulus"] == 3.8e9
        assert h5["settings"].attrs["end_distance"] == 0.18
        assert isinstance(h5["settings"].attrs["shape_disorder"], float)
        assert list(h5["energies"].attrs["columns"]) == list(rb.dynamics.ENERGY_NAMES)


def test_dynamics_round_trip_without_stress(dynamics, tmp_path):
    path = io.save_trajectory(dynamics, tmp_path / "dyn.h5", seed=5)
    loaded = io.load_trajectory(path)
    assert loaded.kind == "dynamics" and loaded.stress is None
    for name in ("times", "positions", "twist", "curvature", "twist_density", "energies"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(dynamics, name))
    np.testing.assert_array_equal(loaded.arc_length, dynamics.final.arc_length)
    assert loaded.attrs["dt"] == dynamics.dt and loaded.attrs["n_steps"] == 400
    assert loaded.seed == 5 and loaded.events == [] and loaded.initial is None
    assert loaded.n_fragments == len(dynamics.final.pieces()) == 1  # no fracture in a plain run
    assert loaded.sigma_c is None and loaded.C is None
    for name in io.ROD_ARRAYS:
        np.testing.assert_array_equal(getattr(loaded.final, name), getattr(dynamics.final, name), err_msg=name)


def test_loaded_trajectory_saves_again_identically(cascade, tmp_path):
    first = io.load_trajectory(io.save_trajectory(cascade, tmp_path / "a.h5"))
    second = io.load_trajectory(io.save_trajectory(first, tmp_path / "b.h5"))
    assert_same_cascade(second, cascade)
    drop = {"created"}
    assert {k: v for k, v in second.attrs.items() if k not in drop} == \
        {k: v for k, v in first.attrs.items() if k not in drop}


def test_bad_files_and_attrs_are_refused(cascade, tmp_path):
    with pytest.raises(ParameterError, match="attrs"):
        io.save_trajectory(cascade, tmp_path / "x.h5", attrs={"sigma_c": 1.0})
    assert only_files(tmp_path) == []
    with h5py.File(tmp_path / "other.h5", "w") as h5:
        h5["x"] = 1
    with pytest.raises(ParameterError, match="format"):
        io.load_trajectory(tmp_path / "other.h5")
    with pytest.raises(ParameterError, match="path"):
        io.load_trajectory(tmp_path / "missing.h5")


# --- tables ----------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["table.csv", "table.parquet"])
def test_tables_round_trip(tmp_path, name):
    df = pd.DataFrame({"twist_deg": [0.0, 180.0, 360.0], "n_fragments": [4, 3, 2],
                       "label": ["a", "b", "c"]})
    path = io.write_table(df, tmp_path / name)
    pd.testing.assert_frame_equal(io.read_table(path), df)
    assert only_files(tmp_path) == [name]


def test_table_suffix_is_checked(tmp_path):
    with pytest.raises(ParameterError, match="csv"):
        io.write_table(pd.DataFrame({"a": [1]}), tmp_path / "table.xlsx")
    assert only_files(tmp_path) == []


# --- history views ---------------------------------------------------------------------

def fake_result():
    """Five vertices with cracks at links 1 and 3 (arc lengths 0.1 and 0.2), opened at t = 1 and 3."""
    link_on = np.array([True, False, True, False, True, True])
    arc = np.array([0.0, 0.1, 0.1, 0.2, 0.2, 0.3, 0.4])
    # events name their crack's link where FractureEvent has that field, else only the position
    def event(time, position, link):
        named = {"link": link} if "link" in {f.name for f in dataclasses.fields(FractureEvent)} else {}
        return FractureEvent(time, position, 0, 0, 0, 0, **named)

    events = [event(1.0, 0.2 + 1e-12, 3), event(3.0, 0.1, 1)]
    return SimpleNamespace(times=np.array([0.0, 1.0, 2.0, 3.0]), arc_length=arc,
                           final=SimpleNamespace(link_on=link_on), events=events)


def test_open_cracks_follow_event_times():
    opened = history.open_cracks(fake_result())
    expected = np.zeros((4, 6), dtype=bool)
    expected[1:, 3] = True   # crack at s = 0.2 opened at t = 1
    expected[3:, 1] = True   # crack at s = 0.1 opened at t = 3
    np.testing.assert_array_equal(opened, expected)
    assert history.pieces_at(opened[0]) == [(0, 6)]
    assert history.pieces_at(opened[2]) == [(0, 3), (4, 6)]
    assert history.pieces_at(opened[3]) == [(0, 1), (2, 3), (4, 6)]


def test_cracks_without_events_are_open_from_the_start():
    result = fake_result()
    result.events = []
    assert history.open_cracks(result)[:, [1, 3]].all()


def test_sample_indices():
    np.testing.assert_array_equal(history.sample_indices(5), np.arange(5))
    np.testing.assert_array_equal(history.sample_indices(201, 5), [0, 50, 100, 150, 200])
    np.testing.assert_array_equal(history.sample_indices(5, [4, 0]), [4, 0])
    for bad in (0, 6, 2.5, [5], [-1]):
        with pytest.raises(ParameterError, match="frames"):
            history.sample_indices(5, bad)


# --- VTK -------------------------------------------------------------------------------

def test_vtk_series_round_trips_and_splits_pieces(cascade, tmp_path):
    pvd = io.write_vtk_series(cascade, tmp_path / "cascade.pvd")
    entries = io.read_pvd(pvd)
    n_samples = cascade.times.size
    assert [t for t, _ in entries] == cascade.times.tolist()
    assert sorted(p.name for _, p in entries) == sorted(f"cascade_{k:05d}.vtp" for k in range(n_samples))
    assert len(only_files(tmp_path)) == n_samples + 1  # every .vtp and the .pvd, nothing else
    event_times = np.array([e.time for e in cascade.events])
    stress = cascade.stress
    # the first and last samples and the samples either side of each crack time
    at = np.searchsorted(cascade.times, event_times)
    checked = sorted({0, n_samples - 1} | {int(k) for k in np.clip(np.concatenate([at - 1, at, at + 1]),
                                                                    0, n_samples - 1)})
    assert len({1 + np.count_nonzero(event_times <= cascade.times[k]) for k in checked}) >= 2  # pieces change
    for k in checked:
        data = io.read_vtp(entries[k][1])
        assert data["time"] == cascade.times[k]
        np.testing.assert_array_equal(data["points"], cascade.positions[k])
        np.testing.assert_array_equal(data["point_data"][io.VTK_STRESS], stress[k])
        np.testing.assert_array_equal(data["point_data"][io.VTK_CURVATURE], cascade.curvature[k])
        np.testing.assert_array_equal(data["point_data"][io.VTK_TWIST_DENSITY], cascade.twist_density[k])
        np.testing.assert_array_equal(data["point_data"][io.VTK_ARC_LENGTH], cascade.arc_length)
        np.testing.assert_array_equal(np.concatenate(data["lines"]), np.arange(cascade.arc_length.size))
        assert len(data["lines"]) == 1 + np.count_nonzero(event_times <= cascade.times[k])
        np.testing.assert_array_equal(data["cell_data"]["piece"], np.arange(len(data["lines"])))
    last = io.read_vtp(entries[-1][1])
    assert len(last["lines"]) == cascade.n_fragments
    assert [(int(line[0]), int(line[-1])) for line in last["lines"]] == cascade.final.pieces()


def test_vtk_series_subset_of_frames(dynamics, tmp_path):
    pvd = io.write_vtk_series(dynamics, tmp_path / "run.pvd", frames=3)
    entries = io.read_pvd(pvd)
    assert [t for t, _ in entries] == dynamics.times[[0, 10, 20]].tolist()
    data = io.read_vtp(entries[1][1])
    assert len(data["lines"]) == 1
    np.testing.assert_allclose(data["point_data"][io.VTK_STRESS],
                               history.history_stress(dynamics)[10], rtol=0, atol=0)
    with pytest.raises(ParameterError, match=".pvd"):
        io.write_vtk_series(dynamics, tmp_path / "run.vtp")


def test_vtp_is_polydata_xml(tmp_path):
    path = io.write_vtp(tmp_path / "a.vtp", np.eye(3), [np.array([0, 1]), np.array([2])],
                        point_data={"x_m": np.array([0.1, 1e-300, -3.5])}, time=2.5e-4)
    text = path.read_text()
    assert text.startswith("<?xml") and 'type="PolyData"' in text and 'NumberOfLines="2"' in text
    data = io.read_vtp(path)
    assert data["point_data"]["x_m"].tolist() == [0.1, 1e-300, -3.5] and data["time"] == 2.5e-4
    assert [line.tolist() for line in data["lines"]] == [[0, 1], [2]]
