"""Table 2 side by side: run any of the 16 models (in parallel processes) and tabulate ours beside the paper.

``run_table2(out, models)`` writes into ``out``:

* ``table2.csv`` -- long form, header ``model,quantity,paper,ours,difference`` (model ``1`` ...
  ``15``, ``8b``; quantities ``L F G sigma Lf Tf t_s zeta N_d V_m N_c`` in SI units and degrees,
  plus a ``wall_s`` row per model: the run's wall time);
* ``table2.md`` -- the same as a table a person reads, with how it was made;
* ``figure7.png`` -- flow and deposit parameters against phi_m = delta (models 3-9), when present.

Each model's own outputs go to ``runs_dir/modelN`` (``pydem-edu run`` outputs, without VTK, and
without the animation unless asked for).  The REDF packings are made once per particle type and shared (the paper: the means
of filling the box has little influence).
"""

from __future__ import annotations

import json
import os
import platform
import time as wallclock
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict
from pathlib import Path

from pydem_edu.io.files import _atomic_write, make_directory, prepare_output_directory, write_csv
from pydem_edu.plot.snapshots import save_figure
from pydem_edu.runs.avalanche import TABLE2_QUANTITIES, run_avalanche
from pydem_edu.scenarios.avalanche import AvalancheScenario, pack
from pydem_edu.scenarios.banton2009 import TABLE2, preset
from pydem_edu.validation import require_count


def _one(name: str, quick: bool, runs_dir: str, cache_dir: str, animation: bool = False) -> dict:
    scenario = AvalancheScenario.from_preset(name, quick=quick)
    out = Path(runs_dir) / name
    out.mkdir(parents=True, exist_ok=True)
    started = wallclock.perf_counter()
    try:
        metrics = run_avalanche(scenario, out, cache_dir=cache_dir, progress=False, vtk=False, animation=animation)
        return {"name": name, "metrics": metrics, "wall_s": wallclock.perf_counter() - started, "error": None}
    except Exception as error:  # recorded in the table, the other models go on
        return {"name": name, "metrics": None, "wall_s": wallclock.perf_counter() - started,
                "error": f"{type(error).__name__}: {error}"}


def _finished(name: str, quick: bool, runs_dir: Path) -> dict | None:
    """The result of an earlier run of the same scenario in ``runs_dir``, if it finished."""
    path = runs_dir / name / "metrics.json"
    if not path.exists():
        return None
    metrics = json.loads(path.read_text())
    if metrics.get("scenario") != json.loads(json.dumps(asdict(AvalancheScenario.from_preset(name, quick=quick)))):
        return None
    return {"name": name, "metrics": metrics, "wall_s": metrics["wall_time_s"]["total"], "error": None, "reused": True}


def run_table2(out: Path, models: list[str] | None = None, quick: bool = False, workers: int | None = None,
               overwrite: bool = False, runs_dir: Path | None = None, cache_dir: str | Path | None = None,
               reuse: bool = False, animation: bool = False) -> list[dict]:
    """Run ``models`` (default all 16) and write table2.csv, table2.md and figure7.png into ``out``.

    ``animation``: each model's run also writes its animation (off by default: it costs time).

    ``reuse``: take the models already finished in ``runs_dir`` with the same scenario as they
    are (their metrics.json), and run only the others.
    """
    names = list(TABLE2) if models is None else [preset(m if str(m).startswith("model") else f"model{m}").name
                                                  for m in models]
    if workers is not None:
        require_count("workers", workers)
    out = make_directory(out)
    runs_dir = Path(runs_dir or out / "runs")
    reused = [r for r in (_finished(n, quick, runs_dir) for n in names) if r is not None] if reuse else []
    if not reuse:
        runs_dir = prepare_output_directory(runs_dir, overwrite, "runs directory")
    make_directory(runs_dir, "runs directory")
    for result in reused:
        print(f"table2: {result['name']} reused from {runs_dir / result['name']}", flush=True)
    done = {r["name"] for r in reused}
    to_run = [n for n in names if n not in done]
    cache_dir = Path(cache_dir) if cache_dir else runs_dir / "packings"
    workers = max(1, min(workers or os.cpu_count() or 1, max(len(to_run), 1)))
    started = wallclock.perf_counter()
    # one packing per particle type, made before the models that share it
    for kind in sorted({TABLE2[n].particle_type for n in to_run}):
        first = next(n for n in to_run if TABLE2[n].particle_type == kind)
        pack(AvalancheScenario.from_preset(first, quick=quick), cache_dir=cache_dir)
    results = list(reused)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(_one, n, quick, str(runs_dir), str(cache_dir), animation) for n in to_run]
        for future in as_completed(futures):
            result = future.result()
            results.append(result)
            status = result["error"] or result["metrics"]["stop_reason"]
            print(f"table2: {result['name']} done in {result['wall_s']:.0f} s ({status})", flush=True)
    results.sort(key=lambda r: names.index(r["name"]))
    _write_tables(out, results, quick, workers, wallclock.perf_counter() - started)
    return results


