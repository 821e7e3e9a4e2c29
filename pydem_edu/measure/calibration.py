"""Does one heap procedure calibrate both materials?  Fit on one material, predict the other.

The paper calibrates phi_m on a heap of each material (section 4.2).  Our heaps depend on choices
the paper does not state (docs/section4.md); the test of a procedure is whether one quantity
``x`` of it (say the pour damping chi), fitted so that one material's heap has its paper angle,
*predicts* the other material's angle at the same ``x``.  The method:

1. For each material, the mean repose angle over the packings at each grid value of ``x``, joined
   by straight lines (the mean curve).
2. **Fit**: the first ``x`` at which the fitted material's mean curve reaches its target angle
   (going up the grid); none if it starts above it or never reaches it.
3. **Prediction**: the other material's mean curve read at that ``x`` (no extrapolation beyond
   its grid).
4. **Spread**: the same, ``draws`` times, on means of packings resampled with replacement within
   each grid cell (a bootstrap over the packings); the 16-84 % range of the fitted ``x`` and of the
   prediction, and the share of the draws whose prediction lies within ``tolerance`` of the
   other material's target.

Angles in degrees; ``x`` in its own unit.  ``pydem-edu repose-fit`` runs this on the tables of
``pydem-edu sweep-report``.
"""

from __future__ import annotations

import csv
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pydem_edu.errors import InputError


@dataclass(frozen=True)
class MeanCurve:
    """One material's repose angles [deg] at the grid values ``x`` (ascending), one array of
    packings per value."""

    x: tuple[float, ...]
    angles: tuple[np.ndarray, ...]

    def means(self) -> np.ndarray:
        return np.array([a.mean() for a in self.angles])

    def resampled_means(self, rng: np.random.Generator) -> np.ndarray:
        return np.array([rng.choice(a, a.size).mean() for a in self.angles])


def first_crossing(x: Sequence[float], means: Sequence[float], target: float) -> float | None:
    """The first x (linear between grid values) where the mean curve reaches ``target`` from below;
    None if it starts above the target (no crossing) or never reaches it."""
    if means[0] >= target:
        return float(x[0]) if means[0] == target else None
    for k in range(len(x) - 1):
        low, high = means[k], means[k + 1]
        if low < target <= high:
            return float(x[k] + (x[k + 1] - x[k]) * (target - low) / (high - low))
    return None


def read_curve(x: Sequence[float], means: Sequence[float], at: float | None) -> float | None:
    """The mean curve at ``at`` (linear between grid values); None outside the grid."""
    if at is None or at < x[0] - 1e-12 or at > x[-1] + 1e-12:
        return None
    return float(np.interp(at, x, means))


@dataclass(frozen=True)
class FitAndPrediction:
    """The fit of ``x`` on one material and the prediction of the other's angle (module docstring).

    ``x_fit`` / ``predicted_deg``: from the mean curves (None: not reached, or outside the other's
    grid); ``*_range``: 16-84 % of the draws that have one; ``draws_fitted`` / ``draws_predicted``:
    how many of the ``draws`` have a fit, a prediction; ``share_in_target``: of the draws with a
    prediction, the share within ``tolerance`` of the target.
    """

    x_fit: float | None
    x_range: tuple[float, float] | None
    predicted_deg: float | None
    predicted_range: tuple[float, float] | None
    predict_target_deg: float
    tolerance_deg: float
    draws: int
    draws_fitted: int
    draws_predicted: int
    share_in_target: float | None

    @property
    def miss_deg(self) -> float | None:
        """Prediction minus target [deg]; None without a prediction."""
        return None if self.predicted_deg is None else self.predicted_deg - self.predict_target_deg

    @property
    def predicts(self) -> bool:
        """The prediction from the mean curves lies within the tolerance of the target."""
        return self.miss_deg is not None and abs(self.miss_deg) <= self.tolerance_deg


def fit_and_predict(fitted: MeanCurve, predicted: MeanCurve, fit_target_deg: float, predict_target_deg: float,
                    tolerance_deg: float = 1.5, draws: int = 4000, seed: int = 0) -> FitAndPrediction:
    """Fit ``x`` on ``fitted`` to ``fit_target_deg``, predict ``predicted`` there (module docstring)."""
    if draws < 1:
        raise InputError(f"draws = {draws!r} must be >= 1")
    rng = np.random.default_rng(seed)
    x_fit = first_crossing(fitted.x, fitted.means(), fit_target_deg)
    value = read_curve(predicted.x, predicted.means(), x_fit)
    fits, predictions = [], []
    for _ in range(draws):
        x = first_crossing(fitted.x, fitted.resampled_means(rng), fit_target_deg)
        if x is None:
            continue
        fits.append(x)
        p = read_curve(predicted.x, predicted.resampled_means(rng), x)
        if p is not None:
            predictions.append(p)
    share = None
    if predictions:
        share = float(np.mean(np.abs(np.asarray(predictions) - predict_target_deg) <= tolerance_deg))

    def spread(values: list[float]) -> tuple[float, float] | None:
        return tuple(float(v) for v in np.percentile(values, [16, 84])) if values else None  # type: ignore[return-value]

    return FitAndPrediction(x_fit, spread(fits), value, spread(predictions), predict_target_deg, tolerance_deg,
                            draws, len(fits), len(predictions), share)


