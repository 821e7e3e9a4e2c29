"""One compiled kernel per combination of contact laws, generated from the template and cached on disc.

The compiled engine's loop (:mod:`pydem_edu.compiled.step_template`) calls four law functions:
the normal and tangential laws of the particle model and of the wall model.  Each law gives its
one-contact function and its parameters through ``scalar_twin()``
(:meth:`contact_laws.base.NormalLaw.scalar_twin`); this module writes a Python module that

1. imports each law's function from the module that defines it (a built-in law's file, a user's
   law file, a notebook's ``__main__``) and compiles it with ``njit(inline="always")``;
2. defines ``pair_normal_law``, ``pair_tangential_law``, ``wall_normal_law`` and
   ``wall_tangential_law``: a few generated lines each that read the law's history fields of a
   contact, call its function with its parameters and write the new history back;
3. appends the template's kernel body (the text below ``# --- kernel body ---``),

and imports it.  Numba compiles the module's functions on their first call and caches the
machine code beside the file (``__pycache__``, or under ``NUMBA_CACHE_DIR``), so a second process
with the same laws loads it in about a second instead of compiling again.

Numba's cache checks the time stamp of the file that defines a function, not of the files whose
functions it inlines: an edited law function would run its old compiled code.  So the module's
name is a digest of everything its machine code depends on: the generated text (template
included), the source files of the engine's compiled modules it calls, each law function's
source file (or, for a function without one, its source text or byte code), and the Numba and
Python versions.  An edit anywhere gives a new name, hence a fresh compile; the old file is
left for a later ``pydem-edu`` to reuse or for the user to delete.

Where the files go: ``$PYDEM_EDU_KERNEL_DIR`` if set, else ``$XDG_CACHE_HOME/pydem-edu/kernels``
(``~/.cache/pydem-edu/kernels``), else, if that cannot be written, a folder in the system's
temporary directory.  Deleting the folder is always safe: it only costs a compile.
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import logging
import os
import sys
import tempfile
import threading
import types
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from contact_laws.base import NormalLaw, TangentialLaw, own_scalar_twin, stale_twin_reason
from contact_laws.model import ContactModel
from pydem_edu.errors import InputError

logger = logging.getLogger(__name__)

#: the line of the template above which nothing goes into a kernel module
KERNEL_BODY_MARKER = "# --- kernel body ---"
TEMPLATE = Path(__file__).with_name("step_template.py")
#: engine files whose compiled functions a kernel calls (their text is part of the digest)
ENGINE_SOURCES = (TEMPLATE, Path(__file__).with_name("geometry.py"), Path(__file__).with_name("chunks.py"),
                  Path(__file__).parent.parent / "contacts" / "cell_list.py", Path(__file__))
#: arguments of a normal law's one-contact function between its parameters and its history values
NORMAL_INPUTS = ("overlap", "overlap_increment", "normal_rate", "kn", "effective_mass", "dt")
#: the same for a tangential law
TANGENTIAL_INPUTS = ("shear_increment", "ks", "tan_friction", "normal_force")
#: the four law functions of a kernel, in the order of :attr:`CompiledKernel.functions`
LAW_SLOTS = ("pair_normal_law", "pair_tangential_law", "wall_normal_law", "wall_tangential_law")


@dataclass(frozen=True)
class LawFunction:
    """One law as the kernel calls it: its one-contact function, parameters and history size."""

    function: Callable
    parameters: np.ndarray
    history_fields: int
    normal: bool

    @property
    def key(self) -> tuple:
        """What the kernel's machine code depends on (not the parameters' values)."""
        return self.function, len(self.parameters), self.history_fields, self.normal


@dataclass(frozen=True)
class CompiledKernel:
    """A kernel module and the law arguments of the particle set (``pair``) and the wall set (``wall``).

    ``pair`` and ``wall`` are (normal parameters, tangential parameters, slip from the elastic
    force, normal history fields, tangential history fields): the ``*_law`` argument of
    ``leapfrog_steps`` and the law arguments of ``contact_forces``.
    """

    module: types.ModuleType
    pair: tuple
    wall: tuple


def law_function(law: NormalLaw | TangentialLaw) -> LawFunction | None:
    """The law's own one-contact function and parameters, or None if it has none (it runs on NumPy).

    Raises InputError if the function cannot be compiled into a kernel: it is not a plain function
    at the top level of a module, or its arguments do not match its parameters and history.
    """
    twin = own_scalar_twin(law)
    if twin is None:
        return None
    function, parameters = twin
    values = np.array([float(p) for p in parameters], dtype=float)
    normal = isinstance(law, NormalLaw)
    key = (type(law), function, len(values), normal)
    if key not in _checked:  # the checks below once per law class and function (a run looks its kernel up often)
        _check_function(law, function, len(values), normal)
        _checked.add(key)
    return LawFunction(function, values, len(law.history_fields), normal)


_checked: set[tuple] = set()


def _check_function(law: NormalLaw | TangentialLaw, function: Callable, n_parameters: int, normal: bool) -> None:
    """InputError if ``function`` cannot be compiled into a kernel (:func:`law_function`)."""
    name = type(law).__name__
    if not isinstance(function, types.FunctionType) or "<" in function.__qualname__:
        raise InputError(f"{name}.scalar_twin() gives {function!r}: the compiled engine needs a plain function "
                         f"defined at the top level of a module (not a lambda, a method or a nested function)")
    module = sys.modules.get(function.__module__)
    if module is None or getattr(module, function.__name__, None) is not function:
        raise InputError(f"{name}.scalar_twin() gives {function.__qualname__}, which its module "
                         f"{function.__module__!r} does not hold under that name; the compiled engine imports it from there")
    fields = len(law.history_fields)
    inputs = NORMAL_INPUTS if normal else TANGENTIAL_INPUTS
    arguments = [p for p in inspect.signature(function).parameters.values()
                 if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    if len(arguments) != n_parameters + len(inputs) + fields:
        raise InputError(
            f"{name}.scalar_twin(): {function.__name__} takes {len(arguments)} arguments, but the engine calls it with "
            f"the law's {n_parameters} parameter(s), then ({', '.join(inputs)}), then its {fields} history value(s) "
            f"({', '.join(law.history_fields) or 'none'}): {n_parameters + len(inputs) + fields} in all")


def model_functions(model: ContactModel) -> tuple[LawFunction, LawFunction] | None:
    """(normal, tangential) law functions of a model, or None if a law has none."""
    normal, tangential = law_function(model.normal), law_function(model.tangential)
    if normal is None or tangential is None:
        return None
    return normal, tangential


def missing_twin_reason(model: ContactModel) -> str:
    """Why ``model`` cannot run compiled (for messages)."""
    for law in (model.normal, model.tangential):
        stale = stale_twin_reason(law)
        if stale:
            return stale
        if own_scalar_twin(law) is None:
            return f"{type(law).__name__}.scalar_twin() returns None"
    return "every law has its function"


def kernel_for(particle_model: ContactModel, wall_model: ContactModel, parallel: bool = False) -> CompiledKernel:
    """The kernel of these two models (generated and imported once per process for each combination);
    ``parallel``: the one whose particle-pair contact loop runs on Numba's threads."""
    pair, wall = model_functions(particle_model), model_functions(wall_model)
    if pair is None or wall is None:
        bad = particle_model if pair is None else wall_model
        raise InputError(f"{bad!r} cannot run compiled: {missing_twin_reason(bad)}")
    functions = (*pair, *wall)
    module = _module_for(functions, bool(parallel))
    return CompiledKernel(module, _law_arguments(particle_model, pair), _law_arguments(wall_model, wall))


