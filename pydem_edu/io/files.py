"""Output files written atomically (write to a temporary name, then rename), and output directories.

Every output goes through :func:`atomic_output`: it is written under a temporary name in its own
folder and renamed over its final name only once it is whole, so a file of a run's results is
either the old one, the whole new one, or absent; a write that fails (a full disk) removes its
temporary file.  The errors name the path: an output directory that is an existing file (or inside
one) is refused with a FileExistsError, and one that cannot be written (read-only, no space, no
permission) with an InputError, before anything runs (:func:`require_writable_directory`).
"""

from __future__ import annotations

import contextlib
import csv
import errno
import json
import os
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np

from pydem_edu.errors import InputError

#: the errors of a write that the machine refused (not a bug): no space, quota, read-only, permission,
#: file too large, input/output error
WRITE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EFBIG, errno.EIO})


def is_write_refusal(error: BaseException) -> bool:
    """Whether ``error`` is the machine refusing a write (:data:`WRITE_ERRNOS`), not a bug."""
    return isinstance(error, OSError) and error.errno in WRITE_ERRNOS


@contextlib.contextmanager
def atomic_output(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix, so writers that read the format from it work) to
    write into; renamed to ``path`` when the block ends, removed if it raises."""
    path = Path(path)
    temporary = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        yield temporary
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def require_writable_directory(path: str | Path, what: str = "output directory") -> Path:
    """``path`` (an existing directory), if a file can be written into it; InputError naming it and the
    reason (read-only, no space left, no permission) otherwise.  Checked before a run, so that a
    run is not computed only to find at the end that its results cannot be kept."""
    path = Path(path)
    probe = path / f".pydem-edu-write-check.{os.getpid()}"
    try:
        with open(probe, "wb") as handle:
            handle.write(b"pydem-edu\n")
            handle.flush()
            os.fsync(handle.fileno())
    except OSError as error:
        raise InputError(f"{what} {str(path)!r} cannot be written ({error.strerror or error}): choose another one, "
                         "or free space / fix its permissions") from None
    finally:
        with contextlib.suppress(OSError):
            probe.unlink()
    return path


def require_directory_path(path: str | Path, what: str = "output directory") -> Path:
    """``Path(path)``, if it is a directory or can be made one; FileExistsError naming the file in the way.

    ``what`` names the path in the message ("output directory", "packing cache", ...).
    """
    path = Path(path)
    for candidate in (path, *path.parents):
        if candidate.exists():
            if candidate.is_dir():
                return path
            if candidate == path:
                raise FileExistsError(f"{what} {str(path)!r} is an existing file, not a directory")
            raise FileExistsError(f"{what} {str(path)!r} cannot be made: {str(candidate)!r} is an existing file, "
                                  "not a directory")
    return path


def make_directory(path: str | Path, what: str = "output directory") -> Path:
    """Create ``path`` (and its parents) if needed; FileExistsError naming the file in the way."""
    path = require_directory_path(path, what)
    path.mkdir(parents=True, exist_ok=True)
    return path


def prepare_output_directory(path: str | Path, overwrite: bool, what: str = "output directory") -> Path:
    """Create ``path``; refuse an existing non-empty directory unless ``overwrite``, and an existing file."""
    out = require_directory_path(path, what)
    if out.exists() and any(out.iterdir()) and not overwrite:
        raise FileExistsError(f"{what} {str(out)!r} exists and is not empty; pass --overwrite to replace its files")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        if not is_write_refusal(error):
            raise
        raise InputError(f"{what} {str(out)!r} cannot be made ({error.strerror or error})") from None
    return require_writable_directory(out, what)


def _atomic_write(path: Path, text: str) -> None:
    with atomic_output(path) as temporary:
        temporary.write_text(text)


def _plain(value: object) -> object:
    """JSON-ready: NumPy scalars and arrays to Python, recursively; NaN and inf to None."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def write_json(path: str | Path, data: Mapping[str, object]) -> None:
    _atomic_write(Path(path), json.dumps(_plain(data), indent=2) + "\n")


def write_csv(path: str | Path, columns: Mapping[str, Sequence[float]]) -> None:
    """Columns of equal length as a CSV with a header row."""
    names = list(columns)
    with atomic_output(path) as temporary, temporary.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(names)
        writer.writerows(zip(*(np.asarray(columns[n]).tolist() for n in names), strict=True))


def tutorial_output_directory() -> Path:
    """Where the tutorials write their figures and runs: ``$PYDEM_EDU_TUTORIAL_OUT`` if set, else
    ``tutorial_output/`` in the repository's root (the nearest folder at or above the working
    directory that holds ``pyproject.toml`` and ``tutorials/``), else in the working directory.

    A tutorial run as a script from the root and the same tutorial opened as a notebook in
    ``tutorials/`` therefore write to, and reuse the runs in, one folder.
    """
    if os.environ.get("PYDEM_EDU_TUTORIAL_OUT"):
        return Path(os.environ["PYDEM_EDU_TUTORIAL_OUT"])
    here = Path.cwd().resolve()
    for folder in (here, *here.parents):
        if (folder / "pyproject.toml").is_file() and (folder / "tutorials").is_dir():
            return folder / "tutorial_output"
    return here / "tutorial_output"
