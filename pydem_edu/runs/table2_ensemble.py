"""Table 2 as an ensemble: the mean and spread of each model over a sweep's packing seeds, beside the paper.

``write_table2_ensemble(sweep_dir, out)`` (``pydem-edu table2-ensemble SWEEP_DIR --out DIR``) reads a
sweep directory written by ``pydem-edu sweep`` (typically of ``docs/results/table2_ensemble.toml``:
the 16 models, five REDF packings each): its ``index.sqlite`` and each finished run's
``runs/KEY/metrics.json``.  Only runs with status ``done`` count.  A run belongs to the model its
scenario names (``metrics.json`` ``scenario.name``; without a ``metrics.json``, the run's ``base``
parameter, else the sweep file's base) if its particle type, phi_m, delta, CRd and CRs are that
model's; any other run (a variation of a preset) is listed as not counted.  It writes into ``out``:

* ``table2_ensemble.csv`` -- long form, header ``model,quantity,paper,mean,sd,n``: for every model
  (``1`` ... ``15``, ``8b``) and every Table 2 quantity (``L F G sigma Lf Tf t_s zeta N_d V_m N_c``;
  m, deg, s, m/s, counts) the paper's value, the mean over the runs that have the quantity, the
  sample standard deviation (ddof = 1; empty when n < 2) and n; plus a ``wall_s`` row (the runs'
  wall time [s], paper empty).  A model without a finished run has n = 0 and empty mean and sd.
* ``table2_ensemble.md`` -- a table (each cell ``mean ± sd (paper)``), the seeds per model, how it
  was made, the models within 10 % (L, G) and 2 deg (F) of the paper, and the section 3.5
  statements judged on the means with their standard errors (:func:`ensemble_statements`).
* ``figure7_ensemble.png`` -- Figure 7 (models 3-9 with 8b: C particles, phi_m = delta,
  CRd = CRs = 1): the means with error bars of one sd beside the paper's points.

A model that has no finished run is reported as missing; no number is made up for it.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import platform
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from datetime import datetime
from pathlib import Path

from pydem_edu.errors import InputFileError
from pydem_edu.io.files import _atomic_write, make_directory
from pydem_edu.plot.snapshots import save_figure
from pydem_edu.runs.avalanche import TABLE2_QUANTITIES
from pydem_edu.scenarios.banton2009 import PAPER_PARTICLE_COUNTS, TABLE2, Table2Model
from pydem_edu.sweeps.index import SweepIndex

#: the unit of each quantity in the tables ("" for counts and zeta)
UNITS = {"L": "m", "F": "deg", "G": "deg", "sigma": "m", "Lf": "m", "Tf": "m", "t_s": "s", "zeta": "", "N_d": "",
         "V_m": "m/s", "N_c": "", "wall_s": "s"}

#: Figure 7's models: C particles, phi_m = delta from 25 to 35 deg, CRd = CRs = 1
FRICTION_MODELS = ("model3", "model4", "model5", "model6", "model7", "model8", "model8b", "model9")

#: a difference counts as resolved when it is larger than this many standard errors
RESOLVED_SE = 2.0

#: the verdicts of a statement
HOLDS, DOES_NOT_HOLD, NOT_DECIDED = "holds", "does not hold", "not decided"

_PARAMETERS = ("particle_type", "phi_m", "delta", "CRd", "CRs")


@dataclass(frozen=True)
class Spread:
    """The mean of ``n`` values, their sample standard deviation ``sd`` (ddof = 1; None when n < 2), in the quantity's unit."""

    mean: float | None
    sd: float | None
    n: int

    @property
    def se(self) -> float | None:
        """The standard error of the mean, sd / sqrt(n) (None when n < 2)."""
        return None if self.sd is None else self.sd / math.sqrt(self.n)


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def spread(values: Iterable[float | None]) -> Spread:
    """Mean and sample standard deviation (ddof = 1) of the values that are numbers (None and NaN are left out)."""
    numbers = [float(v) for v in values if _is_number(v)]
    n = len(numbers)
    if n == 0:
        return Spread(None, None, 0)
    mean = sum(numbers) / n
    sd = math.sqrt(sum((v - mean) ** 2 for v in numbers) / (n - 1)) if n >= 2 else None
    return Spread(mean, sd, n)


