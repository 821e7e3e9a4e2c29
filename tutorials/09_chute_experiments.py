# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.8
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Tutorial 9 — The chute experiments 87, 97 and 117 (paper §4.3, Figures 9–12)
#
# **Learning objectives**: after this tutorial you will be able to
#
# * run the paper's three laboratory chutes with measured material parameters and no damping;
# * measure a flow's leading and trailing edges, its run-out and its ejected particles;
# * read what the comparison can and cannot show when the chute's dimensions are not in the paper.
#
# **Prerequisites**: tutorials 1 (the hysteretic law with CRs = Re²), 7 (why no damping) and 8 (the
# materials and φm). Physics: a rebound ratio Re measured in the laboratory, and how a 2-D slice
# stands for a 3-D flow.
#
# **Time** (wall time on the project's 2-core VM, measured on 2026-12-15 with the other core busy
# with a background sweep: upper bounds):
# quick version 50 s (33 s of CPU), the three runs' animations included (17 s without them, before
# they were written); full version 10.9 min (the three experiments at the paper's particle numbers,
# without the animations; measured on 2026-12-14, docs/results/tutorials.md).
#
# Savage & Hutter (1991) and Hutter et al. (1995) released granular masses down a 10 cm wide chute:
# an incline (50° or 60°), a curved part and a horizontal run-out. Banton et al. simulated three of
# their experiments with the measured properties of the materials (Tables 3–5) and *no damping*:
#
# | experiment | material | lining | α | δ | CRs = Re² |
# |---|---|---|---|---|---|
# | 87 | vestolen clumps, d/R = 1.2 | drawing paper | 50° | 19° | 0.61² |
# | 97 | vestolen clumps | sandpaper | 50° | 28.5° | 0.54² |
# | 117 | glass discs | drawing paper | 60° | 26° | 0.48² |
#
# The chute's dimensions are not in the paper; ours, and why, are in docs/section4.md.
#
# **How many particles in 2-D?** The experiments had about 50,000 (87), 67,000 (97) and 100,000
# (117) grains in a chute 10 cm wide (Table 3). The paper's 2-D model stands for a slice along the
# middle of the channel: 10 cm holds about 25 vestolen grains (4 mm) or 33 glass beads (3 mm) side by
# side, so a slice one grain thick holds about 50,000 / 25 = 2000 grains for 87 (the paper takes
# 1839), 67,000 / 25 ≈ 2700 for 97 (2740) and 100,000 / 33 ≈ 3000 for 117 (§4.2). The paper's
# Table 5 gives 4042 for 117, a third more than its own estimate, without saying why; we take
# Table 5's numbers (`pydem_edu/scenarios/chute.py`).
#
# Quick version: particles three times the size (nine times fewer), 50 s for the three together
# with their animations.
# `PYDEM_EDU_FULL=1`: the paper's particle numbers (1839, 2740, 4042; four to six minutes each).

# %%
import csv
import os

from pydem_edu.io.files import tutorial_output_directory
from pydem_edu.plot.notebook import animation_of, show_file
from pydem_edu.plot.section4 import edges_comparison
from pydem_edu.runs.chute import run_chute
from pydem_edu.scenarios.chute import LAB_MATERIALS, ChuteScenario

QUICK = os.environ.get("PYDEM_EDU_FULL", "0") != "1"
OUT = tutorial_output_directory()  # $PYDEM_EDU_TUTORIAL_OUT, or tutorial_output/ at the repository root
OUT.mkdir(parents=True, exist_ok=True)

