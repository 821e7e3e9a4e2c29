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
# # Tutorial 5 — Friction (paper §3.3, models 3–12, Figures 6 and 7)
#
# **Learning objectives**: after this tutorial you will be able to
#
# * run a friction sweep and read two measures of runout apart: the front (L, F) and the centre of
#   mass (G);
# * compare the travel angle G with the friction angle, and know why a sliding block would give
#   G = δ exactly;
# * see which of the two friction angles, φm or δ, controls the flow;
# * correct Heim's line for the curve at the foot of the slope, and tell a trend from the scatter
#   of one packing (the exercises).
#
# **Prerequisites**: tutorials 2 (rolling against sliding) and 4 (the avalanche, its front and the
# shared runs of the full versions). Physics: Coulomb friction on an incline, and the work friction
# does along a path.
#
# **Time** (wall time on the project's 2-core VM, measured on 2026-12-15 with the other core busy
# with a background sweep: upper bounds):
# quick version about 10 s, the exercises included; full version 40 min (models 4–12 and 8b, two
# at a time, with model 3 reused from tutorial 4; measured on 2026-12-14, docs/results/tutorials.md).
#
# Models 3 to 9 (and 8b) raise the interparticle friction φm and the bed friction δ together, from
# 25° to 35°. Models 10 and 11 raise φm alone (30° and 35°, with δ = 25°); model 12 has φm = 35° and
# δ = 30°. What the paper finds (§3.3, Figures 6 and 7):
#
# * The flow changes character. At 25° (model 3) the C-type pairs are entangled and slide as a
#   dense layer about 3 m thick at a nearly constant velocity. More friction slows the grains at
#   the bed, so the velocity varies more across the flow (from 10 m/s to more than 60 m/s at 35°),
#   the flow becomes less dense and more than 15 m thick: a dilute, sheared flow. The coordination
#   number ζ (contacts per particle, a measure of the flow's density) and the mean velocity V_m fall
#   until about 29° and then stay level (ζ = 0.2, V_m = 43 m/s).
# * The centre of mass stops only a little higher: the travel angle G rises slightly (31.9° to
#   34.8°).
# * The runout does *not* fall with friction, it rises: the spread of the velocities spreads the
#   deposit (σ from 59 m to more than 90 m), so its front reaches further: L grows, not smoothly
#   (842 m at 25°, 988 m at 32.5°, 870 m at 35°), and the Fahrböschung F = atan(H/L) falls (23.5° at
#   25°, 20.3° at 32.5°). More friction, a longer runout: the front and the centre of mass tell
#   different stories.
# * Models 10 and 11 (more φm, same δ = 25°) come out close to model 3, and model 12 (δ = 30°) close
#   to model 8 (φm = δ = 30°): the bed friction δ sets the flow, φm hardly matters.
#
# Quick version (the default): the same friction sweep in `small_avalanche` (C-type pairs, a second
# or two per friction angle). `PYDEM_EDU_FULL=1` runs the paper's models 3–12 and 8b through
# `pydem-edu table2` (40 minutes on two cores, measured) and draws Figure 7 and the flows of Figure 6
# from them; finished runs in `PYDEM_EDU_RUNS` are reused (tutorial 4 explains).

# %%
import math
import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from scipy.integrate import solve_ivp

from contact_laws import ContactModel, Coulomb, HystereticCR
from pydem_edu import Clump, Material, Simulation, slope_arc_flat
from pydem_edu.io.files import tutorial_output_directory
from pydem_edu.plot.notebook import animation_of, show_file
from pydem_edu.scenarios import at_rest, follow_to_rest, small_avalanche

