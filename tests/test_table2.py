"""The Table 2 writer: long-form CSV and Markdown from finished runs (reused, so nothing runs here)."""

from __future__ import annotations

import csv
import json
from dataclasses import asdict

import pytest

from pydem_edu.io.files import write_json
from pydem_edu.runs.table2 import run_table2
from pydem_edu.scenarios.avalanche import AvalancheScenario
from pydem_edu.scenarios.banton2009 import TABLE2


def _fake_run(folder, name: str, L: float) -> None:
    scenario = AvalancheScenario.from_preset(name, quick=True)
    ours = {"L": L, "F": 20.0, "G": 30.0, "sigma": 50.0, "Lf": 300.0, "Tf": 8.0, "t_s": 15.0, "zeta": 1.0,
            "N_d": 100, "V_m": 45.0, "N_c": 182}
    (folder / name).mkdir(parents=True)
    write_json(folder / name / "metrics.json", {"scenario": asdict(scenario), "ours": ours, "at_rest": True,
                                                "stop_reason": "at rest", "wall_time_s": {"total": 12.5}})


def test_table2_files_from_reused_runs(tmp_path) -> None:
    runs = tmp_path / "runs"
    _fake_run(runs, "model3", 900.0)
    _fake_run(runs, "model8b", 1000.0)
    run_table2(tmp_path / "out", models=["3", "model8b"], quick=True, runs_dir=runs, reuse=True)
    with (tmp_path / "out" / "table2.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert list(rows[0]) == ["model", "quantity", "paper", "ours", "difference"]
    assert {r["model"] for r in rows} == {"3", "8b"}
    assert {r["quantity"] for r in rows} == {"L", "F", "G", "sigma", "Lf", "Tf", "t_s", "zeta", "N_d", "V_m", "N_c",
                                             "wall_s"}
    row = next(r for r in rows if r["model"] == "3" and r["quantity"] == "L")
    assert float(row["paper"]) == TABLE2["model3"].paper["L"]
    assert float(row["difference"]) == pytest.approx(900.0 - 842.4)
    wall = next(r for r in rows if r["model"] == "8b" and r["quantity"] == "wall_s")
    assert wall["paper"] == "" and float(wall["ours"]) == 12.5
    text = (tmp_path / "out" / "table2.md").read_text()
    assert "reused" in text and "| 8b | C | 32.5 |" in text and "Quick version" in text
    assert json.loads((runs / "model3" / "metrics.json").read_text())["ours"]["L"] == 900.0  # untouched