@dataclass
class ModelRuns:
    """The runs of one Table 2 model in the sweep: the finished ones (``done``) and how many are not."""

    model: Table2Model
    done: list[dict] = field(default_factory=list)  # each {"key", "seed", "ours", "wall_s", "scenario"}
    failed: list[dict] = field(default_factory=list)  # each {"key", "seed", "error"}
    pending: int = 0
    running: int = 0

    def spread(self, quantity: str) -> Spread:
        """The spread of ``quantity`` (a Table 2 quantity or ``wall_s``) over the finished runs that have it."""
        if quantity == "wall_s":
            return spread(run["wall_s"] for run in self.done)
        return spread(run["ours"].get(quantity) for run in self.done)

    def values(self, quantity: str) -> list[float]:
        """The finite values of ``quantity`` over the finished runs (those that have it)."""
        return [float(v) for v in (run["ours"].get(quantity) for run in self.done) if _is_number(v)]


@dataclass
class Ensemble:
    """A sweep directory read as Table 2 ensembles (:func:`read_ensemble`)."""

    directory: Path
    models: dict[str, ModelRuns]  # every Table 2 model, in the table's order
    counts: dict[str, int]  # the index's runs by status
    not_counted: list[str]  # finished runs that are no Table 2 model, with the reason
    differences: dict[str, list]  # scenario fields (not name, seed) in which counted runs differ from the presets
    machines: list[str]  # the platforms the counted runs ran on

    def spread(self, name: str, quantity: str) -> Spread:
        return self.models[name].spread(quantity)

    def missing(self) -> list[str]:
        """The models without a finished run."""
        return [name for name, runs in self.models.items() if not runs.done]


def paper_values(name: str) -> dict[str, float]:
    """The paper's Table 2 results of model ``name``, with N_c (the particles in the box, section 3.2)."""
    row = TABLE2[name]
    return {**row.paper, "N_c": PAPER_PARTICLE_COUNTS[row.particle_type]}


def _label(name: str) -> str:
    return name.removeprefix("model")


def _is_model(row: Table2Model, values: Mapping[str, object]) -> str | None:
    """None if ``values`` (a scenario or a run's parameters) agree with the model's Table 2 parameters, else why not."""
    wrong = [f"{key} = {values[key]!r}" for key in _PARAMETERS if key in values and values[key] != getattr(row, key)]
    return None if not wrong else f"not {row.name}'s parameters ({', '.join(wrong)})"


def _default_base(index: SweepIndex) -> str | None:
    """The [sweep] base of the sweep file last started in this directory (its text is in the index)."""
    row = index.connection.execute("SELECT source FROM sweep ORDER BY started DESC LIMIT 1").fetchone()
    if row is None:
        return None
    try:
        base = tomllib.loads(row[0]).get("sweep", {}).get("base")
    except tomllib.TOMLDecodeError:
        return None
    return base if isinstance(base, str) else None


