"""The typer app of `rodbreak`, its commands, and main(): the entry point, which turns errors into
one line on stderr and an exit code.

Errors in what the user gave (a bad value, unit, config key or file) print one line and exit
with code 2, as does a full disk ("No space left on device writing PATH"); --verbose (before or
after the subcommand) shows the traceback as well. An unexpected failure is one line too, with
exit code 1. Ctrl-C exits with code 130 and SIGTERM with 143, after the command's cleanup, with
one line that says what was saved (stopping.py: only a command that declares saved work says so).
--quiet (anywhere on the line, too) silences the progress lines on stderr.
"""

from __future__ import annotations

import errno
import os
import sys
import traceback
import warnings
from dataclasses import dataclass

import typer
from typer.core import TyperCommand, TyperGroup

from ..output.io.files import no_space_left
from ..errors import ParameterError
from ..model.units import UserError
from . import release_impact as beyond, calibrate as bench, convergence, experiment, stopping, studies

#: the global flag that shows tracebacks (and usage texts) on errors
VERBOSE_FLAGS = ("--verbose", "-v")
#: the global flag that silences the progress lines (not results, notes or errors)
QUIET_FLAGS = ("--quiet", "-q")


@dataclass(frozen=True)
class Options:
    """The global options of one `rodbreak` call, handed to the commands as click's ctx.obj."""

    verbose: bool = False
    quiet: bool = False


class _PlainHelp:
    """--help as the commands want it: no type placeholder after --help itself, and a required
    argument shown as its bare metavar (CONFIG) in the usage line."""

    def get_help_option(self, ctx):
        option = super().get_help_option(ctx)
        if option is not None and getattr(option, "metavar", None) is None:
            option.metavar = ""
        return option

    def collect_usage_pieces(self, ctx) -> list[str]:
        return [piece[1:-1] if piece.startswith("{") and piece.endswith("}") else piece
                for piece in super().collect_usage_pieces(ctx)]


class Command(_PlainHelp, TyperCommand):
    """A rodbreak command (see _PlainHelp)."""


class Group(_PlainHelp, TyperGroup):
    """The rodbreak command group (see _PlainHelp)."""


#: the text of `rodbreak --help`
APP_HELP = """Simulate and analyse fracture cascades in brittle elastic rods.

Quantities take units (read by pint): 18cm, 300deg, 0.75turn, 19MPa, 3mm/s, 10us; a plain number
is SI (radians for an angle). Progress goes to stderr, results (and --json) to stdout."""

app = typer.Typer(cls=Group, add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  rich_markup_mode="rich", help=APP_HELP)


@app.callback()
def _main(ctx: typer.Context,
          verbose: bool = typer.Option(False, *VERBOSE_FLAGS, metavar="",
                                       help="show details (tracebacks, usage) on errors; anywhere on the line"),
          quiet: bool = typer.Option(False, *QUIET_FLAGS, metavar="",
                                     help="no progress lines on stderr (results, notes and errors are still "
                                          "shown); anywhere on the line")) -> None:
    """rodbreak: twist- and quench-controlled fracture of brittle rods (Heisser et al.)."""
    if ctx.obj is None:  # the app called directly, not through main()
        ctx.obj = Options(verbose=verbose, quiet=quiet)


#: the commands, in the order --help lists them
COMMANDS = (("run", experiment.run), ("shape", experiment.shape), ("calibrate", bench.calibrate),
            ("sweep", studies.sweep), ("phase-diagram", studies.phase_diagram), ("quench", studies.quench),
            ("reproduce", studies.reproduce), ("converge", convergence.converge),
            ("release", beyond.release), ("impact", beyond.impact))
for _name, _command in COMMANDS:
    app.command(_name, cls=Command)(_command)


