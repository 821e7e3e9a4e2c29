# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Tutorial 3 — Particle shape (paper §3.2, models 1–3, Figures 4 and 5)
#
# Models 1, 2 and 3 of Table 2 differ only in the particles' shape: A discs, B clumps (two discs
# 1.2 R apart), C pairs of unequal discs; φm = δ = 25°, CR = 1 everywhere. The paper finds that
# the runout falls from A to C (L = 1196, 1123, 842 m) and that the frictional work is done where
# the particles cannot roll: the more elongated the particles, the more they slide, the more
# energy friction takes (Figure 5).
#
# The quick version (the default) runs the same three shapes in `small_avalanche`, the paper's
# set-up shrunk about twenty-fold (a few seconds each); `PYDEM_EDU_FULL=1` runs the paper's
# models 1–3 themselves with `run_avalanche` (about ten minutes each on one core).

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

# %% [markdown]
# ## Three shapes, everything else equal
#
# We record, every 0.1 s, the front (the last particle before a gap wider than 10 particle
# diameters: the paper's gap rule, scaled to this small avalanche), the centre of the mass, and the
# work done by friction so far (the energy ledger's `dissipated_friction`), until the mass is at
# rest or 30 s have passed (perfect discs on a flat bed roll on for ever, as in the paper's model 1).

# %%
def run_to_rest(sim):
    """(the time series of ``follow_to_rest``, the simulation at the end)"""
    return follow_to_rest(sim, max_time=30.0), sim


if QUICK:
    runs = {f"type {kind}": run_to_rest(small_avalanche(n_rows=4, n_columns=12, particle_type=kind, CRd=1.0,
                                                        CRs=1.0))
            for kind in ("A", "B", "C")}
    for name, (series, _) in runs.items():
        rate = np.gradient(series["friction"], series["time"])
        print(f"{name}: front {series['front'][-1]:5.1f} m, centre of mass {series['centre'][-1]:5.1f} m "
              f"after {series['time'][-1]:4.1f} s; "
              f"friction took {series['friction'][-1] / 1e6:.2f} MJ (peak rate {rate.max() / 1e6:.2f} MW)")
else:
    from pydem_edu.runs.avalanche import run_avalanche
    from pydem_edu.scenarios.avalanche import AvalancheScenario

    runs = {}
    for model in ("model1", "model2", "model3"):
        out = OUT / f"03_{model}"
        out.mkdir(exist_ok=True)
        metrics = run_avalanche(AvalancheScenario.from_preset(model), out, progress=True, vtk=False, animation=False)
        print(f"{model}: L = {metrics['ours']['L']:.0f} m (paper {metrics['paper']['L']:.0f} m), "
              f"figures in {out}")

# %% [markdown]
# In the small avalanche, as in the paper, the discs carry their mass furthest: a disc rolls, and
# rolling costs no frictional work, so friction takes about half as much of their energy as it
# takes from the clumps and pairs, which slide on the bed and on each other (the frictional work
# rate of Figure 5 peaks higher for B and C). The pairs (C), the least able to roll, stop first and
# shortest. With fifty particles the fronts are ragged: a few grains bounce ahead.

# %%
if QUICK:
    figure, axes = plt.subplots(1, 3, figsize=(16, 4.3), layout="constrained")
    for k, (name, (series, sim)) in enumerate(runs.items()):
        axes[0].plot(series["time"], series["front"], color=f"C{k}", lw=0.8, label=f"{name} front")
        axes[0].plot(series["time"], series["centre"], color=f"C{k}", lw=2, label=f"{name} centre of mass")
        axes[1].plot(series["time"], np.gradient(series["friction"], series["time"]) / 1e6, color=f"C{k}", label=name)
        discs = draw_discs(axes[2], sim.disc_positions + np.array([0.0, 4.0 * k]), sim.discs.radius)
        discs.set_facecolor(f"C{k}")
    draw_walls(axes[2], sim.walls)
    axes[0].set_xlabel("time [s]")
    axes[0].set_ylabel("front x [m]")
    axes[0].set_title("Front (10-diameter gap rule) and centre of mass")
    axes[0].legend(fontsize=7)
    axes[1].set_xlabel("time [s]")
    axes[1].set_ylabel("frictional work rate [MW per m]")
    axes[1].set_title("Figure 5: work done by friction")
    axes[1].legend()
    axes[2].set_xlim(-15, 62)
    axes[2].set_ylim(-1, 14)
    axes[2].set_aspect("equal")
    axes[2].set_title("Deposits at rest (B raised 4 m, C 8 m)")
    figure.savefig(OUT / "03_particle_shape.png", dpi=110)
    print(f"figure: {OUT / '03_particle_shape.png'}")

# %% [markdown]
# **Try it**: `small_avalanche(particle_type="A", particle_friction_deg=35)`: does more friction
# stop discs? (Rolling discs hardly feel φm; tutorial 4 looks at friction.)