def _label(name: str) -> str:
    return name.removeprefix("model")


def _write_tables(out: Path, results: list[dict], quick: bool, workers: int, total_wall: float) -> None:
    columns: dict[str, list] = {"model": [], "quantity": [], "paper": [], "ours": [], "difference": []}
    for result in results:
        paper = dict(TABLE2[result["name"]].paper)
        paper["N_c"] = {"A": 2762, "B": 1361, "C": 1735}[TABLE2[result["name"]].particle_type]
        ours = result["metrics"]["ours"] if result["metrics"] else {}
        for quantity in (*TABLE2_QUANTITIES, "wall_s"):
            p = paper.get(quantity)
            o = result["wall_s"] if quantity == "wall_s" else ours.get(quantity)
            columns["model"].append(_label(result["name"]))
            columns["quantity"].append(quantity)
            columns["paper"].append("" if p is None else p)
            columns["ours"].append("" if o is None else o)
            columns["difference"].append("" if p is None or o is None else o - p)
    write_csv(out / "table2.csv", columns)

    shown = ("L", "F", "G", "sigma", "Lf", "Tf", "V_m", "zeta", "N_d", "N_c")
    lines = [
        "# Table 2: Banton et al. (2009) beside pydem-edu",
        "",
        f"Generated by `pydem-edu table2{' --quick' if quick else ''}` on {platform.node() or 'this machine'} "
        f"({platform.processor() or platform.machine()}, {os.cpu_count()} cores, {workers} worker processes), "
        f"{total_wall / 60:.1f} min in all"
        + (f" (models {', '.join(_label(r['name']) for r in results if r.get('reused'))} reused from earlier runs)"
           if any(r.get("reused") for r in results) else "")
        + ".  Each cell: ours / paper.  Units: m, deg, m/s; wall: the model's own run, on one core.",
        "",
    ]
    if quick:
        lines += ["**Quick version**: particles 3 times the paper's size (about 9 times fewer) at 24 % porosity in the "
                  "paper's geometry, so numbers are coarse; the full version is `pydem-edu table2` without `--quick`.", ""]
    lines += ["| model | type | phi_m | delta | CRd | CRs | " + " | ".join(shown) + " | rest | wall [s] |",
              "|" + "---|" * (len(shown) + 8)]
    for result in results:
        row = TABLE2[result["name"]]
        paper = dict(row.paper)
        paper["N_c"] = {"A": 2762, "B": 1361, "C": 1735}[row.particle_type]
        metrics = result["metrics"]
        cells = []
        for key in shown:
            o = metrics["ours"].get(key) if metrics else None
            cells.append(("n/a" if o is None else f"{o:.3g}") + f" / {paper[key]:.3g}")
        rest = "error" if metrics is None else ("yes" if metrics["at_rest"] else "no")
        lines.append(f"| {_label(row.name)} | {row.particle_type} | {row.phi_m:g} | {row.delta:g} | {row.CRd:g} | "
                     f"{row.CRs:g} | " + " | ".join(cells) + f" | {rest} | {result['wall_s']:.0f} |")
    errors = [r for r in results if r["error"]]
    if errors:
        lines += ["", "## Errors", ""] + [f"- model {_label(r['name'])}: {r['error']}" for r in errors]
    _atomic_write(out / "table2.md", "\n".join(lines) + "\n")

    friction_rows = []
    for result in results:
        row = TABLE2[result["name"]]
        if row.particle_type == "C" and row.phi_m == row.delta and row.CRd == row.CRs == 1.0 and result["metrics"]:
            friction_rows.append({"friction_deg": row.phi_m, "paper": row.paper, "ours": result["metrics"]["ours"]})
    if len(friction_rows) >= 2:
        from pydem_edu.plot.section3 import friction_sweep_figure

        figure = friction_sweep_figure(friction_rows, title="Figure 7: C-type particles, phi_m = delta, CRd = CRs = 1")
        save_figure(figure, out / "figure7.png", dpi=110)
