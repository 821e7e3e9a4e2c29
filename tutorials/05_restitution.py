# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Tutorial 5 — Restitution (paper §3.4, models 13–15, Figure 8)
#
# Models 13, 14 and 15 lower the coefficients of rebound from 1 to 0.2: between particles (CRd,
# model 13), with the bed (CRs, model 14), or both (model 15). The paper (§3.5): a low CRs shortens
# the flow more than raising δ does, and CRd matters mainly when CRs < 1, where the grains can no
# longer bounce off the bed and their collisions with each other take the energy (model 15 runs
# shortest, L = 538 m against 842 m for model 3).
#
# Quick version: the same four combinations in `small_avalanche` (C-type pairs).
# `PYDEM_EDU_FULL=1` runs the paper's models 3, 13, 14 and 15.

# %%
import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from pydem_edu.plot import draw_discs, draw_walls
from pydem_edu.scenarios import follow_to_rest, small_avalanche

QUICK = os.environ.get("PYDEM_EDU_FULL", "0") != "1"
OUT = Path(os.environ.get("PYDEM_EDU_TUTORIAL_OUT", "tutorial_output"))
OUT.mkdir(parents=True, exist_ok=True)

CASES = {"model 3: CRd = 1, CRs = 1": (1.0, 1.0), "model 13: CRd = 0.2, CRs = 1": (0.2, 1.0),
         "model 14: CRd = 1, CRs = 0.2": (1.0, 0.2), "model 15: CRd = 0.2, CRs = 0.2": (0.2, 0.2)}

# %%
if QUICK:
    runs = {}
    for name, (crd, crs) in CASES.items():
        sim = small_avalanche(n_rows=3, n_columns=10, particle_type="C", CRd=crd, CRs=crs)
        series = follow_to_rest(sim, max_time=30.0)
        ledger = sim.energy
        runs[name] = (series, sim)
        print(f"{name:32s} centre {series['centre'][-1]:5.1f} m, front {series['front'][-1]:5.1f} m, at rest after "
              f"{series['time'][-1]:4.1f} s; dissipated by friction {ledger.dissipated_friction / 1e6:5.2f} MJ, "
              f"in normal impacts {ledger.dissipated_normal / 1e6:5.2f} MJ")
else:
    from pydem_edu.runs.table2 import run_table2

    run_table2(OUT / "05_table2", models=["model3", "model13", "model14", "model15"])
    print(f"Table 2 rows in {OUT / '05_table2'}")

# %% [markdown]
# Where the energy goes tells the story: with CR = 1 only friction dissipates; lowering CRs makes
# every impact on the bed lose 80 % of its normal energy, the mass stays in contact with the bed and
# friction acts on it all the time; lowering CRd as well removes the agitation between grains.
# In our runs models 14 and 15 nearly coincide: once the bed takes the energy, the grains' own
# rebound has little left to act on. The paper's model 15 runs much shorter than its model 14; our
# paper-scale runs (docs/results/table2.md) do not reproduce that either (docs/section3.md).

# %%
if QUICK:
    figure, (left, right) = plt.subplots(1, 2, figsize=(14, 4.4), layout="constrained")
    for k, (name, (series, sim)) in enumerate(runs.items()):
        left.plot(series["time"], series["centre"], color=f"C{k}", label=name)
        draw_discs(right, sim.disc_positions + np.array([0.0, 3.0 * k]), sim.discs.radius).set_facecolor(f"C{k}")
    draw_walls(right, sim.walls)
    left.set_xlabel("time [s]")
    left.set_ylabel("x of the centre of the mass [m]")
    left.set_title("Restitution: the mass's travel (cf. Figure 8)")
    left.legend(fontsize=8)
    right.set_xlim(-15, 62)
    right.set_ylim(-1, 13)
    right.set_aspect("equal")
    right.set_title("Deposits at rest (raised 3 m each, in the legend's order)")
    figure.savefig(OUT / "05_restitution.png", dpi=110)
    print(f"figure: {OUT / '05_restitution.png'}")

# %% [markdown]
# **Try it**: CRs = 0.5 and 0.8: how fast does the runout fall between models 3 and 14? And with
# CRd = 0.2: does the particles' rebound matter once the bed takes the energy?
