"""Scenario files: one TOML round trip for every kind of scenario, and the value checks it shares
with the sweep files.

A scenario file holds one ``[scenario]`` table::

    [scenario]
    kind = "chute"       # the kind of scenario (pydem_edu.scenarios.kinds); "avalanche" if absent
    preset = "exp87"     # optional: start from a preset of that kind
    quick = true         # optional: its quick version
    phi_m = 30.0         # any field of the kind's dataclass, with the field's type

``pydem-edu scenario NAME`` prints a complete file for any preset, every key with its unit in a
comment.  Nothing in a file is ignored: another table (a misspelled ``[scenari]``, a sweep file's
``[sweep]``) or a key above ``[scenario]`` is refused, and so is an unknown key, with the closest
valid one named; a value of the wrong type names the key, the value and the type it must have;
``name`` beside ``preset`` is refused (a preset's scenario carries the preset's name); a value out
of its range is refused by the scenario's own checks (its ``__post_init__``), and the message is
prefixed with the file.
"""

from __future__ import annotations

import difflib
import json
import types
import typing
from collections.abc import Iterable
from dataclasses import asdict, fields
from pathlib import Path

from pydem_edu.errors import InputError, UnknownNameError
from pydem_edu.io.inputs import read_toml

#: keys of a [scenario] table that are not fields of the dataclass
FILE_KEYS = ("kind", "preset", "quick")

_EXPECTED = {float: "a number", int: "an integer", str: "a string", bool: "true or false"}


def field_types(scenario_class: type) -> dict[str, type]:
    """Each dataclass field's value type (``float | None`` counts as float: TOML has no null)."""
    hints = typing.get_type_hints(scenario_class)
    result = {}
    for f in fields(scenario_class):
        hint = hints[f.name]
        if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
            hint = next(h for h in typing.get_args(hint) if h is not type(None))
        result[f.name] = hint
    return result


def describe_type(kind: object) -> str:
    """How a value of ``kind`` is written in a file, for error messages ("a number", "a list of numbers")."""
    if typing.get_origin(kind) is tuple:
        item = describe_type(typing.get_args(kind)[0])
        plural = {"a number": "numbers", "an integer": "integers", "a string": "strings"}.get(item)
        return f"a list of {plural or item.replace('a list', 'lists', 1)}"
    if typing.get_origin(kind) is dict:
        return "a table of numbers or true/false ({ name = value, ... })"
    return _EXPECTED.get(kind, getattr(kind, "__name__", str(kind)))


def coerce_value(name: str, value: object, kind: type, where: str) -> object:
    """``value`` as a ``kind`` (an integer is a float too; a list is a ``tuple[X, ...]`` of coerced
    items); ValueError naming ``where``, the key and the type."""
    if typing.get_origin(kind) is tuple:
        if not isinstance(value, list | tuple):
            raise InputError(f"{where}: {name} = {value!r} must be {describe_type(kind)}")
        item = typing.get_args(kind)[0]
        try:
            return tuple(coerce_value(name, v, item, where) for v in value)
        except InputError:
            raise InputError(f"{where}: {name} = {value!r} must be {describe_type(kind)}") from None
    if typing.get_origin(kind) is dict:  # a table of numbers and booleans (a law's parameters)
        if not isinstance(value, dict) or not all(isinstance(k, str) and isinstance(v, int | float | bool)
                                                  for k, v in value.items()):
            raise InputError(f"{where}: {name} = {value!r} must be {describe_type(kind)}")
        return dict(value)
    if kind is float and isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, kind) and not (kind is int and isinstance(value, bool)):
        return value
    raise InputError(f"{where}: {name} = {value!r} must be {describe_type(kind)}")


def check_names(names: Iterable[str], valid: Iterable[str], where: str, what: str = "parameter") -> None:
    """UnknownNameError (a KeyError) for the first name not in ``valid``, with the closest valid one."""
    valid = sorted(valid)
    for name in names:
        if name not in valid:
            close = difflib.get_close_matches(name, valid, n=1)
            hint = f" Did you mean {close[0]!r}?" if close else ""
            raise UnknownNameError(f"{where}: unknown {what} {name!r}.{hint} Valid: {', '.join(valid)}")


def scenario_to_toml(scenario: object, header: Iterable[str], units: dict[str, str]) -> str:
    """``scenario`` (a dataclass with a ``kind``) as a scenario file: the header as comments, the kind,
    then every field with its unit in a comment."""
    lines = [f"# {line}" if line else "#" for line in header]
    lines += ["[scenario]", f"kind = {json.dumps(type(scenario).kind)}"]
    for key, value in asdict(scenario).items():
        if value is None:  # a field whose default is derived (e.g. from the material): left out
            lines.append(f"# {key} = (derived)" + (f"  # {units[key]}" if key in units else ""))
            continue
        unit = units.get(key, "")
        comment = f"  # {unit}" if unit else ""
        if isinstance(value, tuple) and value and isinstance(value[0], tuple):  # rows: one per line
            lines.append(f"{key} = [{comment}")
            lines += [f"    {_toml_value(row)}," for row in value]
            lines.append("]")
        else:
            lines.append(f"{key} = {_toml_value(value)}{comment}")
    return "\n".join(lines) + "\n"