def _read_json(path: Path) -> dict | None:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def read_ensemble(sweep_dir: str | Path) -> Ensemble:
    """Read ``sweep_dir/index.sqlite`` and the finished runs' metrics.json, grouped by Table 2 model.

    FileNotFoundError if the directory holds no index.sqlite; InputFileError if the index lists no run,
    or none of its runs is a Table 2 model.
    """
    directory = Path(sweep_dir)
    if not (directory / "index.sqlite").is_file():
        raise FileNotFoundError(f"{directory / 'index.sqlite'} not found: {str(directory)!r} is not a sweep directory "
                                "(run `pydem-edu sweep docs/results/table2_ensemble.toml --out DIR` first)")
    index = SweepIndex(directory)
    try:
        rows = index.rows()
        counts = index.counts()
        base = _default_base(index)
    finally:
        index.close()
    if not rows:
        raise InputFileError(f"{directory / 'index.sqlite'} lists no run")
    models = {name: ModelRuns(row) for name, row in TABLE2.items()}
    not_counted: list[str] = []
    differences: dict[str, set] = {}
    machines: set[str] = set()
    assigned = 0
    defaults: dict[str, dict] = {}
    for row in rows:
        params = row["params"]
        run_dir = directory / row["directory"]
        metrics = _read_json(run_dir / "metrics.json") if row["status"] == "done" else None
        record = metrics if metrics is not None else _read_json(run_dir / "failure.json") if row["status"] == "failed" \
            else None
        scenario = record.get("scenario") if record and isinstance(record.get("scenario"), dict) else None
        name = scenario.get("name") if scenario else params.get("base", base)
        where = f"run {row['key']} {params}"
        if name not in TABLE2:
            if row["status"] == "done":
                not_counted.append(f"{where}: {name!r} is not a Table 2 model")
            continue
        model = models[name]
        why = _is_model(model.model, scenario if scenario else params)
        if why:
            if row["status"] == "done":
                not_counted.append(f"{where}: {why}")
            continue
        assigned += 1
        seed = scenario.get("seed") if scenario else params.get("seed")
        if row["status"] == "pending":
            model.pending += 1
        elif row["status"] == "running":
            model.running += 1
        elif row["status"] == "failed":
            model.failed.append({"key": row["key"], "seed": seed, "error": row["error"] or ""})
        elif row["status"] == "done":
            ours = metrics.get("ours") if metrics else row["metrics"]
            if not isinstance(ours, dict):
                not_counted.append(f"{where}: done, but neither its metrics.json nor the index has its measurements")
                continue
            wall = row["wall_s"]
            if wall is None or not math.isfinite(wall):
                wall = ((metrics or {}).get("wall_time_s") or {}).get("total")
            model.done.append({"key": row["key"], "seed": seed, "ours": ours, "wall_s": wall, "scenario": scenario})
            if scenario:
                if name not in defaults:
                    from pydem_edu.scenarios.avalanche import AvalancheScenario

                    defaults[name] = asdict(AvalancheScenario.from_preset(name))
                for key, value in scenario.items():
                    if key not in ("name", "seed") and key in defaults[name] and value != defaults[name][key]:
                        differences.setdefault(key, set()).add(json.dumps(value))
            machine = (metrics or {}).get("machine") or {}
            if machine.get("platform"):
                machines.add(f"{machine['platform']} ({machine.get('processor') or '?'}, {machine.get('cpu_count')} cores)")
    if not assigned:
        raise InputFileError(f"{directory / 'index.sqlite'}: none of its {len(rows)} runs is a Table 2 model "
                         f"(model1 ... model15, model8b with the table's parameters)")
    return Ensemble(directory, models, counts, not_counted,
                    {k: sorted(json.loads(v) for v in values) for k, values in sorted(differences.items())},
                    sorted(machines))


# ---------------------------------------------------------------------------------------------- statements
@dataclass
class Statement:
    """One statement of the paper's section 3.5, judged on the ensemble means: ``verdict`` holds / does not hold / not decided."""

    key: str
    text: str
    verdict: str
    details: list[str]


def _combine(verdicts: Sequence[str]) -> str:
    """All parts hold: holds; any part does not: does not hold; otherwise not decided."""
    if any(v == DOES_NOT_HOLD for v in verdicts):
        return DOES_NOT_HOLD
    if verdicts and all(v == HOLDS for v in verdicts):
        return HOLDS
    return NOT_DECIDED


def _judge(difference: float, se: float) -> str:
    """``difference`` should be > 0: holds beyond RESOLVED_SE standard errors, does not hold below -RESOLVED_SE."""
    if difference > RESOLVED_SE * se:
        return HOLDS
    if difference < -RESOLVED_SE * se:
        return DOES_NOT_HOLD
    return NOT_DECIDED


def _fmt(value: float | None, digits: int = 3) -> str:
    """``digits`` significant figures, but whole numbers from 10**digits up (1196, not 1.2e+03)."""
    if value is None:
        return "n/a"
    return f"{value:.0f}" if abs(value) >= 10 ** digits else f"{value:.{digits}g}"


def _with_se(s: Spread, digits: int = 4) -> str:
    if s.n == 0:
        return "missing"
    return _fmt(s.mean, digits) + (f" ± {_fmt(s.se, 2)}" if s.se is not None else " (one run)")