# %%
results = {}
for name in ("exp87", "exp97", "exp117"):
    scenario = ChuteScenario.from_preset(name, **({"particle_scale": 3.0} if QUICK else {}))
    out = OUT / f"09_{name}"
    out.mkdir(exist_ok=True)
    metrics = run_chute(scenario, out, progress=False, vtk=False)  # with its animation (shown below)
    ours = metrics["ours"]
    with (out / "timeseries.csv").open() as handle:
        table = list(csv.DictReader(handle))
    series = {key: [float(row[key]) for row in table] for key in table[0]}
    results[name] = {"metrics": metrics, "series": series, "stop_x": scenario.flat_length, "out": out}
    print(f"{name}: {metrics['bodies']} particles; run-out {ours['runout_m']:.2f} m, deposit {ours['deposit_length_m']:.2f} m, "
          f"front on the flat after {ours['t_flat_s']:.2f} s, at rest after {ours['t_rest_s']:.2f} s; "
          f"ejected (touching nothing while flowing) {100 * ours['flowing_airborne_fraction']:.0f} %"
          + ("; front held by the end stop" if ours["front_at_stop"] else ""))

# %% [markdown]
# What the paper reports, and what to look for in `09_exp*/chute.png` and the figure below:
# experiment 87 reaches the horizontal plane after about 0.6 s and stops after about 1.44 s; 97,
# on sandpaper, runs shorter, with an asymmetric deposit and many ejected particles; 117, glass
# beads on a steeper incline, runs out furthest. Our glass discs roll on along the flat bed (a
# perfect disc loses nothing by rolling) and reach the end of the run-out.
#
# The figure below is drawn like the paper's Figure 10 (leading and trailing edges against time),
# but it has only our numerical edges. The paper's experimental edges (E.F., E.R.) exist only as
# curves in its Figure 10, which we have not digitized, and our chute's dimensions are our own
# choice, so there is nothing experimental to compare with here except the two times the text gives
# for experiment 87 (the vertical lines). The grey dashed line is the end stop of the run-out: a
# front that reaches it is held there, and its run-out is only a lower bound. A front that jumps back
# is the gap rule at work: the few grains ahead have drifted more than 40 diameters from the rest,
# and the front is then the mass's, not theirs. (Each experiment's own
# `09_exp*/edges.png` has no experimental edges either, and does not mark the end stop.)

# %%
figure = edges_comparison(results)
ax = figure.axes[0]
for stop in sorted({result["stop_x"] for result in results.values()}):  # one 3 m run-out in all three
    ax.axhline(stop, color="0.3", lw=1.2, ls="--", label=f"end stop of the run-out (x = {stop:g} m)")
ax.set_title("After the paper's Figure 10: our fronts and rears only (no experimental edges)", fontsize=10)
ax.legend(fontsize=8, ncol=2)
figure.savefig(OUT / "09_edges.png", dpi=110)
print(f"figure: {OUT / '09_edges.png'} (and 09_exp*/chute.png, edges.png)")

# %% [markdown]
# ## The flows: Figures 9, 11 and 12, and animations
#
# Each run above wrote `chute.png`, drawn like the paper's Figures 9, 11 and 12 (the mass at
# successive travel times, each grain coloured by its speed; ours only, the experimental outlines
# are in the paper), and an animation of the whole run (`animation.mp4` when matplotlib finds
# ffmpeg, else `animation.gif`). In a notebook they appear inline; as a script the cell prints
# where they are. Things to look for: 87's mass arriving on the flat and its steep rear; the grains
# 97 throws off its front and tail on the sandpaper; 117's discs rolling on to the end stop.

# %%
for name, result in results.items():
    out = result["out"]
    show_file(out / "chute.png", f"{name}: snapshots (Figure {dict(exp87=9, exp97=11, exp117=12)[name]})")
    show_file(animation_of(out), f"{name}: animation")

