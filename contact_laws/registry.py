"""Find contact laws by name; third-party packages add theirs through an entry-point group.

A package that ships a law declares it in its own ``pyproject.toml``::

    [project.entry-points."pydem_edu.contact_laws"]
    my_law = "my_package.my_module:MyLaw"

after which ``contact_laws.get("my_law")`` returns the class and scenario files can name it.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from importlib.metadata import entry_points

from contact_laws.base import ContactLaw

ENTRY_POINT_GROUP = "pydem_edu.contact_laws"

_registry: dict[str, type[ContactLaw]] = {}
_entry_points_loaded = False


def register(name: str, law: type[ContactLaw]) -> type[ContactLaw]:
    """Register ``law`` under ``name`` (a snake_case string); returns the class (usable as decorator)."""
    if not (isinstance(law, type) and issubclass(law, ContactLaw)):
        raise TypeError(f"law must be a ContactLaw subclass, got {law!r}")
    existing = _registry.get(name)
    if existing is not None and existing is not law:
        raise ValueError(f"a contact law named {name!r} is already registered ({existing.__module__}.{existing.__name__})")
    _registry[name] = law
    return law


def unregister(names: Iterable[str]) -> None:
    """Forget the laws registered as ``names`` (a law file that failed half-way: contact_laws.law_files)."""
    for name in names:
        _registry.pop(name, None)


def _load_entry_points() -> None:
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name not in _registry:
            register(ep.name, ep.load())


def available() -> list[str]:
    """Names of every registered law, built-in and from installed packages."""
    _load_entry_points()
    return sorted(_registry)


def registered_classes() -> list[type[ContactLaw]]:
    """The class of every registered law, built-in and from installed packages."""
    _load_entry_points()
    return list(_registry.values())


def get(name: str) -> type[ContactLaw]:
    """The law class registered as ``name``; a KeyError lists the names (with a close match)."""
    _load_entry_points()
    try:
        return _registry[name]
    except KeyError:
        close = difflib.get_close_matches(name, _registry, n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        raise KeyError(f"unknown contact law {name!r}.{hint} Registered laws: {', '.join(sorted(_registry))}") from None


def make(name: str, **params: object) -> ContactLaw:
    """Instantiate the law registered as ``name`` with ``params``."""
    return get(name)(**params)