def _toml_value(value: object) -> str:
    """``value`` (a string, bool, number or tuple of them) as TOML; floats by repr (they read back exactly)."""
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, tuple):
        return "[" + ", ".join(_toml_value(item) for item in value) + "]"
    if isinstance(value, dict):  # an inline table
        return "{ " + ", ".join(f"{key} = {_toml_value(item)}" for key, item in value.items()) + " }" if value else "{}"
    return str(value)


def check_changes(scenario_class: type, changes: Iterable[str], where: str, what: str = "scenario key") -> None:
    """UnknownNameError for a change (a keyword of ``from_preset`` or ``replace``) that is not a field
    of ``scenario_class``, with the closest field named (instead of Python's "unexpected keyword")."""
    check_names(changes, [f.name for f in fields(scenario_class)], where, what)


def refuse_name_with_preset(preset: str, changes: dict, where: str = "") -> None:
    """InputError if ``changes`` give a ``name`` to a scenario built from ``preset``.

    A preset's scenario carries the preset's name: Table 2's results (``paper_results``) and the
    ensemble reports find a run by it, so a renamed preset would silently lose them, and Python
    would call the two names one argument twice (a TypeError).  To run a changed copy under a
    name of one's own, print the preset as a file and edit its ``name``."""
    if "name" in changes:
        prefix = f"{where}: " if where else ""
        raise InputError(f"{prefix}name = {changes['name']!r} and preset = {preset!r} together: a preset's scenario "
                         "is named after the preset (Table 2's results and the ensemble reports find a run by its "
                         f"name); drop name, or write the preset out (`pydem-edu scenario {preset}`) and edit its name")


def _refuse_other_entries(data: dict, path: str | Path) -> None:
    """UnknownNameError for anything of a scenario file outside its [scenario] table: TOML reads a
    misspelled table or a key above the first table without a word, and the run would not see it."""
    tables, keys = [], []
    for name, value in data.items():
        if name == "scenario":
            continue
        if isinstance(value, dict):
            tables.append(f"[{name}]")
        elif isinstance(value, list) and value and all(isinstance(item, dict) for item in value):
            tables.append(f"[[{name}]]")
        else:
            keys.append(name)
    if keys:
        name = keys[0]
        raise UnknownNameError(f"{path}: {name} = {data[name]!r} lies outside the [scenario] table; a scenario "
                               "file's keys go below its [scenario] line")
    if tables:
        if "sweep" in data:
            hint = " This is a sweep file: run it with `pydem-edu sweep`."
        else:
            close = difflib.get_close_matches(tables[0].strip("[]"), ["scenario"], n=1)
            hint = " Did you mean [scenario]?" if close else ""
        raise UnknownNameError(f"{path}: unknown table(s) {', '.join(sorted(tables))}.{hint} A scenario file has "
                               "one table, [scenario] (see `pydem-edu scenario model3`)")


def read_scenario_table(path: str | Path) -> dict:
    """The ``[scenario]`` table of the file ``path`` (a copy); InputError naming the file if it has
    none, UnknownNameError for any other table or key (the module docstring)."""
    data = read_toml(path, "scenario file")
    _refuse_other_entries(data, path)
    table = data.get("scenario")
    if not isinstance(table, dict):
        raise InputError(f"{path}: a scenario file needs a [scenario] table (see `pydem-edu scenario model3`)")
    return dict(table)


def scenario_from_table(scenario_class: type, table: dict, where: str) -> object:
    """Build a ``scenario_class`` from a [scenario] table (``preset``, ``quick`` and fields; ``kind``
    already chosen by the caller): the checks of the module docstring, errors prefixed with ``where``."""
    table = {key: value for key, value in table.items() if key != "kind"}
    preset = table.pop("preset", None)
    quick = table.pop("quick", False)
    if not isinstance(quick, bool):
        raise InputError(f"{where}: quick = {quick!r} must be true or false")
    value_types = field_types(scenario_class)
    check_names(table, value_types, where, "scenario key")
    table = {key: coerce_value(key, value, value_types[key], where) for key, value in table.items()}
    if preset is not None:
        refuse_name_with_preset(str(preset), table, where)
    try:
        if preset is not None:
            return scenario_class.from_preset(str(preset), quick=quick, **table)
        return scenario_class(**({**scenario_class.quick_changes, **table} if quick else table))
    except UnknownNameError as error:  # a preset name
        raise UnknownNameError(f"{where}: {error.args[0]}") from None
    except InputError as error:  # a value out of its range, named by the scenario's check (same type)
        raise type(error)(f"{where}: {error}") from None


def scenario_from_file(scenario_class: type, path: str | Path) -> object:
    """A ``scenario_class`` from the scenario file ``path``, whose ``kind`` must be the class's
    (a file without one is an avalanche's, as files were before kinds existed)."""
    table = read_scenario_table(path)
    kind = table.get("kind", "avalanche")
    if kind != scenario_class.kind:
        raise InputError(f"{path}: kind = {kind!r}; {scenario_class.__name__} reads {scenario_class.kind} scenario files")
    return scenario_from_table(scenario_class, table, str(path))
