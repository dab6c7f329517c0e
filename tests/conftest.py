import os

import numpy as np
import pytest

import rodbreak as rb


def pytest_addoption(parser):
    parser.addoption("--runslow", action="store_true", default=False, help="run slow physics tests")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--runslow") or os.environ.get("RODBREAK_SLOW") == "1":
        return
    skip = pytest.mark.skip(reason="slow physics run: use --runslow or RODBREAK_SLOW=1")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def spaghetti():
    return rb.spaghetti()


def random_rod(material, n_elements: int, seed: int, amplitude: float = 0.3, twist: float = 0.5):
    """A rod with a random smooth-ish centreline (edges near rest length) and random twist angles."""
    rng = np.random.default_rng(seed)
    h = material.length / n_elements
    directions = np.empty((n_elements, 3))
    d = np.array([1.0, 0.0, 0.0])
    for j in range(n_elements):
        d = d + amplitude * rng.normal(size=3)
        d /= np.linalg.norm(d)
        directions[j] = d * h * (1.0 + 0.05 * rng.normal())
    positions = np.vstack([np.zeros(3), np.cumsum(directions, axis=0)])
    rod = rb.Rod.from_centerline(material, positions, twist=twist * rng.normal(size=n_elements))
    return rod
