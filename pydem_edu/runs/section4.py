"""Section 4 side by side: the repose-angle calibration check and the chute experiments 87, 97, 117.

``run_section4(out)`` runs, in parallel processes where cores allow, the repose test of each
material over a few seeds and the three chute experiments, and writes into ``out``:

* ``section4.csv`` -- long form, header ``case,quantity,paper,ours``: cases ``repose_vestolen``,
  ``repose_glass`` (quantity ``angle_deg``), ``exp87``, ``exp97``, ``exp117`` (``runout_m``,
  ``deposit_length_m``, ``t_flat_s``, ``t_rest_s``); ``paper`` empty where the paper gives no number;
* ``section4.md`` -- the same for a reader, with the spread of the repose angles, the orderings
  the paper reports (117 runs furthest and is most symmetric, 97 shorter and asymmetric, with
  ejected particles) checked against our numbers, and how it was made;
* ``edges.png`` -- Figure 10 for the three experiments (front and rear against time);
  ``repose_vestolen.png``, ``repose_glass.png``.

Each chute run's own outputs go to ``runs_dir/expNN`` (``pydem-edu run`` outputs without VTK and
animation).
"""

from __future__ import annotations

import json
import os
import platform
import time as wallclock
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from pydem_edu.errors import InputError, InputFileError
from pydem_edu.io.files import _atomic_write, make_directory, prepare_output_directory
from pydem_edu.io.inputs import read_json
from pydem_edu.plot.snapshots import save_figure
from pydem_edu.runs.chute import SECTION4_QUANTITIES, run_chute
from pydem_edu.runs.repose import repose_study
from pydem_edu.scenarios.chute import EXPERIMENTS, ChuteScenario
from pydem_edu.scenarios.repose import PAPER_REPOSE, QUICK, ReposeScenario
from pydem_edu.validation import require_count

CASES = ("repose_vestolen", "repose_glass", "exp87", "exp97", "exp117")


def _repose(material: str, quick: bool, seeds: tuple[int, ...], out: str) -> dict:
    scenario = ReposeScenario(material=material, **(QUICK if quick else {}))
    started = wallclock.perf_counter()
    study, heaps = repose_study(scenario, seeds=seeds)
    from pydem_edu.plot.section4 import repose_figure

    figure = repose_figure(heaps[0].centres, heaps[0].radii, heaps[0].walls, study["runs"][0]["fit"],
                           title=f"{material}, phi_m = {scenario.friction_deg:g} deg, seed {seeds[0]}")
    save_figure(figure, Path(out) / f"repose_{material}.png", dpi=110)
    for run in study["runs"]:
        run.pop("fit")  # the surface points: section4.json keeps the angles
    return {"case": f"repose_{material}", "study": study, "wall_s": wallclock.perf_counter() - started}


def _chute(name: str, quick: bool, runs_dir: str, cache_dir: str) -> dict:
    scenario = ChuteScenario.from_preset(name, quick=quick)
    out = Path(runs_dir) / name
    out.mkdir(parents=True, exist_ok=True)
    started = wallclock.perf_counter()
    metrics = run_chute(scenario, out, cache_dir=cache_dir, progress=False, vtk=False, animation=False)
    series = _read_series(out / "timeseries.csv")
    return {"case": name, "metrics": metrics, "series": series, "wall_s": wallclock.perf_counter() - started}


def _read_series(path: Path) -> dict[str, list[float]]:
    with path.open() as handle:
        header = handle.readline().strip().split(",")
        rows = [line.strip().split(",") for line in handle if line.strip()]
    return {key: [float(r[k]) for r in rows] for k, key in enumerate(header)}


