# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Tutorial 4 — Friction (paper §3.3, models 3–12, Figures 6 and 7)
#
# Models 3 to 9 raise the interparticle friction φm and the bed friction δ together, from 25° to
# 35°; models 10–12 raise φm alone. The paper's surprise (Figure 7): the runout does *not* fall
# steadily with friction. Above about 29°, particles lock into larger rigid blocks that slide over
# a thin basal layer, the flow's velocity and its agitation ζ stop falling, and the runout even
# grows again (model 8b against model 7).
#
# Quick version (the default): the same friction sweep in `small_avalanche` (C-type pairs, about
# half a minute per friction angle). `PYDEM_EDU_FULL=1` runs the paper's models 3–9 through
# `pydem-edu table2` (about an hour on two cores) and draws Figure 7 from them.

# %%
import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from pydem_edu.scenarios import follow_to_rest, small_avalanche

QUICK = os.environ.get("PYDEM_EDU_FULL", "0") != "1"
OUT = Path(os.environ.get("PYDEM_EDU_TUTORIAL_OUT", "tutorial_output"))
OUT.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## φm = δ from 20° to 35°
#
# For each angle, the centre of the mass at rest, the front, and the work friction did. The
# travel angle G of the centre of mass (as in Table 2) is atan(drop / run) of the centre's path.

# %%
if QUICK:
    angles = (20.0, 25.0, 30.0, 35.0)
    rows = []
    for angle in angles:
        sim = small_avalanche(n_rows=3, n_columns=10, particle_type="C", particle_friction_deg=angle,
                              bed_friction_deg=angle, CRd=1.0, CRs=1.0)
        start = np.average(sim.bodies.position, axis=0, weights=sim.bodies.mass)
        series = follow_to_rest(sim, max_time=30.0)
        end = np.average(sim.bodies.position, axis=0, weights=sim.bodies.mass)
        travel = float(np.degrees(np.arctan2(start[1] - end[1], end[0] - start[0])))
        rows.append({"angle": angle, "centre": series["centre"][-1], "front": series["front"][-1], "G": travel,
                     "friction_MJ": series["friction"][-1] / 1e6, "time": series["time"][-1]})
        print(f"phi_m = delta = {angle:4.1f} deg: centre {rows[-1]['centre']:5.1f} m, front {rows[-1]['front']:5.1f} m, "
              f"G = {travel:4.1f} deg, at rest after {rows[-1]['time']:4.1f} s")
else:
    from pydem_edu.runs.table2 import run_table2

    run_table2(OUT / "04_table2", models=[f"model{k}" for k in (3, 4, 5, 6, 7, 8, 9)] + ["model8b"])
    print(f"Figure 7 and Table 2 in {OUT / '04_table2'}")

# %% [markdown]
# Read the figure against the paper's Figure 7. From 20° to 30° more friction makes the mass stop
# higher: its centre travels less far and along a steeper line (G rises). In our runs of this
# small avalanche (one packing, about 30 pairs) the centre ran further again at 35°, as the
# paper's runout rises again above 29° where locked blocks of particles slide over a thin basal
# layer. With so few particles one realization cannot tell that effect from scatter: add
# `seed=` values to `small_avalanche` (or run `pydem-edu sweep` over `seed`) and look at the spread,
# or run the full version, whose models 3-9 at paper scale are in docs/results/table2.md.

# %%
if QUICK:
    figure, (left, right) = plt.subplots(1, 2, figsize=(12, 4.2), layout="constrained")
    a = [r["angle"] for r in rows]
    left.plot(a, [r["centre"] for r in rows], "o-", label="centre of mass at rest")
    left.plot(a, [r["front"] for r in rows], "s--", label="front at rest (10-diameter gap rule)")
    left.set_xlabel("phi_m = delta [deg]")
    left.set_ylabel("x [m]")
    left.set_title("Runout against friction (cf. Figure 7)")
    left.legend(fontsize=8)
    right.plot(a, [r["G"] for r in rows], "o-", label="travel angle G of the centre of mass")
    right.plot(a, a, color="0.6", lw=1, label="G = friction angle")
    right.set_xlabel("phi_m = delta [deg]")
    right.set_ylabel("G [deg]")
    right.legend(fontsize=8)
    figure.savefig(OUT / "04_friction.png", dpi=110)
    print(f"figure: {OUT / '04_friction.png'}")

# %% [markdown]
# **Try it**: keep δ = 25° and raise φm alone (models 10–12): does the bed or the grains' friction
# matter more for how far the mass runs?
