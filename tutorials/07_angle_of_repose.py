# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Tutorial 7 — The angle of repose and the calibration of φm (paper §4.2)
#
# The laboratory materials of section 4 come with a measured angle of repose, not with a
# microscopic friction angle φm. The paper sets φm so that a simulated pile has the measured angle:
# φm = 28.5° gives 33.5° for the vestolen clumps (d/R = 1.2), φm = 26° gives 28° for glass discs.
#
# Our heap (docs/section4.md): the particles are poured from a hopper onto a row of fixed particles;
# at rest, the surface of each column is its highest particle, and a straight line is fitted to
# each flank between 15 % and 85 % of the heap's height (`pydem_edu.measure.repose`).
#
# Quick version: 200 particles, one packing per material. `PYDEM_EDU_FULL=1`: 400 particles, three
# packings, and the bisection on φm for the paper's vestolen angle.

# %%
import os
from pathlib import Path

from pydem_edu.plot.section4 import calibration_figure, repose_figure
from pydem_edu.runs.repose import calibrate_friction, repose_study
from pydem_edu.scenarios.repose import PAPER_REPOSE, ReposeScenario
from pydem_edu.scenarios.repose import QUICK as QUICK_HEAP

QUICK = os.environ.get("PYDEM_EDU_FULL", "0") != "1"
OUT = Path(os.environ.get("PYDEM_EDU_TUTORIAL_OUT", "tutorial_output"))
OUT.mkdir(parents=True, exist_ok=True)
seeds = (0,) if QUICK else (0, 1, 2)

# %%
studies = {}
for material in ("vestolen", "glass"):
    scenario = ReposeScenario(material=material, **(QUICK_HEAP if QUICK else {}))
    studies[material] = repose_study(scenario, seeds=seeds)
    paper = PAPER_REPOSE[material]
    print(f"{material:8s} phi_m = {scenario.friction_deg:4.1f} deg: repose angle {studies[material]['mean_deg']:.1f} deg "
          f"(spread {studies[material]['std_deg']:.1f} over {len(seeds)} packing(s)); paper {paper['angle_deg']:g} deg")

# %% [markdown]
# Our heaps are flatter than the paper's at the same φm (docs/results/section4.md: 27.5° and 15.9°
# with 400 particles). Discs roll: a pile of perfect discs in 2-D stands only as steep as its
# rolling allows, whatever φm; the vestolen clumps cannot roll and stand steeper. The glass beads'
# high restitution (CRd = 0.85) also keeps them bouncing down the flanks.

# %%
for material, study in studies.items():
    run = study["runs"][0]
    figure = repose_figure(run["centres"], run["radii"], run["walls"], run["fit"],
                           title=f"{material}, phi_m = {study['phi_m']:g} deg")
    figure.savefig(OUT / f"07_repose_{material}.png", dpi=110)
    print(f"figure: {OUT / f'07_repose_{material}.png'}")

# %% [markdown]
# ## Calibration
#
# `calibrate_friction` bisects φm until the mean angle is within 0.5° of the target. It runs a
# dozen heaps or more, so it is left to the full version.

# %%
if not QUICK:
    result = calibrate_friction(ReposeScenario(material="vestolen"), PAPER_REPOSE["vestolen"]["angle_deg"])
    print(f"vestolen: phi_m = {result['phi_m']:.2f} deg gives {result['angle_deg']:.2f} deg")
    for step in result["history"]:
        print(f"  phi_m = {step['phi_m']:6.2f} deg -> {step['mean_deg']:.2f} +- {step['std_deg']:.2f} deg")
    figure = calibration_figure(result, PAPER_REPOSE["vestolen"], title="vestolen: phi_m for the paper's 33.5 deg heap")
    figure.savefig(OUT / "07_calibration.png", dpi=110)
    print(f"figure: {OUT / '07_calibration.png'}")