def _less(ensemble: Ensemble, quantity: str, small: str, large: str) -> tuple[str, str]:
    """Judge mean(quantity of ``small``) < mean(quantity of ``large``); returns (verdict, a line with the numbers)."""
    a, b = ensemble.spread(small, quantity), ensemble.spread(large, quantity)
    unit = UNITS[quantity]
    text = f"{quantity}{_label(small)} = {_with_se(a)} < {quantity}{_label(large)} = {_with_se(b)}"
    missing = [_label(n) for n, s in ((small, a), (large, b)) if s.n == 0]
    if missing:
        return NOT_DECIDED, f"{text}: not decided, model {' and '.join(missing)} missing"
    difference = b.mean - a.mean
    if a.se is None or b.se is None:
        single = [_label(n) for n, s in ((small, a), (large, b)) if s.se is None]
        return NOT_DECIDED, (f"{text}: difference {_fmt(difference)} {unit}; not decided, model "
                             f"{' and '.join(single)} has one run (no spread)")
    se = math.hypot(a.se, b.se)
    verdict = _judge(difference, se)
    return verdict, f"{text}: difference {_fmt(difference)} ± {_fmt(se, 2)} {unit}: {verdict}"


def _slope(points: Sequence[tuple[float, float]]) -> tuple[float, float] | None:
    """Least-squares slope of y on x and its standard error, or None (fewer than 3 points or 2 distinct x)."""
    n = len(points)
    if n < 3 or len({x for x, _ in points}) < 2:
        return None
    mx = sum(x for x, _ in points) / n
    my = sum(y for _, y in points) / n
    sxx = sum((x - mx) ** 2 for x, _ in points)
    slope = sum((x - mx) * (y - my) for x, y in points) / sxx
    residual = sum((y - my - slope * (x - mx)) ** 2 for x, y in points)
    return slope, math.sqrt(residual / (n - 2) / sxx)


def _trend(ensemble: Ensemble, quantity: str) -> tuple[str, str]:
    """Judge "quantity rises with phi_m = delta" over the runs of models 3-9: the least-squares slope against 2 SE."""
    unit = UNITS[quantity]
    points = [(TABLE2[name].phi_m, value) for name in FRICTION_MODELS for value in ensemble.models[name].values(quantity)]
    paper = _slope([(TABLE2[name].phi_m, TABLE2[name].paper[quantity]) for name in FRICTION_MODELS]) or (math.nan, math.nan)
    means = ", ".join(f"{TABLE2[name].phi_m:g}°: {_with_se(ensemble.spread(name, quantity))}" for name in FRICTION_MODELS)
    present = sorted({x for x, _ in points})
    paper_text = f"paper {paper[0]:.3g} ± {paper[1]:.2g} {unit}/deg on its 8 runs"
    fit = _slope(points)
    if fit is None:
        return NOT_DECIDED, (f"{quantity} against phi_m = delta ({means}): not decided, finished runs at "
                             f"{len(present)} angle(s) only ({paper_text})")
    verdict = _judge(fit[0], fit[1])
    return verdict, (f"{quantity} against phi_m = delta ({means}): least-squares slope over the {len(points)} runs "
                     f"at {len(present)} angles {fit[0]:.3g} ± {fit[1]:.2g} {unit}/deg ({paper_text}): "
                     f"{'rises' if verdict == HOLDS else 'falls' if verdict == DOES_NOT_HOLD else 'no trend resolved'}")


def _ratio(a: Spread, b: Spread) -> tuple[float, float | None] | None:
    """a / b and its standard error (first order: relative errors in quadrature), or None if one is missing."""
    if a.n == 0 or b.n == 0 or not b.mean:
        return None
    r = a.mean / b.mean
    if a.se is None or b.se is None or not a.mean:
        return r, None
    return r, abs(r) * math.hypot(a.se / a.mean, b.se / b.mean)


def _effect(label: str, value: tuple[float, float | None] | None, paper: float, unit: str = "") -> str:
    if value is None:
        return f"{label}: missing (paper {paper:.3g}{unit})"
    mean, se = value
    if se is None:
        return f"{label} = {mean:.3g}{unit} (one run, no spread; paper {paper:.3g}{unit})"
    agrees = "within" if abs(mean - paper) <= RESOLVED_SE * se else "outside"
    return f"{label} = {mean:.3g} ± {se:.2g}{unit} (paper {paper:.3g}{unit}: {agrees} 2 standard errors)"


