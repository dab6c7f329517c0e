"""Output folders (`run --output`): built under a partial name and committed only when complete,
never deleting or overwriting a file that rodbreak did not write.

A folder rodbreak wrote holds MARKER, a JSON record of the names of the files it wrote there; a
folder of an earlier version (no marker) is recognised by its names alone: nothing but the
known output names, the required ones among them. Such files are rodbreak's and may be replaced;
everything else in a folder is the user's and is never touched: a folder holding any is refused
unless force, and even then a user's file of the same name as an output is refused, not replaced.

Partial folders are named '.<name>.rodbreak-partial-<pid>-<hex>' beside a new folder, or
'.rodbreak-partial-<pid>-<hex>' inside an existing one (so `--output .` works), and hold
PARTIAL_MARKER (the pid and host of the process writing it). One whose process is gone (killed
with -9, or the machine lost power) is removed by the next write to the same folder; a folder
of that name without the marker, or of a live process or another host, is left alone; so is
an earlier version's '.<name>.partial-*' folder (it names no process), but its empty '.old-'
folders go. Folders get ordinary permissions (0777 less the umask).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import secrets
import shutil
import socket
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from ...errors import ParameterError
from .files import dump_json

#: the record of the files rodbreak wrote into an output folder
MARKER = ".rodbreak-files.json"
#: the tag in the names of partial folders (as in atomic_write's temporary files)
PARTIAL_TAG = "rodbreak-partial"
#: the record of the process writing a partial folder
PARTIAL_MARKER = ".rodbreak-partial.json"
#: how many of a folder's foreign entries a refusal names
NAMED_ENTRIES = 3
#: files an operating system's file browser leaves in folders: never touched, nor counted as the user's
DESKTOP_LITTER = frozenset({".DS_Store", "Thumbs.db", "desktop.ini"})


class OutputFolderError(ParameterError):
    """An output folder that rodbreak may not write: it holds files rodbreak did not write, is a
    file, or cannot be created or written."""


@dataclass(frozen=True)
class FolderContents:
    """What an existing output folder holds: ours (files rodbreak wrote there) and foreign (every
    other entry but rodbreak's partial folders and its marker), both sorted names."""

    ours: tuple[str, ...]
    foreign: tuple[str, ...]


def partial_pattern(name: str | None) -> re.Pattern:
    """The names of partial folders: beside a new folder called name, or inside one (name None);
    group 1 is the pid."""
    prefix = "" if name is None else re.escape(f".{name}")
    return re.compile(rf"^{prefix}\.{PARTIAL_TAG}-(\d+)-[0-9a-f]{{8}}$")


def read_marker(folder: Path) -> tuple[str, ...] | None:
    """The file names folder's MARKER records; None where it has none or it is not one rodbreak wrote."""
    try:
        record = json.loads((Path(folder) / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    names = record.get("files") if isinstance(record, dict) else None
    if not isinstance(names, list) or not all(isinstance(n, str) and n and Path(n).name == n and n != MARKER
                                              for n in names):
        return None
    return tuple(names)


def folder_contents(folder: Path, legacy_names: Iterable[str] = (), required: Iterable[str] = ()) -> FolderContents:
    """What the existing folder holds (FolderContents): its files are rodbreak's where MARKER
    lists them, or (no marker) where every entry is one of legacy_names and all of required are there."""
    folder = Path(folder)
    entries = sorted(e.name for e in os.scandir(folder) if e.name not in DESKTOP_LITTER and not _rodbreaks_own(e))
    recorded = read_marker(folder)
    files = {name for name in entries if (folder / name).is_file()}
    if recorded is not None:
        ours = sorted(files & set(recorded))
        return FolderContents(tuple(ours), tuple(n for n in entries if n not in ours and n != MARKER))
    legacy = set(legacy_names)
    if entries and set(entries) <= legacy and set(required) <= files and set(entries) == files:
        return FolderContents(tuple(entries), ())
    return FolderContents((), tuple(entries))


def _rodbreaks_own(entry: os.DirEntry) -> bool:
    """Whether a folder's entry is one of rodbreak's partial folders, or an empty '..old-' folder an
    earlier version left there."""
    if not entry.is_dir(follow_symlinks=False):
        return False
    if partial_pattern(None).match(entry.name):
        return True
    if not legacy_old_pattern(None).match(entry.name):
        return False
    with os.scandir(entry.path) as inside:
        return next(inside, None) is None


def _named(entries: Sequence[str]) -> str:
    """Up to NAMED_ENTRIES names of entries, and how many more."""
    shown = ", ".join(entries[:NAMED_ENTRIES])
    return shown + (f" and {len(entries) - NAMED_ENTRIES} more" if len(entries) > NAMED_ENTRIES else "")


def _nearest_existing(path: Path) -> Path:
    """path or its nearest ancestor that exists (a link counts as existing)."""
    path = Path(os.path.abspath(path))
    while not (path.exists() or path.is_symlink()) and path != path.parent:
        path = path.parent
    return path


def check_output_folder(folder: Path, names: Sequence[str], *, force: bool = False, option: str = "folder",
                        legacy_names: Iterable[str] = (), required: Iterable[str] = (),
                        force_flag: str | None = "--force") -> FolderContents | None:
    """OutputFolderError (naming option) unless names may be written into folder: a new folder
    (its parent creatable and writable), an empty one, or one whose files are all rodbreak's
    (folder_contents); one holding other entries only with force, and never one holding a file
    rodbreak did not write under one of names (force_flag: the command's option that gives force,
    None where it always writes beside other files). Touches nothing. The contents of an existing folder, else None."""
    folder = Path(folder)
    shown = str(folder)
    if folder.is_symlink() and not folder.exists():
        raise OutputFolderError(f"{option} {shown} is a broken link: give a new or empty folder")
    if folder.exists() and not folder.is_dir():
        raise OutputFolderError(f"{option} {shown} is a file, not a folder: rodbreak never replaces a file it "
                                "did not write; give a new or empty folder")
    if not folder.exists():
        base = _nearest_existing(folder.parent)
        if not base.is_dir():
            raise OutputFolderError(f"{option} {shown} cannot be created: {base} is a file, not a folder")
        if not os.access(base, os.W_OK | os.X_OK):
            raise OutputFolderError(f"{option} {shown} cannot be created: {base} is not writable")
        return None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputFolderError(f"{option} {shown} is not writable: give a folder you can write")
    contents = folder_contents(folder, legacy_names, required)
    clash = [name for name in contents.foreign if name in set(names) | {MARKER}]
    if clash:
        raise OutputFolderError(f"{option} {shown} already holds {_named(clash)}, which rodbreak did not write "
                                f"(or whose record is unreadable): it is never replaced"
                                f"{', even with ' + force_flag if force_flag else ''}; "
                                "move it away or give a new or empty folder")
    if contents.foreign and not force:
        remedy = f", or add {force_flag} to write beside them (they are kept)" if force_flag else ""
        raise OutputFolderError(f"{option} {shown} holds files rodbreak did not write ({_named(contents.foreign)}): "
                                f"give a new or empty folder{remedy}")
    return contents


def process_gone(pid: int) -> bool:
    """Whether no process with pid runs on this machine (POSIX); False where that cannot be told."""
    if os.name != "posix" or pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except OSError:  # it exists but is not ours (EPERM), or the question failed
        return False
    return False


def stale_partial(path: Path, pattern: re.Pattern) -> bool:
    """Whether path is a partial folder of rodbreak (its name matches pattern and it holds a
    PARTIAL_MARKER with the same pid, of this host) whose process is gone."""
    match = pattern.match(path.name)
    if match is None or path.is_symlink() or not path.is_dir():
        return False
    try:
        record = json.loads((path / PARTIAL_MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return False
    if not isinstance(record, dict) or record.get("pid") != int(match.group(1)):
        return False
    return record.get("host") == socket.gethostname() and process_gone(int(match.group(1)))


def legacy_old_pattern(name: str | None) -> re.Pattern:
    """The names of the folders an earlier version moved a replaced folder into (tempfile's 8
    characters): beside a folder called name, or inside one (name None: `--output .` made '..old-*' there)."""
    return re.compile(rf"^\.{'' if name is None else re.escape(name)}\.old-[a-z0-9_]{{8}}$")


def remove_stale_partials(folder: Path) -> list[Path]:
    """Delete rodbreak's stale partial folders (stale_partial) beside folder and inside it, and the
    empty '.old-' folders an earlier version left there; those removed."""
    folder = Path(folder)
    name = Path(os.path.abspath(folder)).name
    places = [(Path(os.path.abspath(folder)).parent, partial_pattern(name), legacy_old_pattern(name))]
    if folder.is_dir():
        places.append((folder, partial_pattern(None), legacy_old_pattern(None)))
    removed = []
    for place, pattern, legacy in places:
        with contextlib.suppress(OSError):
            for entry in os.scandir(place):
                path = Path(place) / entry.name
                if stale_partial(path, pattern):
                    shutil.rmtree(path, ignore_errors=True)
                    removed.append(path)
                elif legacy.match(entry.name) and entry.is_dir(follow_symlinks=False):
                    with contextlib.suppress(OSError):  # only if empty: rmdir removes nothing else
                        path.rmdir()
                        removed.append(path)
    return removed


def make_partial(place: Path, prefix: str) -> Path:
    """A new partial folder in place named prefix + '.rodbreak-partial-<pid>-<hex>' (ordinary
    permissions), with its PARTIAL_MARKER."""
    while True:
        path = Path(place) / f"{prefix}.{PARTIAL_TAG}-{os.getpid()}-{secrets.token_hex(4)}"
        try:
            os.mkdir(path)  # 0o777 less the umask, unlike tempfile.mkdtemp's 0o700
            break
        except FileExistsError:
            continue
    try:
        dump_json({"pid": os.getpid(), "host": socket.gethostname()}, path / PARTIAL_MARKER)
    except BaseException:
        shutil.rmtree(path, ignore_errors=True)
        raise
    return path


def _make_parents(folder: Path) -> list[Path]:
    """Create folder's missing ancestors (ordinary permissions); those created, outermost first."""
    missing = []
    parent = Path(os.path.abspath(folder)).parent
    while not parent.exists() and parent != parent.parent:
        missing.append(parent)
        parent = parent.parent
    for path in reversed(missing):
        path.mkdir(exist_ok=True)
    return list(reversed(missing))


def _commit_into(work: Path, folder: Path, names: Sequence[str], ours: Sequence[str]) -> None:
    """Move names from work into the existing folder (each os.replace), removing rodbreak's files of
    an earlier write (ours) that this one does not have; MARKER lists all of them meanwhile."""
    dump_json({"files": sorted(set(names) | set(ours))}, folder / MARKER)
    for name in names:
        os.replace(work / name, folder / name)
    for name in set(ours) - set(names):
        with contextlib.suppress(FileNotFoundError):
            (folder / name).unlink()
    dump_json({"files": sorted(names)}, folder / MARKER)


@contextlib.contextmanager
def output_folder(folder: Path, names: Sequence[str], *, force: bool = False, option: str = "folder",
                  legacy_names: Iterable[str] = (), required: Iterable[str] = (),
                  force_flag: str | None = "--force") -> Iterator[Path]:
    """Yield a partial folder to write names into; when the block succeeds, they go into folder
    (checked again: check_output_folder), renamed there whole where folder is new. On any error,
    Ctrl-C or SIGTERM, the partial folder (and any parent made for it) is removed and folder is as
    it was. Stale partial folders of folder are removed first (remove_stale_partials)."""
    folder = Path(folder)
    rules = dict(force=force, option=option, legacy_names=legacy_names, required=required, force_flag=force_flag)
    check_output_folder(folder, names, **rules)
    remove_stale_partials(folder)
    made = [] if folder.exists() else _make_parents(folder)
    try:
        work = make_partial(folder, "") if folder.exists() else make_partial(folder.parent, f".{folder.name}")
    except BaseException:
        _remove_empty(made)
        raise
    try:
        yield work
        contents = check_output_folder(folder, names, **rules)
        if contents is None:
            dump_json({"files": sorted(names)}, work / MARKER)
            (work / PARTIAL_MARKER).unlink()
            work.rename(folder)
        else:
            _commit_into(work, folder, names, contents.ours)
            shutil.rmtree(work, ignore_errors=True)
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        _remove_empty(made)
        raise


def _remove_empty(folders: Sequence[Path]) -> None:
    """Remove the folders (innermost last in the list) that are still empty."""
    for path in reversed(list(folders)):
        with contextlib.suppress(OSError):
            path.rmdir()