def heap_curves(paths: Sequence[str | Path], x: str, where: Mapping[str, str] | None = None,
                defaults: Mapping[str, str] | None = None) -> dict[str, MeanCurve]:
    """The mean curves of each material (the report's ``base``: "heap-glass", ...) from the tables of
    ``pydem-edu sweep-report`` at ``paths``: the heaps done and at rest, grouped by column ``x``.

    ``where``: {column: value}, only the rows whose column has this value, in the tables that have
    the column (a table without it, whose sweep did not vary it, is taken whole).  A key
    ``"BASE:column"`` filters only that material's rows, and strictly: a table without the column
    counts as holding the empty value, the default (so ``{"heap-glass:CRd": "0.37",
    "heap-vestolen:CRd": ""}`` takes glass at CRd 0.37 and vestolen at its default CRd).  A
    (base, x, seed) met twice is an error (the same heap in two tables).  ``defaults``: {column:
    value} for the tables without the column (a sweep that fixed it in its ``[scenario]`` table,
    which the report does not list), applied before ``where``.
    """
    where = dict(where or {})
    defaults = dict(defaults or {})
    cells: dict[str, dict[float, dict[int, float]]] = defaultdict(lambda: defaultdict(dict))
    for path in paths:
        with open(path, newline="") as handle:
            for row in csv.DictReader(handle):
                row = {**defaults, **row}
                if not _kept(row, where):
                    continue
                if row.get("status") != "done" or row.get("at_rest") != "True" or not row.get("angle_deg"):
                    continue
                if x not in row or row[x] == "":
                    raise InputError(f"{path}: column x = {x!r} is missing or empty in a row of {row.get('base')}")
                value, seed = float(row[x]), int(row["seed"])
                if seed in cells[row["base"]][value]:
                    raise InputError(f"{path}: {row['base']} {x} = {value:g} seed {seed} is in the tables twice")
                cells[row["base"]][value][seed] = float(row["angle_deg"])
    return {base: MeanCurve(tuple(sorted(grid)), tuple(np.array([grid[v][s] for s in sorted(grid[v])])
                                                       for v in sorted(grid)))
            for base, grid in cells.items()}


def _kept(row: Mapping[str, str], where: Mapping[str, str]) -> bool:
    """The row passes every filter of :func:`heap_curves`'s ``where``."""
    for key, value in where.items():
        base, separator, column = key.rpartition(":")
        if separator:
            if row.get("base") == base and row.get(column, "") != value:
                return False
        elif key in row and row[key] != value:
            return False
    return True


def calibration_markdown(curves: Mapping[str, MeanCurve], x: str, targets: Mapping[str, float],
                         tolerance_deg: float = 1.5, draws: int = 4000, seed: int = 0) -> str:
    """The mean curves and, for each ordered pair of materials, the fit on the first and the
    prediction of the second, as Markdown (what ``pydem-edu repose-fit`` prints)."""
    grid = sorted({v for c in curves.values() for v in c.x})
    lines = [f"Mean repose angle ± sd over the packings (n) at each {x}:", "",
             "| material | " + " | ".join(f"{x} = {v:g}" for v in grid) + " |", "|---|" + "---|" * len(grid)]
    for base, curve in sorted(curves.items()):
        cells = {v: a for v, a in zip(curve.x, curve.angles, strict=True)}
        lines.append(f"| {base} | " + " | ".join(
            (f"{cells[v].mean():.1f} ± {cells[v].std(ddof=1):.1f} ({cells[v].size})" if cells[v].size > 1
             else f"{cells[v].mean():.1f} (1)") if v in cells else "-" for v in grid) + " |")
    lines += ["", f"Fit of {x} on one material, prediction of the other (16-84 % of {draws} resamplings of the "
              f"packings in brackets; target ± {tolerance_deg:g}°):", "",
              f"| fitted | {x} fitted | predicted | prediction, miss | draws within the target |", "|---|---|---|---|---|"]
    for fit_base in sorted(curves):
        for predict_base in sorted(curves):
            if fit_base == predict_base or fit_base not in targets or predict_base not in targets:
                continue
            r = fit_and_predict(curves[fit_base], curves[predict_base], targets[fit_base], targets[predict_base],
                                tolerance_deg=tolerance_deg, draws=draws, seed=seed)
            head = f"| {fit_base} ({targets[fit_base]:g}°) | "
            if r.x_fit is None:
                lines.append(head + f"not reached ({r.draws_fitted} of {draws} draws reach it) | {predict_base} | - | - |")
                continue
            fitted = f"{r.x_fit:.3f} [{r.x_range[0]:.3f}, {r.x_range[1]:.3f}]"
            if r.predicted_deg is None:
                lines.append(head + f"{fitted} | {predict_base} | outside its grid | - |")
                continue
            lines.append(head + f"{fitted} | {predict_base} ({targets[predict_base]:g} ± {tolerance_deg:g}°) | "
                         f"{r.predicted_deg:.1f}° [{r.predicted_range[0]:.1f}, {r.predicted_range[1]:.1f}], "
                         f"{r.miss_deg:+.1f}° | {100.0 * r.share_in_target:.0f} % |")
    return "\n".join(lines) + "\n"
