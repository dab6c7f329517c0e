"""Measured fracture trials mapped to the critical curvature kappa_c through statics."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ...errors import ParameterError
from ...model.material import Material
from ...solvers.statics import LoadingLadders, StaticsError, loaded_equilibrium
from .checks import finite_array, same_size
from .tables import read_bench_table

TRIAL_COLUMNS = ("twist_rad", "end_distance_m", "n_fragments", "speed_m_s", "kappa_c_per_m")
#: the most fragments a trial may report (a 24 cm rod in pieces of a rod diameter is about 170)
MAX_FRAGMENTS = 10_000


def check_fragment_counts(fragments: np.ndarray) -> np.ndarray:
    """Fragment counts (n,) as integers, ParameterError naming the first data row (1-based) that is
    not a whole number in [1, MAX_FRAGMENTS]."""
    bad = (fragments < 1) | (fragments > MAX_FRAGMENTS) | (fragments != np.round(fragments))
    if np.any(bad):
        row = int(np.flatnonzero(bad)[0])
        raise ParameterError(f"column 'fragments' must hold whole numbers from 1 to {MAX_FRAGMENTS:,}, got "
                             f"{fragments[row]:.6g} in data row {row + 1}")
    return fragments.astype(int)


def read_trials(path) -> pd.DataFrame:
    """Measured trials from a CSV with 'twist [deg]', 'end_distance [cm]', 'fragments', optional 'speed [mm/s]'
    (any units) as a DataFrame (n rows) with SI columns twist_rad, end_distance_m, n_fragments, speed_m_s (NaN
    where not given)."""
    table = read_bench_table(path, {"twist": "rad", "end_distance": "m", "fragments": ""},
                             optional={"speed": "m/s"})
    fragments = check_fragment_counts(table["fragments"].to_numpy())
    if np.any(table["end_distance"] <= 0.0):
        row = int(np.flatnonzero(table["end_distance"].to_numpy() <= 0.0)[0])
        raise ParameterError(f"column 'end_distance' must hold distances > 0, got "
                             f"{table['end_distance'].iloc[row]:.6g} m in data row {row + 1}")
    speed = table["speed"].to_numpy() if "speed" in table else np.full(len(table), np.nan)
    if np.any(speed < 0.0):
        row = int(np.flatnonzero(speed < 0.0)[0])
        raise ParameterError(f"column 'speed' must hold loading speeds >= 0, got {speed[row]:.6g} m/s in data "
                             f"row {row + 1}")
    return pd.DataFrame({"twist_rad": table["twist"].to_numpy(),
                         "end_distance_m": table["end_distance"].to_numpy(),
                         "n_fragments": fragments, "speed_m_s": speed})


def critical_curvatures(material: Material, twists, end_distances,
                        n_elements: int | None = None) -> np.ndarray:
    """kappa_c [1/m] (n,) of the equilibria the trials reached at twists (n,) [rad] and end distances
    at fracture (n,) [m], following each trial's loading history (statics.loaded_equilibrium)."""
    twists = finite_array("twists", twists, "rad")
    distances = finite_array("end_distances", end_distances, "m")
    same_size("end_distances", distances, twists.size)
    kappa = np.empty(twists.size)
    ladders = LoadingLadders()  # trials at one twist share its loading steps
    for i in range(twists.size):
        try:
            eq = loaded_equilibrium(material, float(distances[i]), float(twists[i]), n_elements=n_elements,
                                    ladders=ladders)
        except (ParameterError, StaticsError) as err:
            raise type(err)(f"trial in data row {i + 1} (twist {math.degrees(twists[i]):.4g} deg, end_distance "
                            f"{distances[i]:.4g} m): {err}") from None
        kappa[i] = eq.kappa_max
    return kappa


def import_trials(path, material: Material, n_elements: int | None = None) -> pd.DataFrame:
    """Measured trials (read_trials) with kappa_c_per_m [1/m] from statics for the material: a DataFrame (n rows)
    with columns twist_rad, end_distance_m, n_fragments, speed_m_s, kappa_c_per_m, ready for a phase diagram."""
    trials = read_trials(path)
    beyond = np.flatnonzero(trials["end_distance_m"].to_numpy() >= material.length)
    if beyond.size:  # before the statics of any row
        row = int(beyond[0])
        raise ParameterError(f"trial in data row {row + 1}: end_distance must be in (0, L = {material.length:g} m) "
                             f"(column 'end_distance'), got {trials['end_distance_m'].iloc[row]:.6g} m")
    trials["kappa_c_per_m"] = critical_curvatures(material, trials["twist_rad"], trials["end_distance_m"],
                                                  n_elements=n_elements)
    trials.attrs["material"] = material.summary()
    return trials[list(TRIAL_COLUMNS)]
