"""Files a physicist's tools open: the VTKHDF time series read back by VTK itself, units in the
names of table columns, no lock file left by a sweep, report.json's provenance and paper values."""

import json
import math
import os
import signal
import sys
import time
from datetime import datetime, timedelta, timezone
from importlib.metadata import version
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import rodbreak as rb
from rodbreak.solvers import history
from rodbreak.output import io
from rodbreak.model import theory
from rodbreak.output.io import tables
from rodbreak.output.io.vtk import VTK_PIECE, read_vtkhdf, read_vtkhdf_times
from rodbreak.studies.reproduce import PAPER_VALUES, write_report
from rodbreak.studies.sweep import grid_points, list_points, run_sweep, store

TESTS_DIR = Path(__file__).resolve().parent
sys.path.insert(0, str(TESTS_DIR))
import sweep_tasks  # noqa: E402


@pytest.fixture(scope="module")
def cascade():
    """A small zero-twist cascade (paper's model, 30 elements, 51 samples): 4 pieces, cracks at 0 and 242 us."""
    result = rb.replay(rb.spaghetti(), 0.18, 0.0, min_fragment_length=0.036, seed=11,
                       fracture_model="paper", n_elements=30, duration=5e-4)
    assert result.n_fragments == 4 and 0 < result.events[-1].time < result.times[-1]
    return result


def vtk_lines(poly) -> list[tuple[int, int]]:
    """(first, last) point index of each polyline of a vtkPolyData."""
    from vtkmodules.util.numpy_support import vtk_to_numpy

    offsets = vtk_to_numpy(poly.GetLines().GetOffsetsArray())
    ids = vtk_to_numpy(poly.GetLines().GetConnectivityArray())
    return [(int(ids[a]), int(ids[b - 1])) for a, b in zip(offsets[:-1], offsets[1:])]


# --- VTK -------------------------------------------------------------------------------------

def test_vtkhdf_series_reads_back_in_vtk_with_its_time_steps(cascade, tmp_path):
    pytest.importorskip("vtkmodules.vtkIOHDF", reason="the vtk package (pip install vtk)")
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline
    from vtkmodules.vtkIOHDF import vtkHDFReader

    path = io.write_vtk_series(cascade, tmp_path / "cascade.vtkhdf")
    assert [p.name for p in tmp_path.iterdir()] == ["cascade.vtkhdf"]   # one file for all samples
    reader = vtkHDFReader()
    reader.SetFileName(str(path))
    reader.UpdateInformation()
    times = reader.GetOutputInformation(0).Get(vtkStreamingDemandDrivenPipeline.TIME_STEPS())
    assert reader.GetNumberOfSteps() == cascade.times.size
    np.testing.assert_array_equal(times, cascade.times)
    stress, opened = history.history_stress(cascade), history.open_cracks(cascade)
    n_pieces = set()
    for k in range(cascade.times.size):
        reader.SetStep(k)
        reader.Update()
        poly = reader.GetOutputDataObject(0)
        points, data = vtk_to_numpy(poly.GetPoints().GetData()), poly.GetPointData()
        np.testing.assert_array_equal(points, cascade.positions[k])
        np.testing.assert_array_equal(vtk_to_numpy(data.GetArray(io.VTK_STRESS)), stress[k])
        np.testing.assert_array_equal(vtk_to_numpy(data.GetArray(io.VTK_CURVATURE)), cascade.curvature[k])
        np.testing.assert_array_equal(vtk_to_numpy(data.GetArray(io.VTK_ARC_LENGTH)), cascade.arc_length)
        assert vtk_lines(poly) == history.pieces_at(opened[k])
        np.testing.assert_array_equal(vtk_to_numpy(poly.GetCellData().GetArray(VTK_PIECE)),
                                      np.arange(poly.GetNumberOfLines()))
        n_pieces.add(poly.GetNumberOfLines())
    assert n_pieces == {2, 4}                             # the pieces change within the series
    # the same without VTK (h5py), and each array's unit as an HDF5 attribute
    np.testing.assert_array_equal(read_vtkhdf_times(path), cascade.times)
    last = read_vtkhdf(path, cascade.times.size - 1)
    np.testing.assert_array_equal(last["point_data"][io.VTK_TWIST_DENSITY], cascade.twist_density[-1])
    assert [(int(line[0]), int(line[-1])) for line in last["lines"]] == cascade.final.pieces()
    import h5py

    with h5py.File(path, "r") as h5:
        assert h5["VTKHDF/PointData"][io.VTK_STRESS].attrs["units"] == "Pa"
    # binary and compressed: each further sample costs well under half of its numbers as ASCII text
    fewer = io.write_vtk_series(cascade, tmp_path / "fewer.vtkhdf", frames=11)
    per_sample = (path.stat().st_size - fewer.stat().st_size) / (cascade.times.size - 11)
    as_text = sum(len(repr(v)) + 1 for a in (cascade.positions, stress, cascade.curvature, cascade.twist_density)
                  for v in np.ravel(a).tolist()) / cascade.times.size
    assert per_sample < 0.5 * as_text


