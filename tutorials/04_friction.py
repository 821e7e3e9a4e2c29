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
# half a minute per friction angle). `PYDEM_EDU_FULL=1` runs the paper's models 3–12 and 8b through
# `pydem-edu table2` (40 minutes on two cores, measured) and draws Figure 7 and the flows of Figure 6
# from them; finished runs in `PYDEM_EDU_RUNS` are reused (tutorial 3 explains).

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
    from pydem_edu.io.runs import load_avalanche_run
    from pydem_edu.runs.table2 import run_table2
    from pydem_edu.scenarios.banton2009 import TABLE2

    # shared with tutorials 3 and 5: a model one of them finished is reused (see tutorial 3)
    RUNS = Path(os.environ.get("PYDEM_EDU_RUNS", OUT / "paper_runs"))
    names = [f"model{k}" for k in range(3, 13)] + ["model8b"]
    run_table2(OUT / "04_table2", models=names, runs_dir=RUNS, reuse=True)
    runs = {name: load_avalanche_run(RUNS / name) for name in names}
    rows = []
    for name, run in runs.items():
        model, ours, paper = TABLE2[name], run.metrics["ours"], run.metrics["paper"]
        print(f"{name:8s} phi_m = {model.phi_m:4.1f}, delta = {model.delta:4.1f} deg: L = {ours['L']:4.0f} m "
              f"(paper {paper['L']:4.0f}), G = {ours['G']:4.1f} (paper {paper['G']:4.1f}), F = {ours['F']:4.1f} "
              f"(paper {paper['F']:4.1f}), V_m = {ours['V_m']:4.1f} m/s (paper {paper['V_m']:4.1f})")
        if model.phi_m == model.delta:
            rows.append({"friction_deg": model.phi_m, "ours": ours, "paper": paper})

# %% [markdown]
# Read the figure against the paper's Figure 7. From 20° to 30° more friction makes the mass stop
# higher: its centre travels less far and along a steeper line (G rises). In our runs of this
# small avalanche (one packing, about 30 pairs) the centre ran further again at 35°, as the
# paper's runout rises again above 29° where locked blocks of particles slide over a thin basal
# layer. With so few particles one realization cannot tell that effect from scatter: add
# `seed=` values to `small_avalanche` (or run `pydem-edu sweep` over `seed`) and look at the spread,
# or run the full version, whose models 3-9 at paper scale are in docs/results/table2.md.
#
# At paper scale (the full version; the same runs as docs/results/table2.md) two of the paper's
# findings come out and one does not:
#
# - V_m falls with friction, from 46.8 m/s at 25° to 42.2 m/s at 29°, and then stays level (42.3 at
#   30° and 32.5°; paper 47.5 falling to 43); G rises slightly, from 33.2° to 34.7° (paper 31.9° to
#   34.8°).
# - The basal friction δ sets the flow, φm hardly does: with δ = 25° (models 3 and 11, φm = 25° and
#   35°) the pairs slide as one dense plug about 3 m thick at 46–48 m/s and leave the same thick
#   deposit; with δ = 30° or 35° (models 12 and 9) the flow is 20 m thick and sheared, from
#   15–20 m/s at the bed to 55–60 m/s at its top, as in the paper's Figure 6b, and the deposit
#   begins higher, on the arc.
# - L and F do not follow a smooth curve: neighbouring angles differ by up to 100 m (28°: 843 m,
#   between 938 m at 27° and 947 m at 29°). Each model is one realization whose front is a few
#   grains thrown ahead, so this is scatter as much as physics (the paper's own L jumps by 60 m
#   between 28° and 29°). Our coordination number ζ stays at 0.02–0.16 where the paper's falls from
#   2.4 (docs/section3.md).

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
else:
    from pydem_edu.plot.section3 import compare_runs_figure, friction_sweep_figure

    figure = friction_sweep_figure(rows, title="Figure 7 at paper scale: C-type pairs, phi_m = delta, CRd = CRs = 1")
    figure.savefig(OUT / "04_friction.png", dpi=110)
    shown = {"model 3: phi_m = delta = 25": "model3", "model 6: phi_m = delta = 28": "model6",
             "model 9: phi_m = delta = 35": "model9", "model 11: phi_m = 35, delta = 25": "model11",
             "model 12: phi_m = 35, delta = 30": "model12"}
    figure = compare_runs_figure({label: runs[name] for label, name in shown.items()},
                                 title="Friction, paper scale: the models of Figures 4c and 6a-d")
    figure.savefig(OUT / "04_friction_flows.png", dpi=110)
    print(f"figures: {OUT / '04_friction.png'} (Figure 7), {OUT / '04_friction_flows.png'} (Figure 6); "
          f"each model's own snapshots in {RUNS}")

# %% [markdown]
# **Try it**: keep δ = 25° and raise φm alone (models 10–12): does the bed or the grains' friction
# matter more for how far the mass runs?