def ensemble_statements(ensemble: Ensemble) -> list[Statement]:
    """Section 3.5's statements (a)-(d), each judged on the means and their standard errors.

    A difference of means is resolved when it exceeds RESOLVED_SE (2) standard errors of the
    difference, sqrt(se1^2 + se2^2) with se = sd / sqrt(n); a trend (a) when the least-squares slope
    over the runs exceeds 2 of its standard errors.  Within that: not decided; likewise with a
    model missing or with one run only (no spread).
    """
    statements = []
    parts = [_trend(ensemble, "L"), _trend(ensemble, "G")]
    statements.append(Statement("a", "In the paper, L rises with phi_m = delta from model 3 (25°) onward but G rises too "
                                "(models 3-9 and 8b, Figure 7)", _combine([v for v, _ in parts]), [t for _, t in parts]))
    parts = [_less(ensemble, "L", "model3", "model2"), _less(ensemble, "L", "model2", "model1"),
             _less(ensemble, "G", "model1", "model2"), _less(ensemble, "G", "model2", "model3")]
    statements.append(Statement("b", "Shape (§3.2): runout A > B > C. Elongated particles (C, model 3) stop shorter than "
                                "discs (A, model 1) and clumps (B, model 2): L3 < L2 < L1 and G1 < G2 < G3",
                                _combine([v for v, _ in parts]), [t for _, t in parts]))
    raised = FRICTION_MODELS[1:]
    absent = [name for name in raised if not ensemble.models[name].done]
    parts = [_less(ensemble, "L", "model14", name) for name in raised if name not in absent]
    if absent:  # one line for the models not there
        parts.append((NOT_DECIDED, f"L14 = {_with_se(ensemble.spread('model14', 'L'))} against models "
                      f"{', '.join(_label(n) for n in absent)}: not decided, missing"))
    statements.append(Statement("c", "CRs = 0.2 shortens the flow more than raising delta does: L14 below every L of "
                                "models 4-9 (delta = 26-35°)", _combine([v for v, _ in parts]), [t for _, t in parts]))
    parts = [_less(ensemble, "L", "model15", "model13"), _less(ensemble, "L", "model13", "model14")]
    g13, g14 = ensemble.spread("model13", "G"), ensemble.spread("model14", "G")
    dg = None if g13.n == 0 or g14.n == 0 else (
        g14.mean - g13.mean, None if g13.se is None or g14.se is None else math.hypot(g13.se, g14.se))
    paper = {name: TABLE2[name].paper for name in ("model3", "model13", "model14", "model15")}
    effects = [
        _effect("G14 − G13", dg, paper["model14"]["G"] - paper["model13"]["G"], "°"),
        _effect("V_m14 / V_m3", _ratio(ensemble.spread("model14", "V_m"), ensemble.spread("model3", "V_m")),
                paper["model14"]["V_m"] / paper["model3"]["V_m"]),
        _effect("L15 / L14", _ratio(ensemble.spread("model15", "L"), ensemble.spread("model14", "L")),
                paper["model15"]["L"] / paper["model14"]["L"]),
    ]
    statements.append(Statement("d", "CRd matters only when CRs < 1: L15 < L13 < L14", _combine([v for v, _ in parts]),
                                [t for _, t in parts] + ["effect sizes: " + "; ".join(effects)]))
    return statements


# ---------------------------------------------------------------------------------------------- outputs
def _csv_value(value: float | int | None) -> str:
    return "" if value is None else repr(value) if isinstance(value, float) else str(value)


def _write_csv(path: Path, ensemble: Ensemble) -> None:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["model", "quantity", "paper", "mean", "sd", "n"])
    for name, runs in ensemble.models.items():
        paper = paper_values(name)
        for quantity in (*TABLE2_QUANTITIES, "wall_s"):
            s = runs.spread(quantity)
            writer.writerow([_label(name), quantity, _csv_value(paper.get(quantity)), _csv_value(s.mean),
                             _csv_value(s.sd), s.n])
    _atomic_write(path, buffer.getvalue())


def _cell(s: Spread, paper: float | None, runs: int) -> str:
    if s.n == 0:
        text = "n/a"
    else:
        text = _fmt(s.mean) + (f" ± {_fmt(s.sd, 2)}" if s.sd is not None else "")
        if s.n != runs:
            text += f" [n = {s.n}]"
    return text + ("" if paper is None else f" ({_fmt(paper)})")


def _seed_list(seeds: Iterable[object]) -> str:
    """The seeds in order (numbers first, then anything else, e.g. None for a run whose seed is unknown)."""
    return ", ".join(str(s) for s in sorted(seeds, key=lambda s: (0, s, "") if isinstance(s, int) else (1, 0, str(s))))


