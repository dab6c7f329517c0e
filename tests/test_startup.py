"""Start-up: `import rodbreak` and `rodbreak --help` load no heavy library (scipy, pandas, pint,
numba, matplotlib, h5py, dask; not even numpy), the public names still resolve on first use, the
command line still tells the statics' and dynamics' errors as the user's, an inner kernel called
from Python is refused, and (slow) the kernels a run compiles land in numba's cache and are loaded
from it, not compiled, by another process in another working directory."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import rodbreak
from rodbreak.cli import entry

#: libraries a start must not load (each costs 0.1 to 0.7 s to import)
HEAVY = ("numpy", "scipy", "pandas", "pint", "numba", "llvmlite", "matplotlib", "h5py", "dask", "pyarrow")

#: prints, as JSON, which of HEAVY the code in argv[1] loaded
PROBE = """
import contextlib, io, json, sys
with contextlib.redirect_stdout(io.StringIO()):
    exec(sys.argv[1])
print(json.dumps(sorted({m.split('.')[0] for m in sys.modules} & set(json.loads(sys.argv[2])))))
"""

#: the run whose kernels the cache test compiles and loads: the paper's settings
RUN = ["run", "--end-distance", "18cm", "--fracture-model", "paper", "--elements", "50", "--json"]


def heavy_modules_loaded(code: str) -> list[str]:
    """The HEAVY libraries a fresh Python process has loaded after running code."""
    out = subprocess.run([sys.executable, "-c", PROBE, code, json.dumps(HEAVY)], capture_output=True,
                         text=True, timeout=60, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_import_rodbreak_loads_no_heavy_library():
    assert heavy_modules_loaded("import rodbreak, rodbreak.cli, rodbreak.output.io") == []


def test_help_loads_no_heavy_library():
    code = "from rodbreak.cli import main; assert main(['--help']) == 0"
    assert heavy_modules_loaded(code) == []


def test_the_probe_sees_a_heavy_import():
    assert {"numba", "numpy"} <= set(heavy_modules_loaded("import rodbreak; rodbreak.Rod"))


def test_public_names_resolve_to_their_modules_objects():
    import importlib

    for name, origin in rodbreak._ORIGINS.items():
        module = importlib.import_module(origin, "rodbreak")
        assert getattr(rodbreak, name) is getattr(module, name), name
    assert set(rodbreak.__all__) == set(rodbreak._ORIGINS) | {"__version__"}
    assert set(rodbreak.__all__) <= set(dir(rodbreak))


def test_from_import_and_submodules_work():
    from rodbreak import Rod, run_point, spaghetti  # noqa: F401
    from rodbreak.rods.der.rod import Rod as RodItself

    assert Rod is RodItself
    assert rodbreak.solvers.statics.__name__ == "rodbreak.solvers.statics"
    assert rodbreak.output.io.write_table is rodbreak.output.io.tables.write_table
    assert rodbreak.cli.run_experiment.__module__ == "rodbreak.cli.experiment"


def test_an_unknown_name_is_an_attribute_error_naming_it():
    for package in (rodbreak, rodbreak.output.io, rodbreak.cli):
        with pytest.raises(AttributeError, match=f"{package.__name__}' has no attribute 'no_such_name'"):
            package.no_such_name  # noqa: B018
    assert not hasattr(rodbreak, "__wrapped__")  # dunder look-ups (inspect, doctest) find nothing


def test_statics_and_dynamics_errors_are_the_users_once_loaded():
    from rodbreak.solvers.dynamics import SimulationError
    from rodbreak.errors import ParameterError
    from rodbreak.solvers.statics import StaticsError
    from rodbreak.model.units import UserError

    assert set(entry.user_errors()) == {UserError, ParameterError, StaticsError, SimulationError}


def test_a_statics_error_in_a_command_is_one_line_with_exit_code_2(monkeypatch, capsys):
    from rodbreak.cli import experiment
    from rodbreak.solvers.statics import StaticsError

    def fail(*args, **kwargs):
        raise StaticsError("no equilibrium at --end-distance 0.18 m")

    monkeypatch.setattr(experiment, "run_experiment", fail)
    assert entry.main(RUN) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == "rodbreak: error: no equilibrium at --end-distance 0.18 m"


def cache_files(folder: Path) -> dict[str, int]:
    """Every file of a numba cache folder and its modification time [ns]."""
    return {str(p.relative_to(folder)): p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file()}


@pytest.mark.slow  # the first run compiles every kernel of a run (about 20 s)
def test_kernels_are_cached_and_found_again_from_another_process_and_directory(tmp_path):
    cache, first, second = tmp_path / "cache", tmp_path / "first", tmp_path / "second"
    for folder in (cache, first, second):
        folder.mkdir()
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    command = [sys.executable, "-m", "rodbreak", *RUN]
    cold = subprocess.run(command, cwd=first, env=env, capture_output=True, text=True, timeout=300)
    assert cold.returncode == 0, cold.stderr
    compiled = cache_files(cache)
    assert any(name.endswith(".nbi") and "integrate" in name for name in compiled), sorted(compiled)
    probe = [sys.executable, "-c", "from rodbreak.cli import progress; print(progress.kernels_cached())"]
    assert subprocess.run(probe, cwd=second, env=env, capture_output=True, text=True,
                          timeout=60).stdout.strip() == "True"
    assert "Cannot cache" not in cold.stderr, cold.stderr   # numba's warning for a kernel it cannot cache
    warm = subprocess.run(command, cwd=second, env=dict(env, NUMBA_DEBUG_CACHE="1"), capture_output=True,
                          text=True, timeout=120)
    assert warm.returncode == 0, warm.stderr
    cache_lines = [line for line in warm.stdout.splitlines() if line.startswith("[cache]")]
    assert any("data loaded" in line and "integrate" in line for line in cache_lines), cache_lines
    assert not [line for line in cache_lines if "saved" in line]   # nothing compiled again, nothing saved
    assert cache_files(cache) == compiled
    summary = [line for line in warm.stdout.splitlines() if not line.startswith("[cache]")]
    assert json.loads("\n".join(summary)) == json.loads(cold.stdout)


def test_an_inner_kernel_called_from_python_is_a_type_error_naming_it():
    from rodbreak.rods.der import kernels
    from rodbreak.rods import jit, rod_model

    with pytest.raises(TypeError, match="^cross3 is an inner kernel, compiled to be called only by other kernels"):
        kernels.cross3(1.0, 0.0, 0.0, 0.0, 1.0, 0.0)  # (without the guard: a segmentation fault)
    assert isinstance(kernels.verlet_step, jit.InnerKernel)
    assert not isinstance(rod_model().compiled().integrate, jit.InnerKernel)
    assert isinstance(rod_model().compiled().stress_squared, jit.InnerKernel)