def run_section4(out: Path, quick: bool = False, workers: int | None = None, overwrite: bool = False,
                 seeds: tuple[int, ...] = (0, 1, 2), runs_dir: Path | None = None, rerender: bool = False) -> dict:
    """Run every case and write section4.csv, section4.md and the figures into ``out``; returns the results.

    ``rerender``: run nothing; rewrite the tables and figures of ``out`` from its ``section4.json``
    and the chute runs' time series (after a change to the tables' layout).
    """
    if rerender:
        out = Path(out)
        stored = read_json(out / "section4.json", "section 4 results file")
        if not isinstance(stored, dict) or not set(CASES) <= set(stored):
            raise InputFileError(f"section 4 results file {str(out / 'section4.json')!r} does not hold the cases "
                                 f"{', '.join(CASES)}: run `pydem-edu section4 --out {out}` (without --rerender)")
        runs_dir = Path(runs_dir) if runs_dir else out / "runs"
        results = {case: dict(value) for case, value in stored.items()}
        for name in ("exp87", "exp97", "exp117"):
            results[name]["series"] = _read_series(runs_dir / name / "timeseries.csv")
        meta = stored.get("_meta", {})
        _write_tables(out, results, meta.get("quick", quick), meta.get("workers", 1), meta.get("total_s", float("nan")),
                      tuple(meta.get("seeds", seeds)))
        return results
    if not seeds:
        raise InputError("seeds = () is empty: the repose tests need at least one packing seed")
    if workers is not None:
        require_count("workers", workers)
    out = prepare_output_directory(out, overwrite)
    runs_dir = make_directory(Path(runs_dir) if runs_dir else out / "runs", "runs directory")
    cache_dir = str(runs_dir / "packings")
    workers = max(1, min(workers or os.cpu_count() or 1, len(CASES)))
    started = wallclock.perf_counter()
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(_chute, name, quick, str(runs_dir), cache_dir) for name in ("exp117", "exp97", "exp87")]
        futures += [pool.submit(_repose, material, quick, seeds, str(out)) for material in ("vestolen", "glass")]
        results = {f.result()["case"]: f.result() for f in futures}
    total = wallclock.perf_counter() - started
    stored = {k: {kk: vv for kk, vv in v.items() if kk != "series"} for k, v in results.items()}
    stored["_meta"] = {"quick": quick, "workers": workers, "total_s": total, "seeds": list(seeds)}
    (out / "section4.json").write_text(json.dumps(stored, indent=1, default=str))
    _write_tables(out, results, quick, workers, total, seeds)
    return results


def _write_tables(out: Path, results: dict, quick: bool, workers: int, total: float, seeds: tuple[int, ...]) -> None:
    rows = _rows(results)
    _atomic_write(out / "section4.csv", "case,quantity,paper,ours\n" + "".join(
        f"{r['case']},{r['quantity']},{_cell(r['paper'])},{_cell(r['ours'])}\n" for r in rows))
    from pydem_edu.plot.section4 import edges_comparison

    edges_comparison({name: results[name] for name in ("exp87", "exp97", "exp117")}).savefig(out / "edges.png", dpi=110)
    _atomic_write(out / "section4.md", _markdown(results, rows, quick, workers, total, seeds))


def _cell(value: float | None) -> str:
    return "" if value is None else f"{value:.6g}"


def _rows(results: dict) -> list[dict]:
    rows = []
    for material in ("vestolen", "glass"):
        case = f"repose_{material}"
        rows.append({"case": case, "quantity": "angle_deg", "paper": PAPER_REPOSE[material]["angle_deg"],
                     "ours": results[case]["study"]["mean_deg"]})
    for name in ("exp87", "exp97", "exp117"):
        ours, paper = results[name]["metrics"]["ours"], results[name]["metrics"]["paper"]
        for quantity in SECTION4_QUANTITIES:
            rows.append({"case": name, "quantity": quantity, "paper": paper.get(quantity), "ours": ours.get(quantity)})
    return rows