def _close_to_paper(ensemble: Ensemble) -> list[str]:
    checks = {"L within 10 %": lambda m, p: abs(m - p) <= 0.10 * abs(p),
              "G within 10 %": lambda m, p: abs(m - p) <= 0.10 * abs(p),
              "F within 2°": lambda m, p: abs(m - p) <= 2.0}
    present = [name for name, runs in ensemble.models.items() if runs.done]
    passing: dict[str, list[str]] = {}
    for criterion, check in checks.items():
        quantity = criterion[0]
        passing[criterion] = [name for name in present if ensemble.spread(name, quantity).mean is not None
                              and check(ensemble.spread(name, quantity).mean, TABLE2[name].paper[quantity])]
    lines = ["## Mean against the paper", ""]
    for criterion, names in passing.items():
        lines.append(f"* {criterion}: {len(names)} of {len(present)} models"
                     + (f" ({', '.join(_label(n) for n in names)})" if names else ""))
    every = [name for name in present if all(name in names for names in passing.values())]
    lines.append(f"* all three: {len(every)} of {len(present)}" + (f" ({', '.join(_label(n) for n in every)})" if every else ""))
    return lines


def _markdown(ensemble: Ensemble, sweep_dir: Path, out: Path) -> str:
    counts = ensemble.counts
    shown = ("L", "F", "G", "sigma", "Lf", "Tf", "V_m", "zeta", "N_d", "N_c")
    quick = ensemble.differences.get("particle_scale", [1.0]) != [1.0]
    lines = [
        "# Table 2 as an ensemble: Banton et al. (2009) beside the mean of pydem-edu's runs",
        "",
        f"Generated by `pydem-edu table2-ensemble {sweep_dir} --out {out}` on {datetime.now().astimezone():%Y-%m-%d %H:%M %Z}, "
        f"on {platform.node() or 'this machine'} ({platform.platform()}, {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores), from the sweep directory `{sweep_dir}` (made by `pydem-edu sweep`, e.g. of "
        "`docs/results/table2_ensemble.toml`): "
        + ", ".join(f"{counts.get(s, 0)} {s}" for s in ("done", "failed", "pending", "running")) + " runs.",
        "",
        "Each cell: mean ± sample standard deviation (ddof = 1) over the model's finished runs (its packing seeds), then "
        "the paper's value in parentheses; no ± with one run; [n = k] when only k runs have the quantity. "
        "Units: m, deg, m/s; wall: one run's wall time on one core.",
        "",
    ]
    if ensemble.machines:
        lines += ["Runs made on: " + "; ".join(ensemble.machines) + ".", ""]
    if ensemble.differences:
        lines += ["The runs differ from the presets' paper-scale defaults (`pydem-edu scenario modelN`) in: "
                  + "; ".join(f"{k} = {', '.join(str(v) for v in values)}" for k, values in ensemble.differences.items())
                  + (" (**the quick version**: numbers are coarse)" if quick else "") + ".", ""]
    lines += ["| model | type | phi_m | delta | CRd | CRs | seeds | " + " | ".join(shown) + " | wall [s] |",
              "|" + "---|" * (len(shown) + 8)]
    for name, runs in ensemble.models.items():
        row = runs.model
        paper = paper_values(name)
        n = len(runs.done)
        if n:
            cells = [_cell(runs.spread(q), paper[q], n) for q in shown]
            wall = runs.spread("wall_s")
            wall_text = "n/a" if wall.mean is None else f"{wall.mean:.0f}" + (f" ± {wall.sd:.0f}" if wall.sd is not None else "")
        else:
            cells = ["missing"] * len(shown)
            wall_text = "-"
        lines.append(f"| {_label(name)} | {row.particle_type} | {row.phi_m:g} | {row.delta:g} | {row.CRd:g} | {row.CRs:g} | "
                     f"{n} | " + " | ".join(cells) + f" | {wall_text} |")
    seed_sets = {name: _seed_list(r["seed"] for r in runs.done) for name, runs in ensemble.models.items() if runs.done}
    lines.append("")
    if len(set(seed_sets.values())) == 1:
        lines.append(f"Seeds of every model present: {next(iter(seed_sets.values()))}.")
    elif seed_sets:
        lines.append("Seeds: " + "; ".join(f"model {_label(name)}: {seeds}" for name, seeds in seed_sets.items()) + ".")
    missing = ensemble.missing()
    lines += ["", "## Missing models", ""]
    if missing:
        for name in missing:
            runs = ensemble.models[name]
            state = [f"{k} {what}" for k, what in ((runs.pending, "pending"), (runs.running, "running"),
                                                 (len(runs.failed), "failed")) if k]
            lines.append(f"* model {_label(name)}: no finished run ({', '.join(state) if state else 'not in the sweep'})")
    else:
        lines.append("None: every model has at least one finished run.")
    unfinished = [(name, runs) for name, runs in ensemble.models.items() if runs.done and (runs.pending or runs.running)]
    if unfinished:
        lines += ["", "Runs still to come for: " + "; ".join(
            f"model {_label(name)} ({runs.pending + runs.running})" for name, runs in unfinished) + "."]
    failed = [(name, run) for name, runs in ensemble.models.items() for run in runs.failed]
    if failed:
        lines += ["", "## Failed runs (not counted)", ""]
        lines += [f"* model {_label(name)}, seed {run['seed']} (run {run['key']}): "
                  + (" ".join(run["error"].split())[:300] or "no error text") for name, run in failed]
    if ensemble.not_counted:
        lines += ["", "## Finished runs not counted", ""] + [f"* {text}" for text in ensemble.not_counted]
    lines += ["", *_close_to_paper(ensemble)]
    lines += ["", "## Section 3.5 statements on the means", "",
              "Each mean is given ± its **standard error** (sd / √n over the model's runs). A difference of two means "
              f"is resolved when it exceeds {RESOLVED_SE:g} standard errors of the difference (√(se₁² + se₂²)); a trend "
              f"when the least-squares slope over the runs exceeds {RESOLVED_SE:g} of its standard errors. Otherwise, and "
              "with a model missing or with a single run, the statement is **not decided**.", ""]
    for statement in ensemble_statements(ensemble):
        lines.append(f"**({statement.key}) {statement.text}: {statement.verdict}.**")
        lines.append("")
        lines += [f"* {detail}" for detail in statement.details]
        lines.append("")
    return "\n".join(lines)


