"""The `rodbreak` command: a thin shell over the Python API, units parsed with pint at the edge.

Every failure is one line on stderr and an exit code: what the user gave (a bad value, unit,
config key or file, an option the command would ignore, work too big for the machine, an output
folder holding files rodbreak did not write) and a full disk exit with code 2, an unexpected
failure with 1 (as does a sweep with failed points), Ctrl-C with 130 and SIGTERM with 143, after
the command's cleanup, saying only what is saved; --verbose shows the traceback as well.

The modules: entry (the typer app, its global options --verbose and --quiet, and main, which
turns errors into the one line), settings (each command's settings with their help, config
files, conversion to SI), option_names (the library's messages in the option names typed),
stopping (what a stopped command says it saved), output (JSON or tables, on stdout), progress
(what a command shows on stderr while it works), and the commands by what they run: experiment
(run, shape), convergence (converge), bench (calibrate), studies (sweep, phase-diagram, quench,
reproduce) and beyond (release, impact). A sweep's TOML config is read by rodbreak.studies.sweep.config,
output folders are written by rodbreak.output.io.folders, and work is planned by rodbreak.solvers.resources.
"""

from ..lazy import lazy_exports
from ..model.units import UserError
from .entry import Options, app, main

#: the names this package re-exports from its modules, imported on first use (rodbreak.lazy)
_ORIGINS = {"sweep_points": "..studies.sweep.config", "run_experiment": ".experiment", "write_run_outputs": ".experiment",
            "emit": ".output",
            **dict.fromkeys(("CASCADE_SETTINGS", "CONVERGE_SETTINGS", "MATERIAL_SETTINGS", "RUN_SETTINGS",
                             "SHAPE_SETTINGS", "Setting", "convert", "load_config", "material_from", "model_from",
                             "resolve"), ".settings")}

__all__ = ["app", "main", "Options", "UserError", "Setting", "resolve", "convert", "load_config", "emit",
           "sweep_points", "run_experiment", "write_run_outputs", "material_from", "model_from",
           "MATERIAL_SETTINGS", "CASCADE_SETTINGS", "RUN_SETTINGS", "SHAPE_SETTINGS", "CONVERGE_SETTINGS"]

__getattr__, __dir__ = lazy_exports(__name__, _ORIGINS)
