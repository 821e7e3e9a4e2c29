"""A graph of pydem-edu objects saved as data, never as code: the checkpoint file format.

A checkpoint must hold a whole run (the Simulation with its stages, contact history and energy
ledger, the observers and their records, the scenario) so that a resumed run continues bit for
bit.  Python's ``pickle`` would do it in one line, but a pickle is a program: reading one calls
whatever functions the file names, so a crafted checkpoint left in a results folder runs code as
the user who resumes it.  This module writes the same graph as *data* and reads it back without
calling anything the file names:

* the file is a NumPy ``.npz`` archive read with ``allow_pickle=False``: one JSON document
  (``graph``) describing the objects, every NumPy array as an array of its own (never of dtype
  object), and a SHA-256 checksum (``checksum``) over both, checked before anything is built;
* a node of the JSON document is a plain value (None, bool, int, float, str) or a tagged one:
  ``{"$list": id, "items": [...]}``, ``{"$tuple": [...]}``, ``{"$dict": id, "items": [[key,
  value], ...]}``, ``{"$set": [...]}``, ``{"$array": name, "id": id}`` (an array of the archive),
  ``{"$scalar": dtype, "value": v}`` (a NumPy scalar), ``{"$object": "module:qualname", "id": id,
  "dict": {...}, "slots": {...}}``, ``{"$method": name, "self": node}`` (a bound method of an
  object of the graph), ``{"$class": "module:qualname"}`` and ``{"$ref": id}`` (an object,
  list, dict or array met before: shared objects stay shared, cycles close);
* an object is rebuilt as ``object.__new__(cls)`` followed by filling its ``__dict__`` and slots:
  no constructor, no ``__setstate__``, no function named by the file is called.  ``cls`` must be
  one of pydem-edu's own classes (modules ``pydem_edu.*`` and ``contact_laws.*``, the only modules
  a file can make this module import) or a contact law class registered in
  :mod:`contact_laws.registry` (a law the user loaded, found there, never imported by name).

What a file can still do is describe objects of these classes with wrong values (a checksum
guards against damage, not against a forger who recomputes it); the reader checks the kinds of the
top-level parts, and the program then runs only its own code on them.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import os
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from pydem_edu.errors import InputFileError

#: the modules whose classes a graph may hold (and the only ones a file can make the reader import)
OWN_PACKAGES = ("pydem_edu", "contact_laws")

#: the archive's entries besides the arrays
GRAPH_ENTRY, CHECKSUM_ENTRY = "graph", "checksum"


def _own_module(module: str) -> bool:
    return any(module == package or module.startswith(f"{package}.") for package in OWN_PACKAGES)


def _registered_law_classes() -> dict[str, type]:
    """The classes of the registered contact laws (built-ins and plug-ins), by "module:qualname"."""
    from contact_laws import registry

    return {f"{cls.__module__}:{cls.__qualname__}": cls for cls in registry.registered_classes()}


def _class_name(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def _allowed_class(cls: type, registered: dict[str, type]) -> bool:
    """Whether a graph may hold objects of ``cls``: one of pydem-edu's classes or a registered law's
    (``registered``), built without a constructor of its own (``__new__`` is ``object.__new__``)."""
    return cls.__new__ is object.__new__ and (_own_module(cls.__module__) or registered.get(_class_name(cls)) is cls)


def _slot_names(cls: type) -> list[str]:
    names: list[str] = []
    for klass in cls.__mro__:
        slots = klass.__dict__.get("__slots__", ())
        for name in ((slots,) if isinstance(slots, str) else slots):
            if name not in ("__dict__", "__weakref__") and name not in names:
                names.append(name)
    return names


class _Encoder:
    """The JSON tree and the arrays of one graph (the module docstring's node forms)."""

    def __init__(self) -> None:
        self.arrays: dict[str, np.ndarray] = {}
        self.ids: dict[int, int] = {}
        self.keep_alive: list[object] = []  # so that no id() is reused while encoding
        self.open_tuples: set[int] = set()
        self.registered = _registered_law_classes()

    def _new_id(self, value: object) -> int:
        self.ids[id(value)] = len(self.ids)
        self.keep_alive.append(value)
        return self.ids[id(value)]

    def encode(self, value: object, path: str) -> object:
        if value is None or type(value) in (bool, int, float, str):
            return value
        if id(value) in self.ids:
            return {"$ref": self.ids[id(value)]}
        if isinstance(value, np.ndarray):
            if value.dtype.hasobject:
                raise TypeError(f"{path}: an array of Python objects cannot be saved as data")
            name = f"a{len(self.arrays)}"
            self.arrays[name] = value
            return {"$array": name, "id": self._new_id(value)}
        if isinstance(value, np.generic):
            if value.dtype.hasobject:
                raise TypeError(f"{path}: a NumPy object scalar cannot be saved as data")
            return {"$scalar": value.dtype.str, "value": value.item()}
        if type(value) is list:
            node_id = self._new_id(value)
            return {"$list": node_id, "items": [self.encode(item, f"{path}[{k}]") for k, item in enumerate(value)]}
        if type(value) is tuple:
            if id(value) in self.open_tuples:
                raise TypeError(f"{path}: a tuple that contains itself cannot be saved")
            self.open_tuples.add(id(value))
            items = [self.encode(item, f"{path}[{k}]") for k, item in enumerate(value)]
            self.open_tuples.discard(id(value))
            return {"$tuple": items}
        if type(value) is dict:
            node_id = self._new_id(value)
            return {"$dict": node_id, "items": [[self.encode(key, f"{path} key"), self.encode(item, f"{path}[{key!r}]")]
                                                for key, item in value.items()]}
        if type(value) in (set, frozenset):
            return {f"${type(value).__name__}": [self.encode(item, f"{path} item") for item in value]}
        if isinstance(value, type):
            if not _allowed_class(value, self.registered):
                raise TypeError(f"{path}: the class {_class_name(value)} is not one of pydem-edu's")
            return {"$class": _class_name(value)}
        if hasattr(value, "__self__") and hasattr(value, "__func__"):  # a bound method
            name = value.__func__.__name__
            return {"$method": name, "self": self.encode(value.__self__, f"{path}.__self__")}
        cls = type(value)
        if not _allowed_class(cls, self.registered):
            raise TypeError(f"{path}: an object of class {_class_name(cls)} cannot be saved as data (only pydem-edu's "
                            "own classes and registered contact laws can)")
        node_id = self._new_id(value)
        node: dict[str, object] = {"$object": _class_name(cls), "id": node_id}
        if hasattr(value, "__dict__"):
            node["dict"] = {key: self.encode(item, f"{path}.{key}") for key, item in vars(value).items()}
        slots = {name: self.encode(getattr(value, name), f"{path}.{name}") for name in _slot_names(cls)
                 if hasattr(value, name)}
        if slots:
            node["slots"] = slots
        return node


def _checksum(graph_text: str, arrays: Iterable[tuple[str, np.ndarray]]) -> str:
    digest = hashlib.sha256(graph_text.encode())
    for name, array in arrays:
        array = np.ascontiguousarray(array)
        digest.update(f"\n{name} {array.dtype.str} {array.shape}\n".encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


def save_object_graph(path: str | Path, root: object) -> None:
    """Write ``root`` (and everything it holds) to ``path`` as data (module docstring).

    Written to a temporary file beside ``path`` and renamed over it, so ``path`` is either the old
    file or the whole new one; on an error (a full disk) the temporary file is removed and the
    OSError raised.  TypeError (naming where in the graph) if it holds something that is not data:
    a function, a lambda, an object of a class from outside pydem-edu.
    """
    path = Path(path)
    encoder = _Encoder()
    graph_text = json.dumps(encoder.encode(root, "root"), allow_nan=True)
    arrays = sorted(encoder.arrays.items(), key=lambda item: int(item[0][1:]))
    checksum = _checksum(graph_text, arrays)
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(temporary, "wb") as handle:
            np.savez(handle, **{GRAPH_ENTRY: np.array(graph_text), CHECKSUM_ENTRY: np.array(checksum)}, **dict(arrays))
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


class _Decoder:
    def __init__(self, arrays: dict[str, np.ndarray], classes: Callable[[str], type]) -> None:
        self.arrays = arrays
        self.classes = classes
        self.built: dict[int, object] = {}

    def _register(self, node_id: object, value: object) -> None:
        if not isinstance(node_id, int) or node_id in self.built:
            raise ValueError(f"bad or repeated node id {node_id!r}")
        self.built[node_id] = value

    def decode(self, node: object) -> object:
        if node is None or type(node) in (bool, int, float, str):
            return node
        if type(node) is list or type(node) is not dict or len(node) == 0:
            raise ValueError(f"not a node: {str(node)[:60]}")
        tag = next(iter(node))
        if tag == "$ref":
            return self.built[node["$ref"]]
        if tag == "$array":
            array = self.arrays[node["$array"]]
            self._register(node["id"], array)
            return array
        if tag == "$scalar":
            return np.dtype(node["$scalar"]).type(node["value"])
        if tag == "$list":
            items: list = []
            self._register(node["$list"], items)
            items.extend(self.decode(item) for item in node["items"])
            return items
        if tag == "$tuple":
            return tuple(self.decode(item) for item in node["$tuple"])
        if tag == "$dict":
            mapping: dict = {}
            self._register(node["$dict"], mapping)
            for key, value in node["items"]:
                mapping[self.decode(key)] = self.decode(value)
            return mapping
        if tag in ("$set", "$frozenset"):
            return (set if tag == "$set" else frozenset)(self.decode(item) for item in node[tag])
        if tag == "$class":
            return self.classes(node["$class"])
        if tag == "$method":
            owner = self.decode(node["self"])
            function = getattr(type(owner), node["$method"], None)
            if not callable(function) or getattr(function, "__name__", None) != node["$method"]:
                raise ValueError(f"{type(owner).__name__} has no method {node['$method']!r}")
            return function.__get__(owner)
        if tag == "$object":
            cls = self.classes(node["$object"])
            value = object.__new__(cls)
            self._register(node["id"], value)
            state = node.get("dict", {})
            if state:
                value.__dict__.update({str(key): self.decode(item) for key, item in state.items()})
            for name, item in node.get("slots", {}).items():
                if name not in _slot_names(cls):
                    raise ValueError(f"{cls.__name__} has no slot {name!r}")
                object.__setattr__(value, name, self.decode(item))
            return value
        raise ValueError(f"unknown node tag {tag!r}")


def _resolve_class(name: str, registered: dict[str, type]) -> type:
    """The class ``"module:qualname"`` names, if a graph may hold it; ValueError otherwise.  Imports only
    pydem-edu's own modules; a registered law from elsewhere is looked up in ``registered``."""
    module_name, _, qualname = str(name).partition(":")
    if name in registered:
        return registered[name]
    if not _own_module(module_name) or not qualname or "<" in qualname:
        raise ValueError(f"the class {name!r} is not one of pydem-edu's nor a registered contact law")
    target: object = importlib.import_module(module_name)
    for part in qualname.split("."):
        target = getattr(target, part)
    if not isinstance(target, type) or not _allowed_class(target, registered):
        raise ValueError(f"{name!r} is not a class a graph may hold")
    return target


def load_object_graph(path: str | Path, what: str = "file", advice: str = "") -> object:
    """The object graph saved in ``path`` by :func:`save_object_graph`; InputFileError naming the file
    (``what`` says what it is: "checkpoint"; ``advice`` ends the message: what to do instead) if it
    is not one, is damaged (checksum) or was cut short."""
    path = Path(path)
    advice = f": {advice}" if advice else ""

    def refuse(reason: str) -> InputFileError:
        return InputFileError(f"{path} {reason}{advice}")

    with open(path, "rb") as handle:
        if handle.read(4) != b"PK\x03\x04":  # every .npz is a zip archive
            raise refuse(f"is not a pydem-edu {what} (not an .npz archive)")
    try:
        with np.load(path, allow_pickle=False) as archive:
            names = set(archive.files)
            if not {GRAPH_ENTRY, CHECKSUM_ENTRY} <= names:
                raise refuse(f"is not a pydem-edu {what} (no {GRAPH_ENTRY!r} and {CHECKSUM_ENTRY!r} entries)")
            graph_text = str(archive[GRAPH_ENTRY])
            checksum = str(archive[CHECKSUM_ENTRY])
            arrays = {name: archive[name] for name in names - {GRAPH_ENTRY, CHECKSUM_ENTRY}}
    except InputFileError:
        raise
    except Exception as error:  # zipfile and NumPy, parsing a damaged file, raise many kinds
        raise refuse(f"is not a readable pydem-edu {what} (damaged or cut short: {type(error).__name__})") from None
    ordered = sorted(arrays.items(), key=lambda item: int(item[0][1:]) if item[0][1:].isdigit() else -1)
    if _checksum(graph_text, ordered) != checksum:
        raise refuse(f"is damaged: its contents do not match its SHA-256 checksum (a changed or corrupted {what})")
    try:
        registered = _registered_law_classes()
        return _Decoder(arrays, lambda name: _resolve_class(name, registered)).decode(json.loads(graph_text))
    except (ValueError, KeyError, TypeError, AttributeError, ImportError, IndexError, RecursionError) as error:
        raise refuse(f"is not a pydem-edu {what} this version can read ({type(error).__name__}: {error})") from None