def orderings(results: dict) -> list[tuple[str, bool, str]]:
    """The paper's qualitative statements of section 4.3, each (statement, holds in our numbers, the numbers)."""
    m = {name: results[name]["metrics"]["ours"] for name in ("exp87", "exp97", "exp117")}
    checks = [
        ("117 runs out furthest", m["exp117"]["runout_m"] > max(m["exp87"]["runout_m"], m["exp97"]["runout_m"]),
         ", ".join(f"{k}: {v['runout_m']:.3f} m" for k, v in m.items())),
        ("97 runs out shorter than 87", m["exp97"]["runout_m"] < m["exp87"]["runout_m"],
         f"97: {m['exp97']['runout_m']:.3f} m, 87: {m['exp87']['runout_m']:.3f} m"),
        ("97's deposit is shorter than 87's", m["exp97"]["deposit_length_m"] < m["exp87"]["deposit_length_m"],
         f"97: {m['exp97']['deposit_length_m']:.3f} m, 87: {m['exp87']['deposit_length_m']:.3f} m"),
        ("117's deposit is the most symmetric (smallest absolute skewness)",
         abs(m["exp117"]["asymmetry"]) < min(abs(m["exp87"]["asymmetry"]), abs(m["exp97"]["asymmetry"])),
         ", ".join(f"{k}: {v['asymmetry']:+.2f}" for k, v in m.items())),
        ("97 ejects more particles than 87 (share touching nothing while flowing on the flat)",
         (m["exp97"]["flowing_airborne_fraction"] or 0.0) > (m["exp87"]["flowing_airborne_fraction"] or 0.0),
         ", ".join(f"{k}: {v['flowing_airborne_fraction'] or 0.0:.3f}" for k, v in m.items())),
    ]
    return checks


def _markdown(results: dict, rows: list[dict], quick: bool, workers: int, total: float, seeds: tuple[int, ...]) -> str:
    lines = ["# Section 4: Banton et al. (2009) beside pydem-edu", "",
             f"Generated by `pydem-edu section4{' --quick' if quick else ''}` on {platform.node()} "
             f"({platform.machine()}, {os.cpu_count()} cores, {workers} worker processes), {total / 60:.1f} min in all"
             + (" -- the **quick** version (fewer, larger particles), not the paper's." if quick else "."), "",
             "Procedure and every choice: docs/section4.md.  Units: m, s, deg.", "",
             "| case | quantity | paper | ours |", "|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['case']} | {r['quantity']} | {_cell(r['paper']) or '-'} | {_cell(r['ours']) or '-'} |")
    stopped = [name for name in ("exp87", "exp97", "exp117") if results[name]["metrics"]["ours"].get("front_at_stop")]
    if stopped:
        lines += ["", f"In {', '.join(stopped)} the front reached the stop at the end of the run-out: its run-out "
                  "and deposit length are lower bounds (discs roll on a flat bed without losing energy)."]
    lines += ["", "## Angle of repose over random packings", "",
              "| material | phi_m [deg] | seeds | angles [deg] | mean | std | paper |", "|---|---|---|---|---|---|---|"]
    for material in ("vestolen", "glass"):
        study = results[f"repose_{material}"]["study"]
        lines.append(f"| {material} | {study['phi_m']:g} | {', '.join(map(str, seeds))} | "
                     f"{', '.join(f'{a:.1f}' for a in study['angles_deg'])} | {study['mean_deg']:.1f} | "
                     f"{study['std_deg']:.1f} | {PAPER_REPOSE[material]['angle_deg']:g} |")
    lines += ["", "## The paper's orderings (section 4.3)", "", "| statement | holds | our numbers |", "|---|---|---|"]
    for statement, holds, numbers in orderings(results):
        lines.append(f"| {statement} | {'yes' if holds else 'no'} | {numbers} |")
    lines += ["", "## Runs", "", "| case | particles | dt [s] | simulated [s] | at rest | wall [s] |",
              "|---|---|---|---|---|---|"]
    for name in ("exp87", "exp97", "exp117"):
        m = results[name]["metrics"]
        lines.append(f"| {name} | {m['bodies']} | {m['dt_s']:.3g} | {m['simulated_time_after_release_s']:.2f} | "
                     f"{'yes' if m['at_rest'] else 'no'} | {results[name]['wall_s']:.0f} |")
    for material in ("vestolen", "glass"):
        case = f"repose_{material}"
        study = results[case]["study"]
        lines.append(f"| {case} | {study['runs'][0]['scenario']['count']} x {len(seeds)} seeds | "
                     f"{study['runs'][0]['dt_s']:.3g} | - | "
                     f"{'yes' if all(r['at_rest'] for r in study['runs']) else 'no'} | {results[case]['wall_s']:.0f} |")
    lines.append("")
    return "\n".join(lines)


__all__ = ["CASES", "EXPERIMENTS", "orderings", "run_section4"]