# %% [markdown]
# ## Paper and ours
#
# * **The paper's claim** (§4.3 [21]–[23], Figures 9–12): with the measured parameters and no
#   damping, the simulations agree with the experiments: 87 reaches the horizontal plane after about
#   0.6 s and comes to rest after 1.44 s, its deposit asymmetric with a higher rear slope; 97 runs
#   out shorter with a shorter, "strongly asymmetrical" deposit and a "substantial ejection of
#   particles"; 117 runs out furthest, its deposit "more symmetrical". Air resistance on the flow
#   front is "less than 0.1% of the gravity driven force".
# * **Ours**: the quick runs above: 87's front on the flat after 0.46 s, at rest after 1.31 s;
#   run-outs 1.54, 1.07 and 2.99 m (117 held by the end stop); 14 %, 41 % and 51 % of the particles
#   ejected while flowing. At the paper's particle numbers (docs/results/section4.md): 0.45 s and
#   1.32 s; run-outs 1.46, 1.18 and ≥ 3.0 m; deposit skewness +0.06, +0.79 and +0.50; ejected 10 %,
#   41 % and 46 %. Exercise 1: for one vestolen grain at 3.57 m/s drag is 0.232 of its weight.
# * **Status** (docs/section4.md, "Where it stands"): 117 runs out furthest, 97 shorter than 87 with
#   the shorter deposit, 97 ejects more: **hold**; 87's timings: 25 % (on the flat) and 8 % (at
#   rest) early: **not decided**, since the chute's dimensions are ours; 87's higher rear slope:
#   barely (skewness +0.06, where 97's is +0.79); 117's deposit the most symmetric: **does not
#   hold** (its discs roll on in a thin tongue); air negligible: **does not hold** for one grain by
#   our estimate (Exercise 1), **not decided** for the flow front the paper means (a grain inside a
#   dense front is shielded by its neighbours, and a model without air cannot say by how much).
# * **Why**: the paper gives no dimensions of the chute (our incline length, curve radius and gate
#   position are choices fitted to a point-mass estimate, docs/section4.md); perfect discs roll on a
#   flat bed without losing energy, and the paper uses no rolling resistance; CRd is not in the
#   paper either (ours: 0.85 for glass, 0.37 for vestolen).
# * **Test it**: the chute's geometry. Run 87 with the gate further up the incline or a wider curve,
#   `ChuteScenario.from_preset("exp87", particle_scale=3.0, gate_distance=0.9)` or `arc_radius=0.4`,
#   through `run_chute` as above (about ten seconds): how far do t_flat and t_rest move, and do the
#   orderings between the experiments survive?

# %% [markdown]
# ## Exercises
#
# Answers, with the numbers we worked out: `tutorials/answers/09_chute_experiments.md` (in the
# documentation site: Tutorials, Answers).
#
# **Exercise 1 — is air negligible?** The model has no air. Estimate the drag on one bead at the
# chute's speeds, as a sphere of the material's radius and density with the drag coefficient of a
# sphere (C_d ≈ 0.47 at Reynolds numbers of a few hundred), against its weight:
# F_d / W = 3 ρ_air C_d v² / (8 ρ r g), and the terminal speed v_t = √(8 ρ r g / (3 ρ_air C_d)).
# Take v from the drop of the gate to the run-out (about `DROP` m). The checkpoint: drag is more
# than 1 % of the weight for both materials, and more for the lighter vestolen. Which of the
# paper's comparisons (timings, run-out) would air change first?

# %%
AIR_DENSITY, DRAG_COEFFICIENT, G, DROP = 1.2, 0.47, 9.81, 0.65  # kg/m^3, -, m/s^2, m
speed = (2.0 * G * DROP) ** 0.5
drag_over_weight, terminal = {}, {}
for name in ("vestolen", "glass"):
    material = LAB_MATERIALS[name]
    radius = max(r for _, _, r in material.shape.discs)
    drag_over_weight[name] = 3.0 * AIR_DENSITY * DRAG_COEFFICIENT * speed**2 / (8.0 * material.density * radius * G)
    terminal[name] = (8.0 * material.density * radius * G / (3.0 * AIR_DENSITY * DRAG_COEFFICIENT)) ** 0.5
    print(f"{name:8s} at {speed:.2f} m/s: drag / weight = {drag_over_weight[name]:.3f}, terminal speed "
          f"{terminal[name]:.1f} m/s")
assert 0.01 < drag_over_weight["glass"] < drag_over_weight["vestolen"]
