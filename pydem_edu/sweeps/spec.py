"""A sweep file: a base scenario and the runs to make from it, validated before anything runs.

Format (TOML)::

    [sweep]
    base = "model3"      # a Table 2 preset, a chute experiment (exp87 ...), or a scenario .toml
    quick = true         # the quick version of the base (default false)

    [scenario]           # optional: changes applied to every run
    max_duration = 60.0

    [grid]               # every combination of these lists (a Cartesian product)
    seed = [0, 1]

    [zip]                # lists of one length, varied together (phi_m = delta, as in Figure 7)
    phi_m = [25.0, 27.0, 29.0]
    delta = [25.0, 27.0, 29.0]

    [[runs]]             # or (and) an explicit list of runs
    phi_m = 35.0
    delta = 25.0

The runs are ``grid x zip`` (either may be absent) followed by the explicit ``runs``; the first
table's list varies slowest.  ``base`` itself may be swept (in ``[grid]``, ``[zip]`` or ``[[runs]]``),
so one file can run several presets, for instance every Table 2 model with five packing seeds::

    [grid]
    seed = [0, 1, 2, 3, 4]
    base = ["model1", "model2", "model3"]

All bases of a sweep are of one kind (:mod:`pydem_edu.scenarios.kinds`: section 3 avalanches,
section 4 chutes, or a kind of one's own); ``[sweep] base`` is then
the default for runs that name none.  Any field of the base scenario may be swept
(``pydem-edu scenario model3`` lists them): phi_m, delta, CRd, CRs, particle_type,
normal_law (the law), damping_chi, seed, ...  Errors (unknown parameter, empty list, lists of
different lengths in ``zip``, a value of the wrong type or out of range, an empty sweep) are raised
here, naming the parameter and the run, before any run starts.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass
from pathlib import Path

from pydem_edu.errors import InputError, UnknownNameError
from pydem_edu.io.inputs import parse_toml, read_text
from pydem_edu.scenarios.files import check_names, coerce_value, field_types
from pydem_edu.scenarios.kinds import Scenario, kind_of, load_scenario, scenario_kind

_TABLES = {"sweep", "scenario", "grid", "zip", "runs"}


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: the base, the fixed changes and one parameter dict per run."""

    base: str  # the default base (a run's own "base" parameter, when swept, wins)
    kind: str  # the bases' kind: "avalanche" (section 3), "chute" (section 4), ... (pydem_edu.scenarios.kinds)
    quick: bool
    fixed: dict
    runs: tuple[dict, ...]
    swept: tuple[str, ...]
    source: str  # the sweep file's text

    def scenario(self, params: dict) -> Scenario:
        """The scenario of one run: its base, the fixed changes, then the run's other parameters."""
        changes = {**self.fixed, **params}
        base = changes.pop("base", self.base)
        return load_scenario(base, quick=self.quick, directory=self._directory, **changes)

    def key(self, params: dict) -> str:
        """A stable identity of a run: a hash of its full scenario."""
        text = json.dumps(self.scenario(params).__dict__, sort_keys=True, default=str)
        return hashlib.sha1(text.encode()).hexdigest()[:12]

    _directory: Path = Path(".")


def _kind(base: str, directory: Path | None = None) -> str:
    """The name of the kind of scenario a base names (a preset, or a scenario file's ``kind``)."""
    return kind_of(base, directory).name