def test_vtkhdf_frames_are_a_time_ordered_subset(cascade, tmp_path):
    path = io.write_vtk_series(cascade, tmp_path / "part.vtkhdf", frames=[40, 0, 10, 10])
    np.testing.assert_array_equal(read_vtkhdf_times(path), cascade.times[[0, 10, 40]])
    np.testing.assert_array_equal(read_vtkhdf(path, 2)["points"], cascade.positions[40])


def test_pvd_series_is_binary_and_reads_back_in_vtk(cascade, tmp_path):
    pytest.importorskip("vtkmodules.vtkIOXML", reason="the vtk package (pip install vtk)")
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

    pvd = io.write_vtk_series(cascade, tmp_path / "cascade.pvd", frames=5)
    entries = io.read_pvd(pvd)
    assert len(list(tmp_path.iterdir())) == len(entries) + 1 == 6   # one .vtp per sample and the .pvd
    k = int(np.flatnonzero(cascade.times == entries[-1][0])[0])
    text = entries[-1][1].read_text()
    assert 'format="binary"' in text and 'format="ascii"' not in text and "vtkZLibDataCompressor" in text
    reader = vtkXMLPolyDataReader()
    reader.SetFileName(str(entries[-1][1]))
    reader.Update()
    poly = reader.GetOutput()
    np.testing.assert_array_equal(vtk_to_numpy(poly.GetPoints().GetData()), cascade.positions[k])
    np.testing.assert_array_equal(vtk_to_numpy(poly.GetPointData().GetArray(io.VTK_CURVATURE)),
                                  cascade.curvature[k])
    assert vtk_lines(poly) == cascade.final.pieces()
    np.testing.assert_array_equal(io.read_vtp(entries[-1][1])["point_data"][io.VTK_STRESS],
                                  history.history_stress(cascade)[k])


# --- tables ----------------------------------------------------------------------------------

def ends_doubled(point: dict) -> dict:
    """A sweep task whose result is named like the file column of its parameter end_distance."""
    return {"end_distance_m": 2 * point["end_distance"], "n_fragments": 2}


def test_results_csv_names_quantities_with_their_units(tmp_path):
    points = grid_points(x=[1, 2], twist=[0.5], end_distance=[0.2], speed=[3e-3])
    table = run_sweep(sweep_tasks.square, points, tmp_path / "a", workers=1, progress=False)
    assert {"twist", "end_distance", "speed", "wall_time"} <= set(table)   # as the points name them
    on_disk = pd.read_csv(tmp_path / "a" / "results.csv")
    assert list(on_disk) == ["index", "x", "twist_rad", "end_distance_m", "speed_m_s", "square", "double",
                             "key", "status", "error", "wall_time_s"]
    assert on_disk["twist_rad"].tolist() == [0.5, 0.5]
    assert list(pd.read_parquet(tmp_path / "a" / "results.parquet")) == list(on_disk)
    # a result named like a parameter's file column keeps the prefix "result_"
    run_sweep(ends_doubled, list_points([{"end_distance": 0.2}]), tmp_path / "b", workers=1, progress=False)
    row = pd.read_csv(tmp_path / "b" / "results.csv").iloc[0]
    assert row["end_distance_m"] == 0.2 and row["result_end_distance_m"] == 0.4