QUICK = os.environ.get("PYDEM_EDU_FULL", "0") != "1"
OUT = tutorial_output_directory()  # $PYDEM_EDU_TUTORIAL_OUT, or tutorial_output/ at the repository root
OUT.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## φm = δ from 20° to 35°
#
# For each angle, the centre of the mass at rest, the front, and the work friction did. The
# travel angle G of the centre of mass (as in Table 2) is atan(drop / run) of the centre's path.
#
# The right-hand panel draws the line G = friction angle for reference. It is the sliding block
# behind Heim's ratio H/L: a rigid block sliding against a Coulomb friction coefficient tan δ loses
# tan δ · m g cos θ per metre of path on a slope of angle θ, that is tan δ · m g per metre of
# *horizontal* travel, whatever θ. It comes to rest when all the potential energy it lost has gone
# into friction, m g H_G = tan δ · m g L_G for a drop H_G over a horizontal distance L_G, so
# tan G = H_G / L_G = tan δ: for a block sliding from rest to rest, the travel angle of its centre
# of mass equals the friction angle (neglecting the extra normal force, and friction, on the curved
# part). Put geometrically (Heim's energy line): draw from the block's starting point a line
# dipping at the friction angle δ; the block stops where that line meets the ground, whatever the
# shape of the path in between. This is why G, the travel angle of the centre of mass, is the angle
# to set against the friction angle: a mass that lost its energy as a sliding block does would have
# G = δ, and more friction would mean a steeper line and a nearer stop. The front is not bound by
# it: L and F measure the mass's leading grains, which the spreading of the mass carries beyond its
# centre. A granular mass whose centre of mass has G below the line ran further than a sliding
# block would; above it, less (the paper's G is above δ at 25° and below it at 35°: it rises by
# 3° while δ rises by 10°).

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
        stop = "at rest after" if at_rest(sim, speed=0.1) else "still moving at the limit of"
        print(f"phi_m = delta = {angle:4.1f} deg: centre {rows[-1]['centre']:5.1f} m, front {rows[-1]['front']:5.1f} m, "
              f"G = {travel:4.1f} deg, {stop} {rows[-1]['time']:4.1f} s")
else:
    from pydem_edu.io.runs import load_avalanche_run
    from pydem_edu.runs.table2 import run_table2
    from pydem_edu.scenarios.banton2009 import TABLE2

    # shared with tutorials 4 and 6: a model one of them finished is reused (see tutorial 4)
    RUNS = Path(os.environ.get("PYDEM_EDU_RUNS", OUT / "paper_runs"))
    names = [f"model{k}" for k in range(3, 13)] + ["model8b"]
    run_table2(OUT / "05_table2", models=names, runs_dir=RUNS, reuse=True, animation=True)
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
# Read the figure against the paper's Figure 7, and keep the front and the centre of mass apart: the
# paper's L and F measure the front, its G the centre of mass. In our runs of this small avalanche
# (one packing, 30 pairs; the quick run of 2026-12-15, after the start-up fix) neither follows the
# paper. The front falls with friction, from about 31 m at 20° and 25° to 27 m at 30° and 25 m at
# 35°, where the paper's front runs further. The centre stops higher from 20° to 25° (G rises from
# 25.5° to 27.7°), as the paper's does, but then runs further again at 30° and 35° (G falls to
# 25.3° at 35°, well below the friction angle: further than a sliding block would go), where the
# paper's centre stops a little higher with every degree. All four runs come to rest within the
# 30 s limit (the printout says so), so this is where the mass stays, not a snapshot of a mass
# still creeping. With so few particles one realization cannot tell a trend from scatter: add
# `seed=` values to `small_avalanche` (or run `pydem-edu sweep` over `seed`) and look at the spread,
# or run the full version, whose models 3-9 at paper scale are in docs/results/table2.md.
#
# At paper scale two of the paper's three findings come out; the rise of L is not resolved, at
# either stiffness we measured. The numbers are the means ± standard deviations of Table 2's ensemble
# (docs/results/table2_ensemble.md: five packings per model, run on 2026-12-18/19 at 3e8 N/m, after
# the engine corrections and the start-up fix; docs/section3.md tests the statements on them); the
# single runs of 2026-12-14 behind the full version's figures in docs/results/tutorials.md, at
# 6e8 N/m and before those corrections, are in brackets.
#
# - V_m falls with friction, from 46.5 ± 0.18 m/s at 25° through 45.5 ± 0.22 and 43.8 ± 0.66 m/s
#   to 41.3 ± 0.85 m/s at 28°, and then stays level (42.2 ± 0.56, 42.3 ± 0.73, 42.0 ± 1.4 and
#   43.1 ± 0.96 m/s at 29°, 30°, 32.5° and 35°; paper 47.5 falling to 43) [46.8 to 42.2 m/s at 29°,
#   then 42.3]; G rises slightly, from 33.1 ± 0.072° at 25° to 34.9 ± 0.24° at 32.5° and
#   34.9 ± 0.13° at 35° (paper 31.9° to 34.8°) [33.2° to 34.7°], a slope of 0.15 ± 0.02 degree per
#   degree of friction, 0.6 of the paper's 0.24 ± 0.04.
# - The basal friction δ sets the flow, φm hardly does: with δ = 25° (models 3, 10 and 11, φm = 25°,
#   30° and 35°) V_m = 46.5 ± 0.18, 46.4 ± 0.4 and 46.6 ± 0.23 m/s and G = 33.1° in all three;
#   with φm = 35° and δ = 30° (model 12) V_m = 42.7 ± 1.3 m/s and G = 34.3 ± 0.37°, close to
#   model 8 (φm = δ = 30°: 42.3 ± 0.73 m/s, 34.5 ± 0.15°), as the paper finds. In the runs of
#   2026-12-14 the pairs slid at δ = 25° (models 3 and 11) as one dense plug about 3 m thick and
#   left the same thick deposit; at δ = 30° and 35° (models 12 and 9) the flow was 20 m thick and
#   sheared, from 15–20 m/s at the bed to 55–60 m/s at its top, as in the paper's Figure 6b, and
#   the deposit began higher, on the arc.
# - L does not resolve a rise with friction: L = 884 ± 31, 849 ± 65, 935 ± 91, 920 ± 85,
#   915 ± 64, 939 ± 57, 881 ± 77 and 906 ± 74 m from 25° to 35° (paper 842 to 988 and back to
#   870), a least-squares slope of 1.7 ± 3.5 m per degree over the 40 runs: not resolved (the
#   paper's own eight values give 4.6 ± 5.7, not resolved either). At 6e8 N/m the same ensemble
#   gave 4.4 ± 2.9 m per degree, not resolved (docs/results/table2_stiffness/ensemble_6e8.md).
#   [The single runs jumped by up to 100 m between neighbouring angles: 843 m at 28°, between 938 m at 27° and 947 m at 29°.] The
#   front is a few grains thrown ahead, and one realization of it scatters by tens of metres. σ
#   rises as the paper's does, from 62.6 ± 3.3 m at 25° to 97.4 ± 6.4 m at 35° (paper 58.9 to
#   92.9). Our coordination number ζ falls from 0.581 ± 0.4 at 25° to 0.0689 ± 0.037 at 35°, one
#   and a half to four times below the paper's 2.4 to 0.1 [0.02–0.16].
#
# In the full version's flows figure (`05_friction_flows.png`), as in tutorial 4, the L of the
# legend is measured from the box's upslope corner (x = −383.2 m), while the x axis starts at the
# foot of the arc.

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
    right.plot(a, a, color="0.6", lw=1, label="G = friction angle (a block sliding to rest)")
    right.set_xlabel("phi_m = delta [deg]")
    right.set_ylabel("G [deg]")
    right.legend(fontsize=8)
    figure.savefig(OUT / "05_friction.png", dpi=110)
    print(f"figure: {OUT / '05_friction.png'}")
