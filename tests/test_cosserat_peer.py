"""rodbreak's Cosserat rod against PyElastica (the `bench` extra) on the same case: the bent, twisted
spaghetti rod of benchmarks/cosserat_peer.py released from rest between ends held in position, both
refined until settled (N = 200: PyElastica's midpoint moves 0.2 % of the amplitude to N = 400)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))


@pytest.mark.slow
def test_the_cosserat_rod_follows_pyelastica_within_one_percent_of_the_amplitude():
    pytest.importorskip("elastica", reason='PyElastica is the bench extra: pip install -e ".[bench]"')
    import bench_cosserat
    import cosserat_peer

    amplitude = 0.006  # 0.3 % pre-strain (the 2 cm bend starts 1.7-3.5 % stretched: finite strain)
    _, _, times, midpoint = bench_cosserat.rodbreak_run(200, amplitude)
    deviation = cosserat_peer.compare(times, midpoint, 200, sample_interval=cosserat_peer.SAMPLE_INTERVAL,
                                      amplitude=amplitude)
    assert deviation < 0.01
    swing = float(abs(midpoint[:, 1] - midpoint[0, 1]).max())
    assert swing > 0.5 * amplitude  # the rod did move: the comparison is not of two resting rods
