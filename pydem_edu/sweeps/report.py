"""A sweep's results as a table (Markdown and CSV) and plots of any metric against any swept parameter.

``sweep_report(directory)`` (``pydem-edu sweep-report DIR``) reads ``DIR/index.sqlite`` and writes
``report.csv`` (one row per run: position, key, status, the swept parameters, the metrics, wall
time, error), ``report.md`` (the same for a reader, with the counts by status) and
``report.png``: each metric against ``x`` (default: the first swept parameter), one line per
combination of the other swept parameters.  For a friction sweep with phi_m = delta zipped
(models 3-9), this is the paper's Figure 7.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

from pydem_edu.errors import InputFileError, UnknownNameError
from pydem_edu.io.files import _atomic_write
from pydem_edu.plot.snapshots import save_figure
from pydem_edu.sweeps.index import SweepIndex

#: metrics plotted when none are named: section 3's Figure 7 panels, or section 4's chute numbers
DEFAULT_METRICS = {"avalanche": ("L", "F", "G", "sigma", "V_m", "zeta"),
                   "chute": ("runout_m", "deposit_length_m", "t_flat_s", "t_rest_s")}


def _number(value: object) -> float:
    return float(value) if isinstance(value, int | float) and not isinstance(value, bool) else math.nan


def sweep_report(directory: str | Path, x: str | None = None, metrics: Sequence[str] | None = None) -> list[Path]:
    """Write report.csv, report.md and report.png into ``directory``; returns their paths."""
    directory = Path(directory)
    if not (directory / "index.sqlite").exists():
        raise FileNotFoundError(f"{directory} holds no sweep index (index.sqlite): run `pydem-edu sweep` first")
    index = SweepIndex(directory)
    try:
        rows = index.rows()
        counts = index.counts()
    finally:
        index.close()
    if not rows:
        raise InputFileError(f"{directory}/index.sqlite lists no run")
    swept = list(dict.fromkeys(name for row in rows for name in row["params"]))
    metric_names = list(dict.fromkeys(k for row in rows if row["metrics"] for k in row["metrics"]))
    if x is None:
        x = swept[0]
    if x not in swept:
        raise UnknownNameError(f"x = {x!r} is not a swept parameter; swept: {', '.join(swept)}")
    kind = "chute" if "runout_m" in metric_names else "avalanche"
    chosen = list(metrics) if metrics else [m for m in DEFAULT_METRICS[kind] if m in metric_names]
    unknown = [m for m in chosen if m not in metric_names]
    if unknown and metric_names:
        raise UnknownNameError(f"unknown metric(s) {unknown}; the runs have: {', '.join(metric_names)}")

    header = ["position", "key", "status", *swept, *metric_names, "wall_s", "error"]
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(header)
    for row in rows:
        m = row["metrics"] or {}
        writer.writerow([row["position"], row["key"], row["status"], *[row["params"].get(p, "") for p in swept],
                         *[m.get(k, "") for k in metric_names], row["wall_s"] if row["wall_s"] is not None else "",
                         row["error"] or ""])
    _atomic_write(directory / "report.csv", buffer.getvalue())

    lines = [f"# Sweep report: {directory.name}", "",
             "Runs: " + ", ".join(f"{counts[s]} {s}" for s in ("done", "failed", "running", "pending")), "",
             "| # | status | " + " | ".join(swept) + " | " + " | ".join(chosen) + " | wall [s] |",
             "|---" * (3 + len(swept) + len(chosen)) + "|"]
    for row in rows:
        m = row["metrics"] or {}
        cells = [f"{_number(m.get(k)):.4g}" if math.isfinite(_number(m.get(k))) else "-" for k in chosen]
        wall = f"{row['wall_s']:.0f}" if row["wall_s"] is not None and not math.isnan(row["wall_s"]) else "-"
        lines.append(f"| {row['position']} | {row['status']} | " + " | ".join(str(row['params'].get(p, '')) for p in swept)
                     + " | " + " | ".join(cells) + f" | {wall} |")
    failed = [row for row in rows if row["status"] == "failed"]
    if failed:
        lines += ["", "## Failed runs", ""] + [f"* #{row['position']} {row['params']}: {row['error']}" for row in failed]
    lines.append("")
    _atomic_write(directory / "report.md", "\n".join(lines))

    figure = _figure(rows, x, [p for p in swept if p != x], chosen)
    save_figure(figure, directory / "report.png", dpi=110)
    return [directory / "report.csv", directory / "report.md", directory / "report.png"]


def _figure(rows: list[dict], x: str, others: list[str], metrics: list[str]):
    import matplotlib.pyplot as plt

    done = [row for row in rows if row["status"] == "done" and row["metrics"]]
    n = max(1, len(metrics))
    columns = min(3, n)
    figure, axes = plt.subplots((n + columns - 1) // columns, columns, figsize=(4.2 * columns, 3.2 * ((n + 2) // 3)),
                                layout="constrained", squeeze=False)
    groups: dict[tuple, list[dict]] = {}
    for row in done:
        groups.setdefault(tuple(row["params"].get(p) for p in others), []).append(row)
    for ax, metric in zip(axes.flat, metrics, strict=False):
        for group, members in sorted(groups.items(), key=lambda item: str(item[0])):
            members = sorted(members, key=lambda r: r["params"][x] if not isinstance(r["params"][x], str) else 0)
            xs = [r["params"][x] for r in members]
            ys = [_number(r["metrics"].get(metric)) for r in members]
            label = ", ".join(f"{p} = {v}" for p, v in zip(others, group, strict=True)) or None
            ax.plot(xs, ys, "o-", label=label)
        ax.set_xlabel(x)
        ax.set_ylabel(metric)
        if others and len(groups) > 1:
            ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(metrics):]:
        ax.set_visible(False)
    figure.suptitle(f"{len(done)} finished runs against {x}", fontsize=10)
    return figure