else:
    from pydem_edu.plot.section3 import compare_runs_figure, friction_sweep_figure

    figure = friction_sweep_figure(rows, title="Figure 7 at paper scale: C-type pairs, phi_m = delta, CRd = CRs = 1")
    figure.savefig(OUT / "05_friction.png", dpi=110)
    shown = {"model 3: phi_m = delta = 25": "model3", "model 6: phi_m = delta = 28": "model6",
             "model 9: phi_m = delta = 35": "model9", "model 11: phi_m = 35, delta = 25": "model11",
             "model 12: phi_m = 35, delta = 30": "model12"}
    figure = compare_runs_figure({label: runs[name] for label, name in shown.items()},
                                 title="Friction, paper scale: the models of Figures 4c and 6a-d; "
                                       "L in the legend from the box's upslope corner, x from the foot of the arc")
    figure.savefig(OUT / "05_friction_flows.png", dpi=110)
    print(f"figures: {OUT / '05_friction.png'} (Figure 7), {OUT / '05_friction_flows.png'} (Figure 6); "
          f"each model's own snapshots in {RUNS}")

# %% [markdown]
# ## The flows: Figures 4c and 6a–d, and animations
#
# Each paper-scale run writes `avalanche.png`, drawn like the paper's Figures 4 and 6: three
# snapshots of the mass, the velocity vectors in the 20 m window at t_s ≈ 15 s, and the window's
# velocity profile. The full version shows it for the models of Figures 4c and 6a–d (3, 6, 9, 11
# and 12), with each run's animation (this tutorial's runs write one; runs reused from an earlier
# `pydem-edu table2` without `--animation` have none: tutorial 4 explains). In a notebook the files appear inline; as
# a script the cell prints where they are. The quick version's small avalanches write no files.

