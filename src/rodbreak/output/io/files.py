"""Atomic writing (a temporary name in the target's folder, fsynced, then os.replace and the folder
fsynced: a crash never leaves a truncated file nor clobbers an existing one; a failed write is an
OSError naming the target), HDF5 files built in memory and written the same way (atomic_hdf5: a
full disk is then one OSError, never a failed flush inside the HDF5 library, which ends in pages of
tracebacks and a crash), and strict JSON (null for NaN and infinities)."""

from __future__ import annotations

import errno
import io
import json
import math
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Iterator

from ...errors import ParameterError


@contextmanager
def atomic_path(path) -> Iterator[Path]:
    """Yield a temporary path beside path ('.<name>.rodbreak-partial-*.tmp<suffix>': same suffix);
    when the block succeeds, fsync it, os.replace it onto path and fsync the folder (where the OS
    allows: POSIX); delete it otherwise."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.rodbreak-partial-", suffix=".tmp" + target.suffix,
                                    dir=target.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDWR)
        try:
            os.fsync(fd)  # the data on disk before the name points at it
        finally:
            os.close(fd)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        if exc.filename is None and exc.errno is not None:  # a failed write names no file: name the target
            raise OSError(exc.errno, exc.strerror or os.strerror(exc.errno), str(target)) from exc
        raise
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    try:  # the rename on disk too; Windows cannot open a folder (nor needs to)
        fd = os.open(target.parent, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextmanager
def atomic_write(path, mode: str = "w", encoding: str | None = "utf-8",
                 newline: str | None = None) -> Iterator[IO]:
    """Yield an open file (mode 'w' text or 'wb' binary) that replaces path atomically, fsynced
    (atomic_path), when the block succeeds."""
    if mode not in ("w", "wb"):
        raise ParameterError(f"mode must be 'w' or 'wb', got {mode!r}")
    with atomic_path(path) as tmp:
        if mode == "wb":
            with open(tmp, "wb") as handle:
                yield handle
        else:
            with open(tmp, "w", encoding=encoding, newline=newline) as handle:
                yield handle


#: the largest HDF5 file [bytes] atomic_hdf5 builds in memory; a larger one is written in place,
#: after a check that the disk has room for it
MEMORY_IMAGE_LIMIT = 256 * 2 ** 20


@contextmanager
def atomic_hdf5(path, expected_bytes: int = 0) -> Iterator["h5py.File"]:
    """Yield an HDF5 file (h5py.File, mode 'w') that replaces path atomically when the block
    succeeds. Up to MEMORY_IMAGE_LIMIT expected_bytes (the data to store, an upper bound) it is
    built in memory and its bytes written by atomic_write, so a full disk is an OSError naming
    path; a larger one is written in place (atomic_path) once check_free_space finds room for it."""
    import h5py

    if expected_bytes > MEMORY_IMAGE_LIMIT:
        check_free_space(Path(path), expected_bytes)
        with atomic_path(path) as tmp, h5py.File(tmp, "w") as h5:
            yield h5
        return
    image = io.BytesIO()
    with h5py.File(image, "w") as h5:
        yield h5
    with atomic_write(path, "wb") as handle:
        handle.write(image.getbuffer())


#: room [bytes] left beyond a file's own size before a disk counts as too full to write it
FREE_SPACE_MARGIN = 64 * 2 ** 20


def check_free_space(path: Path, size: int) -> None:
    """OSError ENOSPC naming path, before anything is written, where its disk has less than size
    plus FREE_SPACE_MARGIN bytes free."""
    place = Path(os.path.abspath(path)).parent
    while not place.exists() and place != place.parent:
        place = place.parent
    free = shutil.disk_usage(place).free
    if free < size + FREE_SPACE_MARGIN:
        raise OSError(errno.ENOSPC, f"{os.strerror(errno.ENOSPC)} ({size / 2 ** 20:.0f} MiB to write, "
                      f"{free / 2 ** 20:.0f} MiB free)", str(path))


#: the errno values of a full disk or quota
NO_SPACE_ERRNOS = frozenset({errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC)})
#: how the HDF5 library and others write a full disk in their messages
NO_SPACE_TEXTS = ("no space left on device", "errno = 28", "disk quota exceeded")


def no_space_left(exc: BaseException) -> bool:
    """Whether exc (or an exception it was raised from, or while handling) is a full disk or quota:
    ENOSPC/EDQUOT, or a library's error whose message says so (h5py's RuntimeError and OSError)."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        if getattr(exc, "errno", None) in NO_SPACE_ERRNOS:
            return True
        if any(text in str(exc).lower() for text in NO_SPACE_TEXTS):
            return True
        exc = exc.__cause__ or exc.__context__
    return False


def release_quietly(exc: BaseException) -> None:
    """Free what the frames of exc's traceback (and its chain's) hold, now and silently: a writer
    that failed half-way (a full disk) tries to close again when freed, and only adds pages of
    "Exception ignored" tracebacks to the error already raised."""
    import sys
    import traceback

    hook, sys.unraisablehook = sys.unraisablehook, lambda unraisable: None
    try:
        seen = set()
        while exc is not None and id(exc) not in seen:
            seen.add(id(exc))
            traceback.clear_frames(exc.__traceback__)
            exc = exc.__cause__ or exc.__context__
        import gc

        gc.collect()
    finally:
        sys.unraisablehook = hook


def mp4_complete(path) -> bool:
    """Whether the MP4 file's top-level boxes chain exactly to its end and include 'moov', the
    index ffmpeg writes last (a movie cut short, e.g. by a full disk, lacks it; ffmpeg's own
    failure is not reported to the caller)."""
    size, offset, kinds = os.path.getsize(path), 0, set()
    with open(path, "rb") as handle:
        while offset < size:
            handle.seek(offset)
            header = handle.read(16)
            if len(header) < 8:
                return False
            box, kind = int.from_bytes(header[:4], "big"), header[4:8]
            if box == 1:  # a 64-bit size follows the type
                box = int.from_bytes(header[8:16], "big") if len(header) == 16 else 0
            elif box == 0:  # the box runs to the end of the file
                box = size - offset
            if box < 8:
                return False
            kinds.add(kind)
            offset += box
    return offset == size and b"moov" in kinds


def json_ready(value):
    """A copy of nested dicts/lists/tuples with numpy scalars and arrays as Python values and
    non-finite floats as None, so that strict JSON (allow_nan=False) can hold it."""
    import numpy as np

    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value


def dump_json(value, path, indent: int = 2) -> Path:
    """Write strict JSON (NaN and inf as null) atomically."""
    with atomic_write(path, "w") as fh:
        json.dump(json_ready(value), fh, indent=indent, allow_nan=False)
    return Path(path)