def _figure(ensemble: Ensemble, path: Path) -> None:
    from pydem_edu.plot.section3 import friction_sweep_figure

    rows = []
    for name in FRICTION_MODELS:
        runs = ensemble.models[name]
        stats = {q: runs.spread(q) for q in TABLE2_QUANTITIES}
        rows.append({"friction_deg": runs.model.phi_m, "paper": runs.model.paper,
                     "ours": {q: s.mean for q, s in stats.items()}, "ours_sd": {q: s.sd for q, s in stats.items()}})
    seeds = sorted({len(ensemble.models[name].done) for name in FRICTION_MODELS} - {0})
    n = "no" if not seeds else str(seeds[0]) if len(seeds) == 1 else f"{seeds[0]}-{seeds[-1]}"
    figure = friction_sweep_figure(rows, title="Figure 7 as an ensemble: C-type particles, phi_m = delta, CRd = CRs = 1",
                                   ours_label=f"pydem-edu: mean ± sd of {n} runs")
    save_figure(figure, path, dpi=110)


def write_ensemble_files(ensemble: Ensemble, out: str | Path) -> list[Path]:
    """Write the three files of :func:`write_table2_ensemble` for an ensemble already read; returns their paths."""
    out = make_directory(out)
    paths = [out / "table2_ensemble.csv", out / "table2_ensemble.md", out / "figure7_ensemble.png"]
    _write_csv(paths[0], ensemble)
    _atomic_write(paths[1], _markdown(ensemble, ensemble.directory, out))
    _figure(ensemble, paths[2])
    return paths


def write_table2_ensemble(sweep_dir: str | Path, out: str | Path) -> list[Path]:
    """Write table2_ensemble.csv, table2_ensemble.md and figure7_ensemble.png into ``out``; returns their paths.

    ``sweep_dir``: a directory written by ``pydem-edu sweep`` (index.sqlite and runs/KEY/metrics.json).
    Means and sample standard deviations (ddof = 1) are over the finished runs of each model, in
    SI units and degrees (module docstring).  FileNotFoundError if ``sweep_dir`` holds no index.sqlite.
    """
    return write_ensemble_files(read_ensemble(sweep_dir), out)