def _law_arguments(model: ContactModel, functions: tuple[LawFunction, LawFunction]) -> tuple:
    normal, tangential = functions
    return (normal.parameters, tangential.parameters, model.slip_limit_force == "elastic", normal.history_fields,
            tangential.history_fields)


_modules: dict[tuple, types.ModuleType] = {}
_lock = threading.Lock()


def _module_for(functions: tuple[LawFunction, ...], parallel: bool) -> types.ModuleType:
    key = (*(f.key for f in functions), parallel)
    module = _modules.get(key)
    if module is None:
        with _lock:
            module = _modules.get(key)
            if module is None:
                module = _modules[key] = _load(*kernel_source(functions, parallel), describe(functions))
    return module


def kernel_source(functions: tuple[LawFunction, ...], parallel: bool = False) -> tuple[str, str]:
    """(module name, module text) of the kernel for these four law functions (:data:`LAW_SLOTS`),
    serial or ``parallel``."""
    lines = [f'"""A pydem-edu compiled kernel, generated by {__name__} (do not edit: it is rewritten).',
             "",
             "Laws: " + "; ".join(f"{slot} = {f.function.__module__}.{f.function.__qualname__}"
                                  for slot, f in zip(LAW_SLOTS, functions, strict=True)),
             '"""', "", "import math", "", "import numpy as np", "from numba import njit, prange", "",
             "from pydem_edu.compiled.chunks import CHUNKS, PAIR_PARTS, chunk_range, ordered_sum",
             "from pydem_edu.compiled.geometry import disc_pairs_range, disc_walls", ""]
    distinct: dict[Callable, str] = {}
    for f in functions:
        if f.function not in distinct:
            alias = f"_law_{len(distinct)}"
            distinct[f.function] = alias
            lines.append(f"from {f.function.__module__} import {f.function.__name__} as {alias}_source")
    lines.append("")
    for alias in distinct.values():
        lines.append(f'{alias} = njit(inline="always")({alias}_source)')
    for slot, f in zip(LAW_SLOTS, functions, strict=True):
        lines += ["", "", *_adapter(slot, distinct[f.function], f)]
    lines += ["", "", f"PARALLEL = {bool(parallel)}"]
    body = TEMPLATE.read_text(encoding="utf-8").split(KERNEL_BODY_MARKER + "\n", 1)[1]
    text = "\n".join(lines) + "\n" + body
    digest = hashlib.sha256()
    digest.update(text.encode())
    for path in ENGINE_SOURCES:
        digest.update(path.read_bytes())
    for f in distinct:
        digest.update(_function_source(f))
    import numba

    digest.update(f"numba {numba.__version__} python {sys.version}".encode())
    return f"pydem_edu_kernel_{digest.hexdigest()[:20]}", text