# %%
if QUICK:
    print("quick version: the small avalanches write no files (PYDEM_EDU_FULL=1 shows each model's avalanche.png)")
else:
    for label, name in shown.items():
        show_file(runs[name].directory / "avalanche.png", f"{label}: snapshots and the window's velocity vectors")
        show_file(animation_of(runs[name].directory), f"{label}: animation")

# %% [markdown]
# ## Paper and ours
#
# * **The paper's claim** (§3.3 [14]–[15], Figures 6–7, Table 2 models 3–12): ζ and V_m fall with
#   φm = δ until about 29° and then stay level (ζ = 0.2, V_m = 43 m/s); "friction angles have little
#   influence on the position of the center of mass" (G rises slightly, 31.9° to 34.8°), while the
#   spreading grows (σ from 59 m to more than 90 m) and F falls; models 10–12 show "the prominent
#   role of the basal friction δ and the limited influence of interparticle friction". §3.5 [17]
#   counts δ among the three prominent parameters.
# * **Ours**: in the small avalanche above G = 25.5°, 27.7°, 27.5° and 25.3° at 20°, 25°, 30° and 35°
#   and the front falls from 31.6 m at 25° to 25.0 m at 35°; over three packings (Exercise 2) the mean G rises by
#   3.53° from 20° to 35°, against a standard error of 2.11°. At paper scale
#   (docs/results/table2_ensemble.md, five packings at 3e8 N/m, mean ± sd): G = 33.1 ± 0.072° at
#   25° to 34.9 ± 0.13° at 35°; V_m = 46.5 ± 0.18 m/s at 25°, 41.3–43.1 m/s from 28° on;
#   σ = 62.6 ± 3.3 m to 97.4 ± 6.4 m; L between 849 ± 65 m (26°) and 939 ± 57 m (30°), with no
#   resolved trend (1.7 ± 3.5 m/deg); models 10 and 11 (δ = 25°) like model 3,
#   model 12 (δ = 30°) like model 8.
# * **Status** (docs/results/table2_ensemble.md, statement (a); docs/section3.md, "Where it
#   stands"): G rises with φm = δ: **holds** (0.15 ± 0.02 °/deg, 0.6 of the paper's 0.24 ± 0.04);
#   V_m falls until about 28° and then levels off: **holds**; L rises with friction: **not
#   decided** (1.7 ± 3.5 m/deg at 3e8 N/m, 4.4 ± 2.9 at 6e8; the paper's own values give
#   4.6 ± 5.7, which would not decide it either); δ, not φm, sets the flow: **holds** on V_m and G
#   (model 12's L, 932 ± 96 m, is 9 % short of the paper's 1029 m, within 10 %); ζ falls, but one
#   and a half to four times below the paper's. In the small avalanche the rise of G is
#   not resolved with three packings (3.53° against a standard error of 2.11°: below the two
#   standard errors the ensemble asks for).
# * **Why**: for the shallow slope of G (0.6 of the paper's) and the low ζ, docs/section3.md lists
#   candidates. The stiffness is not it: 3e8 N/m and 6e8 N/m give about the same slope of G (0.147 ± 0.017 and
#   0.123 ± 0.016 °/deg) and a low ζ at both (docs/results/table2_stiffness/ensemble_6e8.md); PFC2D's
#   contact detection, any damping it applied and the window's definition of ζ are not measured
#   yet. For L, the paper's values are single realizations, and ours scatter by 31–96 m (one sd)
#   from one packing to the next: differences of 10 % between its models are within one
#   realization's scatter. The small avalanche has 30 pairs in three layers: a thin flow, with
#   little room for the velocity gradient that friction builds.
# * **Test it**: Exercise 2 with more packings, `SEEDS = tuple(range(1, 9))` (a second or two per
#   run): does the rise of G in the small avalanche come out beyond two standard errors, as it does
#   at paper scale?

