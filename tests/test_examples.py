"""The examples run as a user runs them."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize("script, expect", [
    pytest.param("quench.py", "v =  500.0 mm/s", marks=pytest.mark.slow),
    pytest.param("calibrate_bench.py", "youngs_modulus", marks=pytest.mark.slow),  # the calibration tests cover it in-process
    # a sweep on worker processes, like test_experiments' phase diagram: slow set only
    pytest.param("phase_diagram.py", "binary fracture expected above", marks=pytest.mark.slow),
])
def test_example_runs(tmp_path, script, expect):
    out = subprocess.run([sys.executable, str(EXAMPLES / script), str(tmp_path / "out")],
                         capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert out.returncode == 0, out.stderr
    assert expect in out.stdout


@pytest.mark.slow  # a subprocess running the quickstart (3 s)
def test_quickstart_shows_feynman_and_binary_fracture(tmp_path):
    out = subprocess.run([sys.executable, str(EXAMPLES / "quickstart.py")], capture_output=True,
                         text=True, cwd=tmp_path, timeout=600)
    assert out.returncode == 0, out.stderr
    lines = {line.split(":")[0]: line for line in out.stdout.splitlines() if line.startswith("twist")}
    assert "into 2 pieces" in lines["twist 300 deg"]
    assert "into 2 pieces" not in lines["twist   0 deg"]