def _field_types(kind: str) -> dict[str, type]:
    return {name: kind_type for name, kind_type in field_types(scenario_kind(kind).scenario_class).items()
            if name != "name"}


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file (module docstring); every run's scenario is built once here."""
    path = Path(path)
    source = read_text(path, "sweep file")
    data = parse_toml(source, path, "sweep file")
    unknown = set(data) - _TABLES
    if unknown:
        raise UnknownNameError(f"{path}: unknown table(s) {sorted(unknown)}; a sweep file has "
                               f"{', '.join(sorted(_TABLES))}")
    sweep = data.get("sweep")
    if not isinstance(sweep, dict) or "base" not in sweep:
        raise InputError(f"{path}: a sweep file needs a [sweep] table with base = \"model3\" (or exp87, or a .toml)")
    extra = set(sweep) - {"base", "quick"}
    if extra:
        raise UnknownNameError(f"{path}: unknown key(s) {sorted(extra)} in [sweep]; allowed: base, quick")
    base = sweep["base"]
    if not isinstance(base, str):
        raise InputError(f"{path}: [sweep] base = {base!r} must be a string (a preset, exp87, or a .toml); "
                         f"to run several bases, sweep base in [grid], [zip] or [[runs]]")
    quick = sweep.get("quick", False)
    if not isinstance(quick, bool):
        raise InputError(f"{path}: [sweep] quick = {quick!r} must be true or false")
    kind = _kind(base, path.parent)
    if scenario_kind(kind).runner is None:
        raise InputError(f"{path}: [sweep] base = {base!r} is a {kind} scenario, a kind with no run driver to sweep")
    types = {**_field_types(kind), "base": str}

    fixed = dict(data.get("scenario", {}))
    check_names(fixed, types, f"{path} [scenario]")
    fixed = {k: coerce_value(k, v, types[k], f"{path} [scenario]") for k, v in fixed.items()}

    axes: list[list[dict]] = []
    for table in (t for t in data if t in ("grid", "zip")):  # in the file's order
        if table == "grid":
            grid = data["grid"]
            check_names(grid, types, f"{path} [grid]")
            for name, values in grid.items():
                if not isinstance(values, list):
                    raise InputError(f"{path} [grid]: {name} = {values!r} must be a list of values")
                if not values:
                    raise InputError(f"{path} [grid]: {name} has an empty list: the grid would have no run")
                axes.append([{name: coerce_value(name, v, types[name], f"{path} [grid]")} for v in values])
            continue
        zipped = data["zip"]
        check_names(zipped, types, f"{path} [zip]")
        lengths = {}
        for name, values in zipped.items():
            if not isinstance(values, list):
                raise InputError(f"{path} [zip]: {name} = {values!r} must be a list of values")
            if not values:
                raise InputError(f"{path} [zip]: {name} has an empty list")
            lengths[name] = len(values)
        if len(set(lengths.values())) > 1:
            raise InputError(f"{path} [zip]: the lists must have one length, got {lengths}")
        n = next(iter(lengths.values()), 0)
        axes.append([{name: coerce_value(name, zipped[name][k], types[name], f"{path} [zip]") for name in zipped}
                     for k in range(n)])
    runs = [dict(itertools.chain.from_iterable(d.items() for d in combo)) for combo in itertools.product(*axes)] \
        if axes else []
    explicit = data.get("runs", [])
    if not isinstance(explicit, list):
        raise InputError(f"{path}: runs must be an array of tables ([[runs]])")
    for k, run in enumerate(explicit):
        check_names(run, types, f"{path} [[runs]] #{k + 1}")
        runs.append({name: coerce_value(name, v, types[name], f"{path} [[runs]] #{k + 1}") for name, v in run.items()})
    if not runs:
        raise InputError(f"{path}: the sweep has no run: give a [grid], a [zip] or [[runs]]")
    if "base" in fixed:
        raise InputError(f"{path} [scenario]: base is set in [sweep] (or swept in [grid], [zip], [[runs]])")
    for k, run in enumerate(runs):
        if "base" in run and _kind(run["base"], path.parent) != kind:
            raise InputError(f"{path}: run #{k + 1} has base = {run['base']!r}, a {_kind(run['base'], path.parent)}, "
                             f"in a sweep of "
                             f"{kind}s ([sweep] base = {base!r}): one sweep runs one kind of scenario")
    swept = tuple(dict.fromkeys(name for run in runs for name in run))
    spec = SweepSpec(base, kind, quick, fixed, tuple(runs), swept, source)
    object.__setattr__(spec, "_directory", path.parent)
    keys = set()
    for k, run in enumerate(runs):  # every scenario is valid, and no two runs are the same
        try:
            key = spec.key(run)
        except (InputError, UnknownNameError) as error:  # a value or name refused: the same error, saying which run
            raise type(error)(f"{path}: run #{k + 1} {run}: {error}") from None
        if key in keys:
            raise InputError(f"{path}: run #{k + 1} {run} repeats an earlier run")
        keys.add(key)
    return spec