def test_a_store_with_the_old_column_names_resumes_and_reads(tmp_path):
    points = grid_points(x=[1, 2], twist=[0.5])
    run_sweep(sweep_tasks.square, points, tmp_path, workers=1, progress=False)
    old = pd.read_csv(tmp_path / "results.csv").rename(columns={"twist_rad": "twist", "wall_time_s": "wall_time"})
    old.to_csv(tmp_path / "results.csv", index=False)           # as versions before units in names wrote it
    (tmp_path / "results.parquet").unlink()
    assert list(store.read_results(tmp_path)) == list(store.file_table(store.collect_results(tmp_path)))
    records = sorted((tmp_path / "results").glob("*.json"))
    stamps = [p.stat().st_mtime_ns for p in records]
    again = run_sweep(sweep_tasks.square, points + grid_points(x=[3], twist=[0.5]), tmp_path, workers=1,
                      progress=False)
    assert (again["status"] == "ok").all() and [p.stat().st_mtime_ns for p in records] == stamps
    assert "twist_rad" in pd.read_csv(tmp_path / "results.csv")


def test_parquet_without_pyarrow_is_one_line_naming_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyarrow", None)            # import pyarrow now raises ImportError
    df = pd.DataFrame({"twist_rad": [0.0, 1.0]})
    with pytest.raises(ImportError) as missing:
        io.write_table(df, tmp_path / "t.parquet")
    assert isinstance(missing.value, rb.ParameterError)           # the command line shows it as one line
    assert 'pip install "rodbreak[parquet]"' in str(missing.value) and "\n" not in str(missing.value)
    with pytest.raises(ImportError, match="rodbreak.parquet"):
        io.read_table(tmp_path / "t.parquet")
    pd.testing.assert_frame_equal(io.read_table(io.write_table(df, tmp_path / "t.csv")), df)
    run_sweep(sweep_tasks.square, grid_points(x=[1]), tmp_path / "s", workers=1, progress=False)
    assert sorted(p.name for p in (tmp_path / "s").iterdir()) == ["results", "results.csv", "sweep.json"]


def test_unit_column_names():
    assert tables.unit_column("sigma_c", "Pa") == "sigma_c_pa"
    assert tables.unit_column("kappa", "1/m") == "kappa_per_m"
    assert tables.unit_column("n_fragments", "") == "n_fragments"
    with pytest.raises(rb.ParameterError, match="unit"):
        tables.unit_column("x", "furlong")


# --- lock file -------------------------------------------------------------------------------

#: the x at which terminated_square sends SIGTERM to its own process (None: never)
TERMINATE_AT = {"x": None}


def terminated_square(point: dict) -> dict:
    """square(point), but SIGTERM to this process at x == TERMINATE_AT["x"] (as a batch system's time
    limit sends it); refused with an error where SIGTERM would end the process (no handler)."""
    if point["x"] == TERMINATE_AT["x"]:
        if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
            raise RuntimeError("SIGTERM has no handler during the sweep: it would end the process")
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)                                            # not reached: the handler raises
    return sweep_tasks.square(point)


def test_no_lock_file_after_a_sweep_or_an_error(tmp_path):
    run_sweep(sweep_tasks.failing_square, grid_points(x=[2, 3]), tmp_path / "a", workers=1, progress=False)
    assert not (tmp_path / "a" / store.LOCK_NAME).exists()
    with pytest.raises(rb.ParameterError):                    # refused before any point runs
        run_sweep(sweep_tasks.square, [{"x": 1}, {"x": 1}], tmp_path / "b", workers=1)
    assert not (tmp_path / "b" / store.LOCK_NAME).exists()


@pytest.mark.skipif(os.name != "posix", reason="SIGTERM cannot be caught on Windows")
def test_sigterm_stops_a_sweep_like_ctrl_c_and_leaves_no_lock_file(tmp_path, monkeypatch):
    if signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        pytest.skip("SIGTERM has a handler in this test process; the sweep leaves it alone")
    monkeypatch.setitem(TERMINATE_AT, "x", 1)
    points = grid_points(x=[0, 1, 2])
    with pytest.raises(SystemExit) as stopped:
        run_sweep(terminated_square, points, tmp_path, workers=1, progress=False)
    assert stopped.value.code == store.SIGTERM_EXIT == 143
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL   # restored after the sweep
    assert not (tmp_path / store.LOCK_NAME).exists()
    assert pd.read_csv(tmp_path / "results.csv")["status"].tolist() == ["ok", "pending", "pending"]
    monkeypatch.setitem(TERMINATE_AT, "x", None)
    resumed = run_sweep(terminated_square, points, tmp_path, workers=1, progress=False)
    assert resumed["status"].tolist() == ["ok"] * 3 and not (tmp_path / store.LOCK_NAME).exists()