def _adapter(slot: str, alias: str, f: LawFunction) -> list[str]:
    """The generated lines of one law slot (see the template's stand-ins for what they do)."""
    parameters = [f"parameters[{i}]" for i in range(len(f.parameters))]
    offset = "" if f.normal else "first_field + "
    history = [f"history[{offset}{i}, row]" for i in range(f.history_fields)]
    if f.normal:
        head = (f"def {slot}(parameters, history, row, overlap, overlap_increment, normal_rate, kn, effective_mass, "
                "dt):")
        inputs = list(NORMAL_INPUTS)
    else:
        head = f"def {slot}(parameters, history, row, first_field, shear_increment, ks, tan_friction, normal_force):"
        inputs = list(TANGENTIAL_INPUTS)
    out = ['@njit(inline="always")', head,
           f"    result = {alias}({', '.join(parameters + inputs + history)})"]
    out += [f"    {h} = result[{i + 1}]" for i, h in enumerate(history)]
    out.append(f"    return result[0], result[{f.history_fields + 1}]")
    return out


def _function_source(function: Callable) -> bytes:
    """What a law function's compiled code depends on: its whole source file (its helpers too), or
    where it has none (a notebook), its source text, or its byte code and constants."""
    try:
        path = inspect.getsourcefile(function)
        if path and os.path.isfile(path):
            return Path(path).read_bytes()
    except TypeError:
        pass
    try:
        return inspect.getsource(function).encode()
    except (OSError, TypeError):
        code = function.__code__
        return code.co_code + repr(code.co_consts).encode() + repr(code.co_names).encode()


def _has_machine_code(path: Path, name: str) -> bool:
    """Whether Numba's cache holds the compiled time loop of the kernel module ``path`` (its index file,
    beside the file or under NUMBA_CACHE_DIR)."""
    import numba

    folders = [path.parent / "__pycache__"]
    if numba.config.CACHE_DIR:
        folders.append(Path(numba.config.CACHE_DIR))
    return any(any(folder.rglob(f"{name}.leapfrog_steps-*.nbi")) for folder in folders if folder.is_dir())


def kernel_directory() -> Path:
    """The folder of the generated kernel modules (module docstring), created if needed."""
    configured = os.environ.get("PYDEM_EDU_KERNEL_DIR")
    if configured:
        candidates = [Path(configured)]
    else:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        candidates = [Path(base) / "pydem-edu" / "kernels",
                      Path(tempfile.gettempdir()) / f"pydem-edu-kernels-{os.getuid() if hasattr(os, 'getuid') else 0}"]
    for folder in candidates:
        try:
            folder.mkdir(parents=True, exist_ok=True)
            if os.access(folder, os.W_OK):
                return folder
        except OSError:
            continue
    raise InputError(f"no folder for the compiled kernels can be written ({', '.join(map(str, candidates))}); "
                     "set PYDEM_EDU_KERNEL_DIR to a writable folder, or run with kernel='numpy'")


def describe(functions: tuple[LawFunction, ...]) -> str:
    """The four laws of a kernel for a message: "particles hysteretic_cr + coulomb, walls ... + ..."."""
    names = [f.function.__name__.removesuffix("_contact") for f in functions]
    return f"particles {names[0]} + {names[1]}, walls {names[2]} + {names[3]}"


def _load(name: str, text: str, laws: str) -> types.ModuleType:
    """Write the kernel module (atomically, unless the same text is there) and import it; say, on the
    ``pydem_edu`` logger (INFO: the command line prints it), when its loop will be compiled (``laws``:
    :func:`describe`)."""
    if name in sys.modules:
        return sys.modules[name]
    path = kernel_directory() / f"{name}.py"
    if not _has_machine_code(path, name):
        logger.info("compiling the contact loop for %s: once for these laws, 15-20 s on a 2-core machine (the "
                    "machine code is kept in %s)", laws, path.parent)
    try:
        current = path.read_text(encoding="utf-8") if path.exists() else None
    except OSError:
        current = None
    if current != text:
        temporary = path.with_name(f".{name}.{os.getpid()}.{threading.get_ident()}.tmp")
        temporary.write_text(text, encoding="utf-8")
        os.replace(temporary, path)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module