# %% [markdown]
# ## Exercises
#
# Each exercise is a thing to change and a checkpoint: the cell's `assert` holds for the values
# given, and must still hold for yours. Answers, with the numbers we measured:
# `tutorials/answers/05_friction.md` (in the documentation site: Tutorials, Answers).
#
# **Exercise 1 — a sliding block on the avalanche's path.** Heim's line says that a block sliding
# from rest to rest has a travel angle G = δ, so that its centre travels H / tan δ for a drop H.
# Test it with a rigid block, a clump of five overlapping discs in a row (1.8 m long, 0.6 m thick:
# it can neither roll nor tip), released at rest on the small avalanche's profile (the 45° slope,
# the arc of radius 6 m, the flat). Heim's line leaves out the arc: there the bed turns the block's
# path and pushes on it with m v²/r on top of the weight's share m g cos θ, and friction takes
# tan δ of that push too. Put it in and the energy balance of a point block along the path of its
# centre gives, on the arc (local slope θ, r = 6 m − 0.3 m the radius of the centre's path),
# d(v²)/ds = 2 g sin θ − 2 tan δ (g cos θ + v²/r), which the cell integrates; on the slope and the
# flat v² changes at the constant rates 2 g (sin α − cos α tan δ) and −2 g tan δ. Change `DELTA`
# (up to 35°: with more the block stops on the arc), `ARC_RADIUS` (from 5 m, well above the
# block's length, to about 20 m: the arc must fit below the release point) and `RELEASE_HEIGHT`.
# The checkpoint: the block's centre travels within 3 % of the point block's distance, and less
# far than Heim's line says. The 3 % are for what the point block leaves out: the block is 1.8 m
# long, so its discs meet the arc one after the other, and it turns by 45° on the way. Does a
# gentler arc (a larger radius) bring the block closer to Heim's line?

# %%
DELTA, ARC_RADIUS, RELEASE_HEIGHT = 25.0, 6.0, 17.0  # [deg], [m], and [m]: the bed's height under the block's centre
SLOPE, HALF, g = 45.0, 0.3, 9.81  # the small avalanche's slope [deg]; the block's half thickness [m]; gravity [m/s^2]


def sliding_block(delta_deg: float, arc_radius: float, release_height: float) -> tuple[float, float, float]:
    """Release the five-disc block at rest on the slope, the bed under its centre at ``release_height`` [m], and
    run it to rest: (drop [m], horizontal travel [m] of its centre, how far it turned [deg])."""
    alpha = math.radians(SLOPE)
    bed = Material(kn=1.5e8, ks=1.5e8, friction_deg=delta_deg)
    walls = slope_arc_flat(SLOPE, release_height + 5.0, arc_radius, 200.0, bed)
    down, up = np.array([math.cos(alpha), -math.sin(alpha)]), np.array([math.sin(alpha), math.cos(alpha)])
    tangent = np.array([-arc_radius * math.sin(alpha), arc_radius * (1.0 - math.cos(alpha))])  # slope meets arc
    on_bed = tangent + (tangent[1] - release_height) / math.sin(alpha) * down  # the bed point under the centre
    block = Clump([(x, 0.0, HALF) for x in (-0.6, -0.3, 0.0, 0.3, 0.6)],
                  Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=delta_deg),
                  position=tuple(on_bed + 1.0005 * HALF * up), angle=-alpha)
    model = ContactModel(HystereticCR(CR=0.5), Coulomb())
    sim = Simulation([block], walls, particle_model=model, wall_model=model)
    start = sim.bodies.position[0].copy()
    sim.run(until=lambda s: s.time > 1.0 and float(np.hypot(*s.bodies.velocity[0])) < 1e-3,
            check_every=round(0.1 / sim.dt), max_duration=60.0)
    end = sim.bodies.position[0]
    return float(start[1] - end[1]), float(end[0] - start[0]), math.degrees(sim.bodies.angle[0]) + SLOPE


def point_block_travel(drop: float, delta_deg: float, arc_radius: float) -> float:
    """Horizontal travel [m] of a point block whose centre, HALF above the bed, drops ``drop`` [m] from rest to
    rest along the slope, the arc (with the push m v^2 / r) and the flat."""
    alpha, mu, r = math.radians(SLOPE), math.tan(math.radians(delta_deg)), arc_radius - HALF
    on_slope = (drop - r * (1.0 - math.cos(alpha))) / math.sin(alpha)  # path length on the slope [m]
    v2_arc = 2.0 * g * on_slope * (math.sin(alpha) - mu * math.cos(alpha))  # v^2 where the arc begins
    # on the arc, ds = -r dtheta as the local slope theta falls from alpha to 0
    arc = solve_ivp(lambda theta, v2: 2.0 * mu * v2 - 2.0 * r * g * (math.sin(theta) - mu * math.cos(theta)),
                    (alpha, 0.0), [v2_arc], rtol=1e-10)
    v2_foot = float(arc.y[0, -1])
    if v2_foot < 0.0:
        raise ValueError(f"with delta = {delta_deg} deg the point block stops on the arc: choose a smaller delta")
    return on_slope * math.cos(alpha) + r * math.sin(alpha) + v2_foot / (2.0 * g * mu)


