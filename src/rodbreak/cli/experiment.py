"""The commands of one experiment: `rodbreak run` (a cascade, with its files) and `rodbreak shape`
(an equilibrium)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..units import UserError
from .output import as_list, emit
from .settings import RUN_SETTINGS, SHAPE_SETTINGS, load_config, material_from, model_from, resolve

Opt = typer.Option


def run(
    config: Optional[Path] = Opt(None, help="TOML file with any of the settings below"),
    twist: Optional[str] = Opt(None, help="total twist, e.g. '270deg'"),
    end_distance: Optional[str] = Opt(None, help="replay: end distance at fracture, e.g. '18cm'"),
    critical_stress: Optional[str] = Opt(None, help="predict: critical stress, e.g. '19MPa'"),
    min_fragment_length: Optional[str] = Opt(None, help="minimum fragment length, e.g. '3.6cm'"),
    elements: Optional[str] = Opt(None, help="number of elements, or 'auto' (default): the smallest converged mesh"),
    fracture_model: Optional[str] = Opt(None, help="'dynamic' (default, converges with the mesh) or 'paper' (instantaneous, 50 elements)"),
    crack_speed: Optional[str] = Opt(None, help="dynamic model: crack speed, e.g. '450m/s' (half the Rayleigh speed)"),
    incubation_time: Optional[str] = Opt(None, help="dynamic model: incubation time, e.g. '10us'"),
    material: Optional[str] = Opt(None, help="material preset (spaghetti)"),
    length: Optional[str] = Opt(None), radius: Optional[str] = Opt(None),
    density: Optional[str] = Opt(None), youngs_modulus: Optional[str] = Opt(None),
    poisson_ratio: Optional[str] = Opt(None), twist_damping: Optional[str] = Opt(None),
    criterion: Optional[str] = Opt(None, help="paper | von_mises | principal"),
    seed: Optional[int] = Opt(None), strength_disorder: Optional[str] = Opt(None),
    shape_disorder: Optional[str] = Opt(None), duration: Optional[str] = Opt(None),
    dt: Optional[str] = Opt(None), sample_interval: Optional[str] = Opt(None),
    free_fragments: Optional[bool] = Opt(None, "--free-fragments/--frozen-fragments"),
    output: Optional[Path] = Opt(None, help="folder for summary.json, trajectory.h5, VTK files, movie"),
    movie: bool = Opt(False, help="also write cascade.mp4 and cascade.gif into --output"),
    as_json: bool = Opt(False, "--json", help="print a machine-readable summary"),
) -> None:
    """One experiment: twist, bend until the first fracture (replay --end-distance or predict
    --critical-stress), then the cascade."""
    settings = resolve(RUN_SETTINGS, dict(
        twist=twist, end_distance=end_distance, critical_stress=critical_stress,
        min_fragment_length=min_fragment_length, elements=elements, fracture_model=fracture_model,
        crack_speed=crack_speed, incubation_time=incubation_time, material=material, length=length,
        radius=radius, density=density, youngs_modulus=youngs_modulus, poisson_ratio=poisson_ratio,
        twist_damping=twist_damping, criterion=criterion, seed=seed, strength_disorder=strength_disorder,
        shape_disorder=shape_disorder, duration=duration, dt=dt, sample_interval=sample_interval,
        free_fragments=free_fragments), load_config(config))
    if settings["end-distance"] is not None and settings["critical-stress"] is not None:
        raise UserError("give --end-distance (replay a measured trial) or --critical-stress (predict), not both")
    if movie and output is None:
        raise UserError("--movie writes into the --output folder: give --output DIR as well")
    result = run_experiment(settings)
    summary = result.summary()
    note_relaxed_shape(summary)
    if output is not None:
        summary["files"] = write_run_outputs(result, settings, output, movie)
    emit(summary, as_json, "rodbreak run")


def note_relaxed_shape(summary: dict) -> None:
    """A note on stderr where the shape disorder relaxed back to the unperturbed equilibrium."""
    amplitude, moved = summary["shape_disorder_m"], summary["shape_relaxation_m"]
    if amplitude and moved < 1e-3 * amplitude:
        typer.echo(f"rodbreak: note: the shape disorder relaxed back to the same equilibrium (it "
                   f"stays {moved:.2g} m from it): a naturally straight rod keeps no memory of "
                   "its shape, so shape disorder only selects between equilibria where several "
                   "exist; --strength-disorder breaks the mirror symmetry", err=True)


def run_experiment(settings: dict):
    """The cascade of the settings' experiment (replay if end-distance is set, else predict)."""
    from ..cascade import predict, replay

    mat = material_from(settings)
    options = {"duration": settings["duration"], "dt": settings["dt"],
               "sample_interval": settings["sample-interval"], "seed": settings["seed"],
               "strength_disorder": settings["strength-disorder"],
               "shape_disorder": settings["shape-disorder"],
               "freeze_fragments": not settings["free-fragments"]}
    common = dict(min_fragment_length=settings["min-fragment-length"],
                  n_elements=settings["elements"], criterion=settings["criterion"],
                  fracture_model=model_from(settings), **options)
    if settings["end-distance"] is not None:
        return replay(mat, settings["end-distance"], settings["twist"], **common)
    return predict(mat, settings["twist"], critical_stress=settings["critical-stress"], **common)