def global_options(argv: list[str]) -> tuple[Options, list[str]]:
    """The global options of a command line (--verbose and --quiet anywhere in it) and the rest of it."""
    options = Options(verbose=any(arg in VERBOSE_FLAGS for arg in argv),
                      quiet=any(arg in QUIET_FLAGS for arg in argv))
    if options.verbose or options.quiet:
        argv = [arg for arg in argv if arg not in VERBOSE_FLAGS + QUIET_FLAGS] or ["--help"]
    return options, argv


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """warnings.showwarning for the command line: the first line of the message on stderr."""
    typer.echo(f"rodbreak: warning: {str(message).splitlines()[0]}", err=True)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; its exit code. Every failure is one line on stderr: the user's input
    (or a full disk) exit code 2, the unexpected 1, Ctrl-C 130 and SIGTERM 143 (module docstring)."""
    options, argv = global_options(list(sys.argv[1:] if argv is None else argv))
    with stopping.sigterm_stops() as sigterm:
        try:
            with warnings.catch_warnings():
                warnings.showwarning = _one_line_warning
                code = app(args=argv, prog_name="rodbreak", standalone_mode=False, obj=options)
        except user_errors() as exc:  # (evaluated when an error arrives, after the command's imports)
            return _fail(str(exc), options.verbose)
        except OSError as exc:
            return _fail(os_error_text(exc), options.verbose)
        except stopping.Interrupted as exc:  # a command that said what it saved
            return _stopped(sigterm, exc.saved)
        except SystemExit as exc:  # typer.Exit inside commands; a sweep's own line on Ctrl-C (130)
            code = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
            return sigterm.exit_code() if code == stopping.SIGINT_EXIT else code
        except KeyboardInterrupt:  # Ctrl-C (or SIGTERM) outside typer's own handling (e.g. while it starts)
            return _stopped(sigterm)
        except Exception as exc:  # click's usage errors (typer may vendor click) and the unexpected
            if hasattr(exc, "format_message") and isinstance(getattr(exc, "exit_code", None), int):
                if options.verbose and hasattr(exc, "show"):
                    exc.show()  # the usage text as well
                return _usage_error(exc)
            if type(exc).__name__ == "Abort":
                return _stopped(sigterm)
            return _unexpected(exc, options.verbose)
    if code == stopping.SIGINT_EXIT:  # typer turns Ctrl-C (KeyboardInterrupt) into Exit(130) and returns its code
        return _stopped(sigterm)
    return int(code) if isinstance(code, int) else 0


def user_errors() -> tuple[type[Exception], ...]:
    """The errors shown as the user's (exit code 2): UserError, ParameterError and the statics' and
    dynamics' errors where those modules are loaded (where they are not, none of theirs was raised:
    importing them only to catch would cost --help 0.4 s)."""
    loaded = ((sys.modules.get(module), name) for module, name in
              (("rodbreak.solvers.statics.problem", "StaticsError"), ("rodbreak.solvers.dynamics", "SimulationError")))
    return (UserError, ParameterError, *(getattr(module, name) for module, name in loaded if module is not None))


def _usage_error(exc) -> int:
    """A command-line usage error (unknown option, wrong option type) as one line; click's exit code (2)."""
    context = getattr(exc, "ctx", None)
    where = (f" in {context.info_name}" if context is not None and context.parent is not None else "")
    message = " ".join(str(exc.format_message()).split())
    if message:  # (no arguments at all: the help was printed, nothing to add)
        typer.echo(f"rodbreak: error{where}: {message}; see --help", err=True)
    return int(exc.exit_code)


def _stopped(sigterm: stopping.SigtermWatch, saved: str | None = None) -> int:
    """Ctrl-C or SIGTERM: one line on stderr (what is saved: nothing unless the command said so)
    and exit code 130 (128 + SIGINT) or 143 (128 + SIGTERM)."""
    typer.echo(sigterm.stopped_line(saved), err=True)
    return sigterm.exit_code()


def os_error_text(exc: OSError) -> str:
    """The line of a failed file operation: a full disk as 'No space left on device writing PATH',
    else the system's reason and the path."""
    if no_space_left(exc):
        where = f" writing {exc.filename}" if exc.filename else ""
        return f"No space left on device{where}: nothing was written there; free some space and rerun"
    return f"{exc.strerror or exc}: {exc.filename}" if exc.filename else str(exc)


def _unexpected(exc: Exception, verbose: bool) -> int:
    """A failure no check foresaw (a library's error, a bug) as one line: a full disk with exit
    code 2 (os_error_text), anything else with 1 and a pointer to --verbose."""
    if no_space_left(exc):
        full = OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), getattr(exc, "filename", None))
        return _fail(os_error_text(full), verbose)
    text = " ".join((str(exc).strip().splitlines() or [""])[0].split())
    text = text if len(text) <= 200 else text[:197] + "..."
    return _fail(f"unexpected {type(exc).__name__}{': ' + text if text else ''} (--verbose shows the traceback; "
                 "please report it)", verbose, code=1)


def _fail(message: str, verbose: bool, code: int = 2) -> int:
    """Print an error line (and, if verbose, the traceback); return the exit code (2: the user's input)."""
    if verbose:
        traceback.print_exc()
    typer.echo(f"rodbreak: error: {message.splitlines()[0] if message else 'failed'}", err=True)
    return code