drop, travel, turned = sliding_block(DELTA, ARC_RADIUS, RELEASE_HEIGHT)
point, heim = point_block_travel(drop, DELTA, ARC_RADIUS), drop / math.tan(math.radians(DELTA))
print(f"delta = {DELTA} deg, arc radius {ARC_RADIUS} m: the block's centre dropped {drop:.2f} m and travelled "
      f"{travel:.2f} m (G = {math.degrees(math.atan2(drop, travel)):.1f} deg; it turned by {turned:.1f} deg); "
      f"point block {point:.2f} m (G = {math.degrees(math.atan2(drop, point)):.1f} deg), "
      f"Heim's line {heim:.2f} m (G = delta)")
assert abs(travel - point) < 0.03 * point and travel < heim

# %% [markdown]
# **Exercise 2 — one packing or a trend, and the mass against the block.** The quick sweep above
# is one packing per angle. Run the ends of the sweep, 20° and 35°, for several packings (`SEEDS`)
# and average the travel angle G of the centre of mass; then set each mean against the G of
# Exercise 1's block released from the height at which the mass's centre starts. The checkpoint:
# the mean G at 35° is above the mean at 20° by more than the standard error of that difference
# (√(s₂₀² + s₃₅²) / √n for n seeds and standard deviations s over the seeds: the scatter from one
# packing to the next), and at both angles the mass's mean G is below the block's, that is, the
# mass's centre runs further than a sliding block would on the same path. Each run takes a second
# or two; use at least three seeds. How far below the block is the mass at 20°, and at 35°?

# %%
SEEDS, ENDS = (1, 2, 3), (20.0, 35.0)
travel_angle, block_angle = {}, {}
for angle in ENDS:
    values, heights = [], []
    for seed in SEEDS:
        sim = small_avalanche(n_rows=3, n_columns=10, particle_type="C", particle_friction_deg=angle,
                              bed_friction_deg=angle, CRd=1.0, CRs=1.0, seed=seed)
        start = np.average(sim.bodies.position, axis=0, weights=sim.bodies.mass)
        follow_to_rest(sim, max_time=30.0)
        end = np.average(sim.bodies.position, axis=0, weights=sim.bodies.mass)
        values.append(math.degrees(math.atan2(start[1] - end[1], end[0] - start[0])))
        heights.append(start[1])
    travel_angle[angle] = np.array(values)
    # the block's centre starts as high as the mass's: the bed under it HALF cos(45 deg) lower
    block_drop, block_travel, _ = sliding_block(angle, 6.0, float(np.mean(heights)) - HALF * math.cos(math.radians(SLOPE)))
    block_angle[angle] = math.degrees(math.atan2(block_drop, block_travel))
    print(f"phi_m = delta = {angle:4.1f} deg: G of the mass " + ", ".join(f"{v:4.1f}" for v in values)
          + f" deg (seeds {SEEDS}), mean {np.mean(values):4.1f}; the sliding block's G {block_angle[angle]:4.1f} deg")
low, high = (travel_angle[a] for a in ENDS)
standard_error = math.sqrt((np.var(low, ddof=1) + np.var(high, ddof=1)) / len(SEEDS))
print(f"mean G rises by {np.mean(high) - np.mean(low):.2f} deg from {ENDS[0]} to {ENDS[1]} deg "
      f"(standard error {standard_error:.2f} deg)")
assert np.mean(high) - np.mean(low) > standard_error
assert all(np.mean(travel_angle[a]) < block_angle[a] for a in ENDS)

# %% [markdown]
# **Try it**: keep δ = 25° and raise φm alone (as models 10 and 11 do; model 12 raises δ to 30° as
# well): does the bed or the grains' friction matter more for how far the mass runs? In the quick
# version, `small_avalanche(..., particle_friction_deg=35, bed_friction_deg=25)`.