def write_run_outputs(result, settings: dict, folder: Path, movie: bool) -> list[str]:
    """summary.json, trajectory.h5 and a VTK series (and movies) of a cascade into folder.

    The folder is built under a temporary name beside it and renamed when complete, so an
    interrupted run leaves no half-written folder (an existing folder is replaced only then)."""
    import shutil
    import tempfile

    from .. import io

    folder = Path(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=f".{folder.name}.partial-", dir=folder.parent))
    try:
        names = ["summary.json", "trajectory.h5", "vtk/cascade.pvd"]
        io.dump_json(result.summary(), work / "summary.json")
        attrs = {f"cli_{key.replace('-', '_')}": value for key, value in settings.items()}
        io.save_trajectory(result, work / "trajectory.h5", seed=settings.get("seed"), attrs=attrs)
        io.write_vtk_series(result, work / "vtk" / "cascade.pvd")
        if movie:
            from ..movie import write_movie

            for name in ("cascade.mp4", "cascade.gif"):
                write_movie(result, work / name)
                names.append(name)
        if folder.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{folder.name}.old-", dir=folder.parent))
            folder.rename(old / folder.name)
            work.rename(folder)
            shutil.rmtree(old, ignore_errors=True)
        else:
            work.rename(folder)
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    return [str(folder / name) for name in names]


def shape(
    config: Optional[Path] = Opt(None, help="TOML file with any of the settings below"),
    end_distance: Optional[str] = Opt(None, help="end-to-end distance, e.g. '18cm'"),
    twist: Optional[str] = Opt(None, help="total twist, e.g. '270deg'"),
    elements: Optional[str] = Opt(None, help="number of elements, or 'auto' (default): the cascade's converged mesh"),
    material: Optional[str] = Opt(None),
    length: Optional[str] = Opt(None), radius: Optional[str] = Opt(None),
    density: Optional[str] = Opt(None), youngs_modulus: Optional[str] = Opt(None),
    poisson_ratio: Optional[str] = Opt(None), twist_damping: Optional[str] = Opt(None),
    critical_stress: Optional[str] = Opt(None), criterion: Optional[str] = Opt(None),
    figure: Optional[Path] = Opt(None, help="write a figure of the shape (.png or .pdf)"),
    as_json: bool = Opt(False, "--json", help="print a machine-readable summary"),
) -> None:
    """The equilibrium of a rod twisted by --twist with its ends --end-distance apart."""
    from ..statics import equilibrium

    settings = resolve(SHAPE_SETTINGS, dict(
        end_distance=end_distance, twist=twist, elements=elements, material=material, length=length,
        radius=radius, density=density, youngs_modulus=youngs_modulus, poisson_ratio=poisson_ratio,
        twist_damping=twist_damping, critical_stress=critical_stress, criterion=criterion),
        load_config(config))
    if settings["end-distance"] is None:
        raise UserError("--end-distance is required (e.g. '18cm')")
    mat = material_from(settings)
    n = shape_elements(mat, settings["elements"])
    eq = equilibrium(mat, settings["end-distance"], settings["twist"], n_elements=n,
                     criterion=settings["criterion"])
    payload = shape_summary(eq, n, mat.critical_stress)
    if payload["above_critical_stress"]:
        typer.echo(f"rodbreak: note: the peak stress {eq.peak_stress:.4g} Pa is above sigma_c = "
                   f"{mat.critical_stress:.4g} Pa: a real rod would have broken before this shape",
                   err=True)
    if figure is not None:
        from ..plots import plot_equilibrium, save_figure

        payload["files"] = [str(p) for p in as_list(save_figure(plot_equilibrium(eq), figure))]
    emit(payload, as_json, "rodbreak shape")


def shape_elements(material, elements: int | str) -> int:
    """The element count of a shape: elements, or for 'auto' the cascade's converged mesh for the
    material's lambda (3 cm if it has none)."""
    if elements != "auto":
        return elements
    from ..resolution import resolve as resolution

    lam = material.min_fragment_length if material.min_fragment_length is not None else 0.03
    return resolution(material, lam).n_elements


def shape_summary(eq, n_elements: int, critical_stress: float | None) -> dict:
    """What `rodbreak shape` reports of an equilibrium (SI, units in the keys)."""
    return {"kappa_max_per_m": eq.kappa_max, "end_distance_m": eq.end_distance,
            "twist_rad": eq.twist, "energy_j": eq.energy, "end_force_n": eq.end_force,
            "end_torque_n_m": eq.end_torque, "peak_stress_pa": eq.peak_stress,
            "iterations": eq.iterations, "residual": eq.residual, "n_elements": n_elements,
            "critical_stress_pa": critical_stress,
            "above_critical_stress": (None if critical_stress is None
                                      else bool(eq.peak_stress >= critical_stress))}