# --- report.json -----------------------------------------------------------------------------

def fake_run(folder: Path) -> dict:
    """The report of a run in folder (relative to the working directory), as reproduce assembles it."""
    (folder / "phase_diagram" / "sweep").mkdir(parents=True)
    (folder / "quench").mkdir()
    for name in ("phase_diagram/phase_diagram.png", "phase_diagram/sweep/results.csv", "quench/quench_scaling.pdf"):
        (folder / name).write_text("x")
    phase = {"fracture_model": "dynamic", "material": "spaghetti", "C": 1.354, "C_stderr": 0.004,
             "binary_onset_twist_deg": 243.5, "table": str(folder / "phase_diagram/sweep/results.csv"),
             "files": [str(folder / "phase_diagram/phase_diagram.png")]}
    quench = {"fracture_model": "dynamic", "length_exponent": -0.25, "length_exponent_stderr": 0.001,
              "number_exponent": 0.21, "number_exponent_stderr": float("nan"), "slowest_speed_m_s": 1e-3,
              "mean_fragments_at_slowest": 2.5, "files": [str(folder / "quench/quench_scaling.pdf")]}
    paper = {"phase_diagram": {**phase, "fracture_model": "paper", "C": 1.53},
             "quench": {**quench, "fracture_model": "paper", "slowest_speed_m_s": 2e-3}}
    return {"mode": "quick", "phase_diagram": phase, "quench": quench, "paper_model": paper}


def test_report_json_has_provenance_relative_paths_and_paper_values(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    written = write_report(Path("run"), fake_run(Path("run")))
    assert written == Path("run") / "report.json"
    monkeypatch.chdir(TESTS_DIR)                               # read it from anywhere else
    report = json.loads((tmp_path / "run" / "report.json").read_text())
    assert report["rodbreak_version"] == version("rodbreak")
    created = datetime.fromisoformat(report["created"])
    assert created.utcoffset() == timedelta(0) and abs(datetime.now(timezone.utc) - created) < timedelta(minutes=5)
    phase = report["phase_diagram"]
    assert phase["table"] == "phase_diagram/sweep/results.csv" and phase["files"] == ["phase_diagram/phase_diagram.png"]
    paths = [phase["table"], *phase["files"], *report["quench"]["files"], *report["paper_model"]["quench"]["files"]]
    assert all((tmp_path / "run" / p).is_file() for p in paths)
    comparisons = report["comparisons"]
    assert all(set(c) >= {"quantity", "measured", "paper", "note"} for c in comparisons)
    assert all(isinstance(c["measured"], float) and isinstance(c["paper"], float) and c["note"]
               for c in comparisons)
    by_name = {(c["model"], c["quantity"]): c for c in comparisons}
    assert set(by_name) == {(m, q) for m in ("dynamic", "paper") for q in PAPER_VALUES}
    assert by_name["dynamic", "C"]["measured"] == 1.354 and by_name["paper", "C"]["measured"] == 1.53
    assert by_name["dynamic", "C"]["paper"] == theory.PAPER_C == 1.5 and "Eq. 7" in by_name["dynamic", "C"]["note"]
    onset = by_name["dynamic", "binary_onset_twist_deg"]
    assert (onset["measured"], onset["paper"]) == (243.5, 250.0) and "Fig. 1e" in onset["note"]
    assert by_name["dynamic", "length_exponent"]["paper"] == -0.25
    number = by_name["dynamic", "number_exponent"]
    assert (number["measured"], number["paper"], number["measured_stderr"]) == (0.21, 0.25, None)
    assert "Fig. 2e" in number["note"]
    fragments = by_name["dynamic", "mean_fragments_at_slowest"]
    assert (fragments["measured"], fragments["paper"]) == (2.5, 3.0) and "1 mm/s" in fragments["note"]
    assert "2 mm/s, not 1 mm/s" in by_name["paper", "mean_fragments_at_slowest"]["note"]
    assert math.isclose(float(onset["note"].split("at ")[-1].split(" deg")[0]),
                        math.degrees(theory.binary_onset_twist(rb.spaghetti())), abs_tol=0.5)
