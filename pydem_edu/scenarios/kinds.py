"""The kinds of scenario, found by name: what the CLI and the sweeps read instead of dispatching on names.

A kind is a :class:`ScenarioKind`: its name (``"avalanche"``, ``"chute"``, ``"heap"``), its scenario
class (a frozen dataclass following :class:`Scenario`), and the function that runs one scenario of
it into an output directory.  The built-in kinds are registered below; a package adds its own in its
``pyproject.toml``, like a contact law::

    [project.entry-points."pydem_edu.scenario_kinds"]
    my_slope = "my_package.my_module:MY_SLOPE_KIND"    # a ScenarioKind

after which ``pydem-edu scenario``, ``pydem-edu run`` and the sweep files know its presets.  Adding a
kind is one file: the dataclass, its presets, its runner and the ``ScenarioKind`` that names them.
"""

from __future__ import annotations

import difflib
import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from typing import ClassVar, Protocol

from pydem_edu.errors import InputError, UnknownNameError
from pydem_edu.scenarios.files import read_scenario_table, refuse_name_with_preset

ENTRY_POINT_GROUP = "pydem_edu.scenario_kinds"


class Scenario(Protocol):
    """What every kind's scenario class provides (the built-in ones are frozen dataclasses).

    ``kind``: the kind's name; ``quick_changes``: the fields the quick version changes; ``name``:
    the scenario's own name (a preset's, or the user's).  Built from a preset
    (:meth:`from_preset`, names in :meth:`presets`; its ``changes`` are fields, never ``name``) or a
    file (:meth:`from_toml`), written back by :meth:`to_toml`; :meth:`replace` returns a changed
    copy, validated again.
    """

    kind: ClassVar[str]
    quick_changes: ClassVar[dict[str, object]]
    name: str

    @classmethod
    def presets(cls) -> Sequence[str]: ...

    @classmethod
    def from_preset(cls, name: str, /, quick: bool = False, **changes: object) -> Scenario: ...

    @classmethod
    def from_toml(cls, path: str | Path) -> Scenario: ...

    def to_toml(self) -> str: ...

    def replace(self, **changes: object) -> Scenario: ...


#: what :func:`register_scenario_kind` checks a scenario class for
SCENARIO_MEMBERS = ("kind", "quick_changes", "presets", "from_preset", "from_toml", "to_toml", "replace")


@dataclass(frozen=True)
class ScenarioKind:
    """One kind of scenario: ``name``, ``scenario_class`` and ``runner``, the dotted path
    ``"module:function"`` of ``run(scenario, out, *, cache_dir, progress, vtk, animation) -> metrics``
    (None: the kind has no single-run driver yet; its own command runs it), a one-line ``summary``, and
    ``resumable``: the runner also takes ``resume`` (Ctrl-C leaves a checkpoint that ``--resume`` continues)."""

    name: str
    scenario_class: type
    runner: str | None
    summary: str
    resumable: bool = False

    def presets(self) -> Sequence[str]:
        return self.scenario_class.presets()

    def run_function(self) -> Callable[..., dict]:
        """The runner, imported on first use (the drivers import plotting and I/O)."""
        if self.runner is None:
            raise InputError(f"a {self.name} scenario has no `pydem-edu run` driver yet; see `pydem-edu --help`")
        module, function = self.runner.split(":")
        return getattr(importlib.import_module(module), function)


_kinds: dict[str, ScenarioKind] = {}
_entry_points_loaded = False


def register_scenario_kind(kind: ScenarioKind) -> ScenarioKind:
    """Register ``kind`` under its name; its presets must not clash with another kind's."""
    if not isinstance(kind, ScenarioKind):
        raise TypeError(f"kind must be a ScenarioKind, got {kind!r}")
    missing = [member for member in SCENARIO_MEMBERS if not hasattr(kind.scenario_class, member)]
    if not isinstance(kind.scenario_class, type) or missing:
        raise TypeError(f"{kind.name}: scenario_class {kind.scenario_class!r} lacks the Scenario protocol's "
                        f"{', '.join(missing) or 'members'}")
    if kind.scenario_class.kind != kind.name:
        raise ValueError(f"{kind.name}: scenario_class.kind is {kind.scenario_class.kind!r}, not {kind.name!r}")
    existing = _kinds.get(kind.name)
    if existing is not None and existing != kind:
        raise ValueError(f"a scenario kind named {kind.name!r} is already registered ({existing.scenario_class})")
    for other in _kinds.values():
        clash = set(other.presets()) & set(kind.presets()) if other.name != kind.name else set()
        if clash:
            raise ValueError(f"scenario kind {kind.name!r}: preset(s) {sorted(clash)} belong to {other.name!r}")
    _kinds[kind.name] = kind
    return kind


