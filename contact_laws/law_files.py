"""Contact laws from a Python file of the user's own, outside any package: load it, and its laws are registered.

A law file is an ordinary Python module that defines a law (its class, and for the compiled
engine its one-contact function at the top level) and registers it::

    # my_laws.py
    from contact_laws import NormalLaw, register

    class SofterCR(NormalLaw):
        ...
        def scalar_twin(self):
            return softer_cr_contact, (self.CR,)

    def softer_cr_contact(CR, overlap, overlap_increment, normal_rate, kn, effective_mass, dt, force_before):
        ...

    register("softer_cr", SofterCR)

``load_law_file("my_laws.py")`` (or ``pydem-edu run scenario.toml --law-file my_laws.py``) imports
it as the module ``my_laws``, after which a scenario file can say ``normal_law = "softer_cr"`` and
the compiled engine compiles ``softer_cr_contact`` into its loop like a built-in's
(:mod:`pydem_edu.compiled.kernel_cache`).  A sweep's worker processes load the same files before
their first run (:func:`loaded_law_files`).

Loading a file runs it, as ``import`` does: load only files you would import.  (Data files, the
scenarios, sweeps and checkpoints, never run code; a law file is code by design.)
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

from contact_laws import registry

_loaded: dict[str, tuple[str, tuple[str, ...]]] = {}  # resolved path -> (module name, names it registered)


def load_law_file(path: str | Path) -> list[str]:
    """Import the law file ``path`` as the module named after its file name and return the names of
    the laws it registered (a file already loaded: the same names, not run again).

    Refused with InputFileError, before or after running it: a path that is not an existing ``.py``
    file; a file name that is not a Python identifier (the module's name) or that is the name of a
    module Python already has or can import (``numpy.py`` would shadow NumPy); a file that raises
    when run (nothing it registered stays registered); a file that registers no law.
    """
    from pydem_edu.errors import InputFileError  # here, not at the top: contact_laws does not import pydem_edu

    file = Path(path).expanduser()
    if not file.is_file() or file.suffix != ".py":
        raise InputFileError(f"law file {str(path)!r}: no such Python file (a .py file that registers contact laws)")
    resolved = str(file.resolve())
    if resolved in _loaded:
        return list(_loaded[resolved][1])
    name = file.stem
    if not name.isidentifier():
        raise InputFileError(f"law file {str(path)!r}: its name {name!r} is not a Python identifier, which the "
                             "module's name must be; rename the file (letters, digits, underscores)")
    if name in sys.modules or importlib.util.find_spec(name) is not None:
        raise InputFileError(f"law file {str(path)!r}: a module named {name!r} exists already, which this file "
                             "would shadow; rename the file")
    before = set(registry.available())
    spec = importlib.util.spec_from_file_location(name, file)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except Exception as error:
        del sys.modules[name]
        registry.unregister(set(registry.available()) - before)
        raise InputFileError(f"law file {str(path)!r} failed when run: {type(error).__name__}: {error}") from error
    added = tuple(sorted(set(registry.available()) - before))
    if not added:
        del sys.modules[name]
        raise InputFileError(f"law file {str(path)!r} registers no contact law: end it with "
                             "contact_laws.register('your_law', YourLaw)")
    _loaded[resolved] = (name, added)
    return list(added)


def loaded_law_files() -> tuple[str, ...]:
    """The law files loaded in this process (resolved paths, in loading order): what a sweep's
    worker processes load before their runs."""
    return tuple(_loaded)


def load_law_files(paths: tuple[str, ...] | list[str]) -> None:
    """:func:`load_law_file` for each of ``paths`` (a worker's start; already loaded ones are skipped)."""
    for path in paths:
        load_law_file(path)
