"""The slow tier: the paper's section 3 at paper scale, against the ensemble of docs/results.

Run with ``python -m pytest -m slow`` (excluded from the default run; about 7 minutes on one core
of the project's 2-core VM).  Models 13, 14 and 15 (CRd and CRs, the paper's headline) are run at
paper scale from a packing seed (5) that is not in the ensemble (seeds 0-4,
docs/results/table2_ensemble.csv), so each run is a prediction, not a replay:

* each model's L, F, G and V_m lie in the ensemble's 99.9 % prediction interval for one more
  packing, mean +- t sd sqrt(1 + 1/n) (n packings, Student's t with n - 1 degrees of freedom;
  8.61 for n = 5): the spread over packings is the tolerance, since a change to the integration
  makes a run a new draw of it;
* the substratum's rebound governs the flow (section 3.5): L15 < L13 < L14, and G14 - G13 > 2 deg
  (ensemble: 4.8 deg, paper 6.1 deg).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest
from scipy.stats import t as student_t

from pydem_edu.runs.avalanche import run_avalanche
from pydem_edu.scenarios.avalanche import AvalancheScenario

# one worker runs them all under pytest-xdist: the three paper-scale runs are one module fixture
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("paper_scale")]

ENSEMBLE = Path(__file__).resolve().parent.parent / "docs" / "results" / "table2_ensemble.csv"
PREDICTION_SEED = 5
MODELS = ("model13", "model14", "model15")


def ensemble_interval(model: int, quantity: str) -> tuple[float, float]:
    """The 99.9 % prediction interval of ``quantity`` for one more packing of Table 2 model ``model``."""
    with ENSEMBLE.open() as handle:
        row = next(r for r in csv.DictReader(handle) if r["model"] == str(model) and r["quantity"] == quantity)
    mean, sd, n = float(row["mean"]), float(row["sd"]), int(row["n"])
    assert n >= 3, f"model {model} {quantity}: {n} packings are too few for a spread"
    half_width = float(student_t.ppf(0.9995, n - 1)) * sd * math.sqrt(1.0 + 1.0 / n)
    return mean - half_width, mean + half_width


@pytest.fixture(scope="module")
def paper_scale_runs(tmp_path_factory) -> dict[str, dict]:
    """metrics.json of models 13, 14 and 15 at paper scale, packing seed 5."""
    metrics = {}
    for name in MODELS:
        out = tmp_path_factory.mktemp(name)
        scenario = AvalancheScenario.from_preset(name, seed=PREDICTION_SEED)
        metrics[name] = run_avalanche(scenario, out, cache_dir=out / "cache", progress=False, vtk=False,
                                      animation=False, figures=False)
    return metrics


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("quantity", ["L", "F", "G", "V_m"])
def test_a_paper_scale_run_lies_in_the_ensembles_spread(paper_scale_runs, name, quantity):
    low, high = ensemble_interval(int(name.removeprefix("model")), quantity)
    value = paper_scale_runs[name]["ours"][quantity]
    assert low <= value <= high, f"{name} {quantity} = {value:.4g}, ensemble interval [{low:.4g}, {high:.4g}]"


def test_the_substratum_rebound_governs_the_flow(paper_scale_runs):
    """Section 3.5: with CRs = 0.2 the flow runs farther and its centre of mass stops lower on the slope
    (model 14 against 13); with both rebounds low it stops shortest (15)."""
    length = {name: paper_scale_runs[name]["ours"]["L"] for name in MODELS}
    assert length["model15"] < length["model13"] < length["model14"], length
    assert paper_scale_runs["model14"]["ours"]["G"] - paper_scale_runs["model13"]["ours"]["G"] > 2.0
