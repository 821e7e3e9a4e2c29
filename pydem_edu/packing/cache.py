"""The packing cache: a REDF packing reused by the runs that share its inputs and its code.

Packing is the slow part of a run's preparation, and the 16 models of Table 2 share a few packings,
so the drivers keep each packing in a cache directory (``cache_dir``) and reuse it.  A packing
depends on two things: its inputs (the scenario's keys: shape, stiffness, porosity, seed, the
polygon ...) and the code that made it (REDF and the engine it runs on).  The cache key holds
both: the inputs, and :func:`code_fingerprint`, a hash of the source of ``pydem_edu`` and
``contact_laws``.  A packing made by other code is therefore never reused: after any change to
the code a cached packing is made again, once, by the code that runs.

Why the code is part of the key: before it was, the chutes of a results file (section 4,
2026-12-15) could not be reproduced from its own commit; their packing was, most likely, one made
by earlier code and left in the cache (docs/section4.md, "Where it stands").
"""

from __future__ import annotations

import functools
import hashlib
import json
from collections.abc import Callable, Mapping
from pathlib import Path

import contact_laws
import pydem_edu
from pydem_edu.errors import InputFileError
from pydem_edu.io.files import is_write_refusal
from pydem_edu.packing.redf import Packing


def source_fingerprint(roots: Mapping[str, Path]) -> str:
    """A hash (12 hex digits) of every ``.py`` file under each ``roots`` directory (name -> directory):
    the files' paths, relative to their root and prefixed by its name, and their bytes."""
    digest = hashlib.sha1()
    for name, root in sorted(roots.items()):
        for path in sorted(Path(root).rglob("*.py")):
            digest.update(f"{name}/{path.relative_to(root).as_posix()}\n".encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


@functools.cache
def code_fingerprint() -> str:
    """:func:`source_fingerprint` of the packages ``pydem_edu`` and ``contact_laws`` as installed
    (computed once per process)."""
    return source_fingerprint({package.__name__: Path(package.__file__).resolve().parent
                               for package in (pydem_edu, contact_laws)})


def packing_key(inputs: Mapping[str, object]) -> str:
    """The cache key (12 hex digits) of a packing made from ``inputs`` (JSON-ready values) by this code."""
    text = json.dumps({"inputs": dict(inputs), "code": code_fingerprint()}, sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def cached_packing(cache_dir: str | Path | None, prefix: str, inputs: Mapping[str, object],
                   make: Callable[[], Packing], log: Callable[[str], None] | None = None) -> Packing:
    """The packing ``make()`` returns for ``inputs``, read from ``cache_dir`` if this code made one
    there before (file ``{prefix}-{packing_key(inputs)}.npz``), else made and saved there.  With
    ``cache_dir`` None, made every time.

    A packing read back is the one that was saved to the last bit (:meth:`Packing.load`), so a run
    gives the same result with or without the cache.  ``log`` (e.g. ``print``) is told whether the
    packing was read from the cache or made; a damaged file in the cache is made again (and said
    so), and a cache folder that cannot be written (read-only, full) only costs the saving."""
    if cache_dir is None:
        return make()
    path = Path(cache_dir) / f"{prefix}-{packing_key(inputs)}.npz"
    say = log or (lambda message: None)
    if path.exists():
        try:
            packing = Packing.load(path)
        except InputFileError as error:
            say(f"packing cache: {error}; packing again")
        else:
            say(f"packing cache: read {path} (made by this code from the same inputs)")
            return packing
    packing = make()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        packing.save(path)
    except OSError as error:
        if not is_write_refusal(error):
            raise
        say(f"packing cache: could not save {path} ({error.strerror or error}); the run goes on without it")
    else:
        say(f"packing cache: saved {path}")
    return packing