def _load_entry_points() -> None:
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    for entry in entry_points(group=ENTRY_POINT_GROUP):
        if entry.name not in _kinds:
            register_scenario_kind(entry.load())


def scenario_kinds() -> dict[str, ScenarioKind]:
    """Every registered kind, built-in and from installed packages, by name."""
    _load_entry_points()
    return dict(_kinds)


def scenario_kind(name: str) -> ScenarioKind:
    """The kind called ``name``; UnknownNameError listing the kinds (with a close match)."""
    kinds = scenario_kinds()
    if name not in kinds:
        close = difflib.get_close_matches(str(name), kinds, n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        raise UnknownNameError(f"unknown scenario kind {name!r}.{hint} Kinds: {', '.join(sorted(kinds))}")
    return kinds[name]


def all_presets() -> dict[str, ScenarioKind]:
    """Every preset name of every kind, with its kind."""
    return {preset: kind for kind in scenario_kinds().values() for preset in kind.presets()}


def _file_path(name: str, directory: Path | None) -> Path:
    """A scenario file's path: relative ones are read from ``directory`` (default: the working directory)."""
    return Path(name) if directory is None or Path(name).is_absolute() else directory / name


def kind_of(name: str, directory: Path | None = None) -> ScenarioKind:
    """The kind of a preset name or of a scenario file (its ``kind`` key; "avalanche" if absent).

    A relative file path is read from ``directory`` (default: the working directory)."""
    if str(name).endswith(".toml"):
        path = _file_path(name, directory)
        table = read_scenario_table(path)
        kind = table.get("kind", "avalanche")
        if not isinstance(kind, str):
            raise InputError(f"{path}: kind = {kind!r} must be a string ({', '.join(sorted(scenario_kinds()))})")
        try:
            return scenario_kind(kind)
        except UnknownNameError as error:
            raise UnknownNameError(f"{path}: {error.args[0]}") from None
    presets = all_presets()
    if name not in presets:
        close = difflib.get_close_matches(str(name), presets, n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        listing = "; ".join(f"{kind.name}: {', '.join(kind.presets())}" for kind in scenario_kinds().values())
        raise UnknownNameError(f"unknown preset {name!r}.{hint} Valid presets ({listing}); or a scenario file (.toml)")
    return presets[name]


def load_scenario(name: str, /, quick: bool = False, directory: Path | None = None, **changes: object) -> Scenario:
    """The scenario named by a preset (of any kind) or a scenario file, in its ``quick`` version if
    asked, with ``changes`` to its fields (validated by the scenario).  A ``name`` among the
    changes renames a file's scenario; beside a preset it is refused
    (:func:`~pydem_edu.scenarios.files.refuse_name_with_preset`)."""
    kind = kind_of(name, directory)
    cls = kind.scenario_class
    if str(name).endswith(".toml"):
        path = _file_path(name, directory)
        scenario = cls.from_toml(path)  # the kind reads its own file (and any keys only files have)
        if quick or changes:
            scenario = scenario.replace(**({**cls.quick_changes, **changes} if quick else changes))
        return scenario
    refuse_name_with_preset(name, changes)  # before a kind's from_preset reads it as its argument twice
    return cls.from_preset(name, quick=quick, **changes)


def _register_built_in_kinds() -> None:
    from pydem_edu.scenarios.avalanche import AvalancheScenario
    from pydem_edu.scenarios.chute import ChuteScenario
    from pydem_edu.scenarios.profile import ProfileScenario
    from pydem_edu.scenarios.repose import ReposeScenario

    register_scenario_kind(ScenarioKind("avalanche", AvalancheScenario, "pydem_edu.runs.avalanche:run_avalanche",
                                        "a section 3 rock avalanche (Table 2's models)", resumable=True))
    register_scenario_kind(ScenarioKind("chute", ChuteScenario, "pydem_edu.runs.chute:run_chute",
                                        "a section 4 laboratory chute (experiments 87, 97, 117)", resumable=True))
    register_scenario_kind(ScenarioKind("heap", ReposeScenario, "pydem_edu.runs.repose:run_heap",
                                        "a section 4.2 angle-of-repose heap (one packing seed)", resumable=True))
    register_scenario_kind(ScenarioKind("profile", ProfileScenario, "pydem_edu.runs.avalanche:run_avalanche",
                                        "a section 3 avalanche on a topographic profile of your own", resumable=True))


_register_built_in_kinds()
