"""Table 2 as an ensemble: means, sample standard deviations and the section 3.5 verdicts of a sweep's runs.

No simulation runs here: each test builds a sweep directory by hand (an index.sqlite and
runs/KEY/metrics.json with made-up measurements) and checks the report against numbers worked
out by hand from those values.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import asdict
from pathlib import Path

import pytest

from pydem_edu.cli import main
from pydem_edu.runs.table2_ensemble import (
    DOES_NOT_HOLD,
    HOLDS,
    NOT_DECIDED,
    Spread,
    ensemble_statements,
    read_ensemble,
    spread,
    write_table2_ensemble,
)
from pydem_edu.scenarios.avalanche import AvalancheScenario
from pydem_edu.sweeps.index import SweepIndex
from pydem_edu.sweeps.runner import summarize

SOURCE = '[sweep]\nbase = "model3"\n[grid]\nseed = [0, 1, 2]\nbase = ["model1", "model3", "model12", "model13", ' \
         '"model14", "model15"]\n'

#: model 14's L in three versions: clearly above model 13's (725 +- 5 m), within its spread, clearly below
L14 = {"apart": [815.0, 820.0, 825.0], "overlapping": [700.0, 740.0, 780.0], "reversed": [600.0, 610.0, 620.0]}


def _ours(L: float, G: float, F: float = 25.0, V_m: float = 45.0, zeta: float | None = 1.0) -> dict:
    return {"L": L, "F": F, "G": G, "sigma": 60.0, "Lf": 300.0, "Tf": 8.0, "t_s": 15.0, "zeta": zeta, "N_d": 150,
            "V_m": V_m, "N_c": 1769, "X_front": L - 300.0, "X_rear": 100.0}


def _runs(l14: str) -> list[dict]:
    """(model, seed, status, ours, wall_s) of the fake sweep; model 2 and models 4-11 are not in it."""
    runs = []
    for seed, (L, G, V, zeta, wall) in enumerate([(960.0, 33.0, 46.0, 1.0, 300.0), (970.0, 33.2, 47.0, None, 320.0),
                                                  (980.0, 33.4, 48.0, 2.0, 340.0)]):
        runs.append({"name": "model3", "seed": seed, "ours": _ours(L, G, V_m=V, zeta=zeta), "wall_s": wall})
    runs += [{"name": "model13", "seed": 0, "ours": _ours(720.0, 33.0), "wall_s": 400.0},
             {"name": "model13", "seed": 1, "ours": _ours(730.0, 33.4), "wall_s": 410.0},
             # failed: its (made-up) metrics.json must not count
             {"name": "model13", "seed": 2, "ours": _ours(10000.0, 80.0), "wall_s": 5.0, "status": "failed"}]
    runs += [{"name": "model14", "seed": seed, "ours": _ours(L, G, V_m=V), "wall_s": 500.0}
             for seed, (L, G, V) in enumerate(zip(L14[l14], [38.0, 38.5, 39.0], [38.0, 39.0, 40.0], strict=True))]
    runs += [{"name": "model15", "seed": 0, "ours": _ours(580.0, 42.0), "wall_s": 450.0},
             {"name": "model15", "seed": 1, "ours": _ours(600.0, 43.0), "wall_s": 470.0},
             {"name": "model15", "seed": 2, "ours": _ours(590.0, 42.5), "wall_s": None, "status": "pending"},
             {"name": "model1", "seed": 0, "ours": None, "wall_s": None, "status": "pending"},
             # done, but its metrics.json is gone: counted from the index's summary and its base parameter
             {"name": "model12", "seed": 0, "ours": _ours(1000.0, 34.0), "wall_s": 360.0, "no_file": True},
             # model 3's name but not model 3's parameters: not counted
             {"name": "model3", "seed": 0, "ours": _ours(5000.0, 20.0), "wall_s": 300.0, "changes": {"CRs": 0.5}}]
    return runs


def _fake_sweep(folder: Path, runs: list[dict]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    index = SweepIndex(folder)
    index.record_start(SOURCE)
    for position, run in enumerate(runs):
        changes = run.get("changes", {})
        scenario = asdict(AvalancheScenario.from_preset(run["name"], seed=run["seed"], **changes))
        key = f"k{position:03d}"
        index.add(key, position, {"seed": run["seed"], "base": run["name"], **changes}, f"runs/{key}")
        status = run.get("status", "done")
        if status == "pending":
            continue
        metrics = {"scenario": scenario, "ours": run["ours"], "at_rest": True, "stop_reason": "at rest",
                   "wall_time_s": {"prepare": 1.0, "run": 2.0, "total": 3.0},
                   "machine": {"platform": "Linux-test", "processor": "x86_64", "cpu_count": 2}}
        if not run.get("no_file"):
            (folder / "runs" / key).mkdir(parents=True)
            (folder / "runs" / key / "metrics.json").write_text(json.dumps(metrics))
        index.set_running(key)
        if status == "failed":
            index.set_failed(key, "SimulationError: overlap past max_overlap_fraction", run["wall_s"])
        else:
            index.set_done(key, summarize(metrics), run["wall_s"])
    index.close()
    return folder


@pytest.fixture
def sweep(tmp_path) -> Path:
    return _fake_sweep(tmp_path / "ensemble", _runs("apart"))


def _csv(path: Path) -> dict[tuple[str, str], dict]:
    with path.open() as handle:
        return {(row["model"], row["quantity"]): row for row in csv.DictReader(handle)}


def test_spread_is_the_mean_and_the_sample_standard_deviation():
    assert spread([960.0, 970.0, 980.0]) == Spread(970.0, 10.0, 3)
    s = spread([1.0, None, 2.0, float("nan")])
    assert (s.mean, s.n) == (1.5, 2) and s.sd == pytest.approx(math.sqrt(0.5)) and s.se == pytest.approx(0.5)
    assert spread([3.0]).sd is None and spread([3.0]).se is None and spread([]).mean is None


def test_the_csv_holds_mean_sd_and_n_of_the_finished_runs_only(sweep, tmp_path):
    out = tmp_path / "report"
    paths = write_table2_ensemble(sweep, out)
    assert [p.name for p in paths] == ["table2_ensemble.csv", "table2_ensemble.md", "figure7_ensemble.png"]
    text = (out / "table2_ensemble.csv").read_text()
    assert text.splitlines()[0] == "model,quantity,paper,mean,sd,n"
    rows = _csv(out / "table2_ensemble.csv")
    assert len(rows) == 16 * 12  # every model, the 11 Table 2 quantities and wall_s
    # model 3: L 960, 970, 980 -> 970 +- 10; the CRs = 0.5 variation (L = 5000) is not model 3
    assert rows["3", "L"]["paper"] == "842.4"
    assert float(rows["3", "L"]["mean"]) == pytest.approx(970.0) and float(rows["3", "L"]["sd"]) == pytest.approx(10.0)
    assert rows["3", "L"]["n"] == "3"
    # zeta is None in one run: n = 2, mean of 1 and 2, sd sqrt(0.5)
    assert rows["3", "zeta"]["n"] == "2" and float(rows["3", "zeta"]["mean"]) == pytest.approx(1.5)
    assert float(rows["3", "zeta"]["sd"]) == pytest.approx(math.sqrt(0.5))
    # model 13: the failed run (L = 10000) is left out: 720, 730 -> 725 +- 7.071
    assert rows["13", "L"]["n"] == "2" and float(rows["13", "L"]["mean"]) == pytest.approx(725.0)
    assert float(rows["13", "L"]["sd"]) == pytest.approx(math.sqrt(50.0))
    # model 15: the pending seed does not count
    assert rows["15", "G"]["n"] == "2" and float(rows["15", "G"]["sd"]) == pytest.approx(math.sqrt(0.5))
    # model 12: one run (from the index: its metrics.json is gone): no sd
    assert rows["12", "L"]["n"] == "1" and float(rows["12", "L"]["mean"]) == 1000.0 and rows["12", "L"]["sd"] == ""
    # wall time: the index's 300, 320, 340 s; no paper value
    assert rows["3", "wall_s"]["paper"] == "" and float(rows["3", "wall_s"]["mean"]) == pytest.approx(320.0)
    assert float(rows["3", "wall_s"]["sd"]) == pytest.approx(20.0)
    assert rows["3", "N_c"]["paper"] == "1735" and rows["1", "N_c"]["paper"] == "2762"
    # missing models: the paper's value, nothing else
    for model in ("1", "2", "9"):
        assert rows[model, "L"]["n"] == "0" and rows[model, "L"]["mean"] == "" and rows[model, "L"]["sd"] == ""
    assert rows["1", "L"]["paper"] == "1195.8"


def test_the_markdown_lists_missing_failed_and_uncounted_runs(sweep, tmp_path):
    write_table2_ensemble(sweep, tmp_path)
    text = (tmp_path / "table2_ensemble.md").read_text()
    assert "`pydem-edu table2-ensemble" in text and "12 done, 1 failed, 2 pending" in text
    assert "* model 1: no finished run (1 pending)" in text
    assert "* model 2: no finished run (not in the sweep)" in text
    assert "model 13, seed 2" in text and "SimulationError" in text
    assert "CRs = 0.5" in text and "## Finished runs not counted" in text
    line = next(r for r in text.splitlines() if r.startswith("| 3 |"))
    assert "970 ± 10 (842)" in line and "| 3 |" in line
    assert next(r for r in text.splitlines() if r.startswith("| 2 |")).count("missing") == 10
    # mean L within 10 %: 12 (1000 / 1029), 13 (725 / 713.7), 14 (820 / 790.8), 15 (590 / 538.5); not 3 (970 / 842.4)
    assert "L within 10 %: 4 of 5 models (12, 13, 14, 15)" in text
    assert "## Section 3.5 statements on the means" in text and "standard error" in text


@pytest.mark.parametrize(("l14", "verdict"), [("apart", HOLDS), ("overlapping", NOT_DECIDED), ("reversed", DOES_NOT_HOLD)])
def test_crd_matters_only_when_crs_below_one_is_judged_on_the_spread(tmp_path, l14, verdict):
    ensemble = read_ensemble(_fake_sweep(tmp_path / l14, _runs(l14)))
    d = {s.key: s for s in ensemble_statements(ensemble)}["d"]
    # L15 = 590 +- 10 < L13 = 725 +- 5 holds (135 +- 11.2 m); L13 < L14 decides the statement
    assert "difference 135 ± 11 m: holds" in d.details[0]
    assert d.verdict == verdict
    if l14 == "overlapping":  # 740 +- 23.1 against 725 +- 5: 15 +- 23.6 m
        assert "difference 15 ± 24 m: not decided" in d.details[1]
    if l14 == "apart":  # 820 +- 2.89: 95 +- 5.77 m; G14 - G13 = 38.5 - 33.2 = 5.3 +- 0.351 deg
        assert "difference 95 ± 5.8 m: holds" in d.details[1]
        assert "G14 − G13 = 5.3 ± 0.35° (paper 6.1°" in d.details[2]
        assert "V_m14 / V_m3 = 0.83 ± 0.016 (paper 0.817" in d.details[2]  # 39 / 47, relative errors 1.5 % and 1.2 %
        assert "L15 / L14 = 0.72 ± 0.012 (paper 0.681" in d.details[2]  # 590 / 820, relative errors 1.7 % and 0.35 %


def test_statements_with_missing_models_are_not_decided_and_say_which(sweep):
    statements = {s.key: s for s in ensemble_statements(read_ensemble(sweep))}
    assert statements["b"].verdict == NOT_DECIDED and "model 2 and 1 missing" in statements["b"].details[1]
    assert statements["c"].verdict == NOT_DECIDED
    assert all("missing" in line for line in statements["c"].details)
    assert statements["a"].verdict == NOT_DECIDED and "1 angle(s) only" in statements["a"].details[0]


def test_the_friction_trend_is_the_least_squares_slope_over_the_runs(tmp_path):
    runs = [{"name": name, "seed": seed, "ours": _ours(L, G), "wall_s": 1.0}
            for name, values in (("model3", [(960.0, 33.0), (980.0, 34.0)]), ("model9", [(1060.0, 33.0), (1080.0, 34.0)]))
            for seed, (L, G) in enumerate(values)]
    a = ensemble_statements(read_ensemble(_fake_sweep(tmp_path / "trend", runs)))[0]
    # L: slope 100 m / 10 deg = 10 m/deg, residuals +-10 m: se = sqrt(400 / 2 / 100) = 1.41; G: slope 0
    assert "slope over the 4 runs at 2 angles 10 ± 1.4 m/deg" in a.details[0] and a.details[0].endswith("rises")
    assert "0 ± 0.071 deg/deg" in a.details[1] and a.details[1].endswith("no trend resolved")
    assert "paper 4.6" in a.details[0]
    assert a.verdict == NOT_DECIDED  # L rises, G is not resolved


def test_the_figure_has_error_bars_only_with_a_spread(sweep, tmp_path):
    from pydem_edu.plot.section3 import friction_sweep_figure

    write_table2_ensemble(sweep, tmp_path)
    assert (tmp_path / "figure7_ensemble.png").stat().st_size > 10_000
    rows = [{"friction_deg": 25.0, "paper": {"L": 842.4}, "ours": {"L": 970.0}, "ours_sd": {"L": 10.0}},
            {"friction_deg": 26.0, "paper": {"L": 876.0}, "ours": {"L": None}, "ours_sd": {"L": None}}]
    with_bars = friction_sweep_figure(rows)
    assert len(with_bars.axes[2].containers) == 1  # the L panel
    without = friction_sweep_figure([{k: v for k, v in r.items() if k != "ours_sd"} for r in rows])
    assert len(without.axes[2].containers) == 0


def test_the_command_writes_the_report_and_refuses_a_directory_without_index(sweep, tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["table2-ensemble", str(sweep), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "5 of 16 models with finished runs" in printed and "missing: 1, 2, 4" in printed
    assert all((out / name).exists() for name in ("table2_ensemble.csv", "table2_ensemble.md", "figure7_ensemble.png"))
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["table2-ensemble", str(empty), "--out", str(out)]) == 2
    error = capsys.readouterr().err
    assert str(empty / "index.sqlite") in error and error.count("\n") == 1
    assert main(["table2-ensemble", str(tmp_path / "nowhere")]) == 2
    assert not (tmp_path / "nowhere").exists()
