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
# # Tutorial 6 — Restitution (paper §3.4, models 13–15, Figure 8)
#
# **Learning objectives**: after this tutorial you will be able to
#
# * lower the coefficients of rebound with the bed (CRs) and between grains (CRd) one at a time;
# * follow where the energy goes with the ledger: friction against normal impacts;
# * see why a lasting contact dissipates nothing through eqs 8–9, and what that means for a dense
#   flow;
# * see how an unstated detail, the normal force that limits sliding in eq 6, decides whether the
#   paper's restitution results come out at paper scale;
# * check that the time step resolves an impact's CR, and work out how much of a grazing impact's
#   energy restitution can take (the exercises).
#
# **Prerequisites**: tutorials 1 (the hysteretic law, eqs 8–10) and 4 (the avalanche and the shared
# runs of the full versions). Physics: an impact's velocity split into its normal and tangential
# parts.
#
# **Time** (wall time on the project's 2-core VM, measured on 2026-12-15 with the other core busy
# with a background sweep: upper bounds):
# quick version 16 s with its four animations, the exercises included (measured with nothing else
# running); full version 9.2 min (models 13–15, two at a time,
# with model 3 reused from tutorial 4; measured on 2026-12-14, docs/results/tutorials.md).
#
# Models 13, 14 and 15 lower the coefficients of rebound from 1 to 0.2: between particles (CRd,
# model 13), with the bed (CRs, model 14), or both (model 15). The paper (§3.5): a low CRs shortens
# the flow more than raising δ does, and CRd matters mainly when CRs < 1, where the grains can no
# longer bounce off the bed and their collisions with each other take the energy (model 15 runs
# shortest, L = 538 m against 842 m for model 3).
#
# Quick version: the same four combinations in `small_avalanche` (C-type pairs).
# `PYDEM_EDU_FULL=1` runs the paper's models 3, 13, 14 and 15 (`pydem-edu table2`, two at a time,
# 4–10 minutes each on one core) and compares them; finished runs in `PYDEM_EDU_RUNS` are
# reused (tutorial 4 explains; in the full figure, too, the legend's L is measured from the box's
# upslope corner and the x axis from the foot of the arc).

# %%
import math
import os
import warnings
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from contact_laws import ContactModel, Coulomb, HystereticCR
from pydem_edu import Disc, Material, Segment, Simulation
from pydem_edu.bodies.shapes import ParticleShape
from pydem_edu.errors import AccuracyWarning
from pydem_edu.io.files import tutorial_output_directory
from pydem_edu.measure.impacts import normal_impact
from pydem_edu.plot import draw_discs, draw_walls
from pydem_edu.plot.animation import write_animation
from pydem_edu.plot.notebook import animation_of, show_file
from pydem_edu.scenarios import at_rest, follow_to_rest, small_avalanche

QUICK = os.environ.get("PYDEM_EDU_FULL", "0") != "1"
OUT = tutorial_output_directory()  # $PYDEM_EDU_TUTORIAL_OUT, or tutorial_output/ at the repository root
OUT.mkdir(parents=True, exist_ok=True)

CASES = {"model 3: CRd = 1, CRs = 1": (1.0, 1.0), "model 13: CRd = 0.2, CRs = 1": (0.2, 1.0),
         "model 14: CRd = 1, CRs = 0.2": (1.0, 0.2), "model 15: CRd = 0.2, CRs = 0.2": (0.2, 0.2)}
MODELS = dict(zip(CASES, ("model3", "model13", "model14", "model15"), strict=True))  # the full version's runs

# %%
if QUICK:
    runs = {}
    for name, (crd, crs) in CASES.items():
        sim = small_avalanche(n_rows=3, n_columns=10, particle_type="C", CRd=crd, CRs=crs)
        series = follow_to_rest(sim, max_time=30.0, frame_interval=0.4)  # frames every 0.4 s, for the animations
        ledger = sim.energy
        runs[name] = (series, sim)
        stop = "at rest after" if at_rest(sim, speed=0.1) else "still moving at the limit of"
        print(f"{name:32s} centre {series['centre'][-1]:5.1f} m, front {series['front'][-1]:5.1f} m, {stop} "
              f"{series['time'][-1]:4.1f} s; dissipated by friction {ledger.dissipated_friction / 1e6:5.2f} MJ, "
              f"in normal impacts {ledger.dissipated_normal / 1e6:5.2f} MJ")
else:
    from pydem_edu.io.runs import load_avalanche_run
    from pydem_edu.runs.table2 import run_table2

    # shared with tutorials 4 and 5: a model one of them finished is reused (see tutorial 4)
    RUNS = Path(os.environ.get("PYDEM_EDU_RUNS", OUT / "paper_runs"))
    run_table2(OUT / "06_table2", models=list(MODELS.values()), runs_dir=RUNS, reuse=True, animation=True)
    runs = {label: load_avalanche_run(RUNS / model) for label, model in MODELS.items()}
    for name, run in runs.items():
        ours, paper, ledger = run.metrics["ours"], run.metrics["paper"], run.series
        print(f"{name:32s} L = {ours['L']:4.0f} m (paper {paper['L']:4.0f}), G = {ours['G']:4.1f} deg "
              f"(paper {paper['G']:4.1f}), V_m = {ours['V_m']:4.1f} m/s (paper {paper['V_m']:4.1f}); dissipated by "
              f"friction {ledger['dissipated_friction_J'][-1] / 1e9:4.2f} GJ/m, in normal impacts "
              f"{ledger['dissipated_normal_J'][-1] / 1e9:4.2f} GJ/m")

# %% [markdown]
# Where the energy goes tells the story: with CR = 1 only friction dissipates; lowering CRs makes
# every impact on the bed lose 80 % of its normal energy, the mass stays in contact with the bed and
# friction acts on it all the time; lowering CRd as well removes the agitation between grains.
# In these small runs models 14 and 15 nearly coincide (the centre of the mass stops at 7.3 m in
# both): once the bed takes the energy, the grains' own rebound has little left to act on. The
# paper's model 15 runs much shorter than its model 14, and at paper scale ours does too (below):
# three layers of pairs do not build the velocity gradient across the flow that, the paper says,
# gives CRd energetic impacts to act on.
#
# At paper scale the paper's restitution results come out, on the means of Table 2's ensemble
# (docs/results/table2_ensemble.md: five packings per model, run on 2026-12-18/19 at 3e8 N/m;
# mean ± standard deviation): L = 884 ± 31, 713 ± 21, 834 ± 43 and 561 ± 39 m for models 3, 13, 14
# and 15 (paper 842, 714, 791, 538); G = 33.1 ± 0.072°, 33.1 ± 0.016°, 38 ± 0.11° and 42.5 ± 0.19°
# (paper 31.9°, 31.9°, 38°, 42.6°); V_m = 46.5 ± 0.18, 46 ± 0.34, 40.1 ± 0.58 and 36 ± 1.5 m/s
# (paper 47.5, 47.2, 38.8, 33.3). A low CRd alone (model 13) leaves the centre of mass where
# model 3 puts it and shortens the front; a low CRs (model 14) slows the grains at the bed and
# stops the centre higher; both (model 15) give the shortest, most compact deposit.
#
# It was not always so, and why is a lesson in what a paper leaves unsaid. The single runs of
# 2026-12-14 behind the full version's figure in docs/results/tutorials.md gave four deposits on
# top of each other (G = 33.2° in all four) and V_m = 46.6 m/s at CRs = 0.2: the C-type mass slid
# down as one dense layer, 3 m thick, in lasting contact with the bed and between its pairs. A
# lasting contact is not an impact: the hysteretic law (eqs 8–9) takes energy only when an overlap
# is loaded and unloaded (Exercise 3), so with CRs = 0.2 the impacts with the bed dissipated only
# 0.07 GJ per metre of thickness, against 8.7 GJ/m by friction, and the low coefficients removed
# little more than the spray of grains bouncing ahead of the mass (L fell from 804 m to
# 676–704 m). What changed since is which normal force limits sliding in eq 6 (docs/paper-notes.md,
# rebound law). PFC2D imposed eqs 8–9 by adding external forces to its contacts, which still
# held their elastic force K_n U_n; if its Coulomb test used that force, a contact with CR = 0.2
# that has begun to unload resists sliding with the elastic force, up to 1/CR = 5 times the force
# the grains feel: for a grain that has bounced on the bed, a friction coefficient of up to
# tan δ / CRs = 2.3 instead of tan 25° = 0.47. The section 3 scenarios now take that reading
# (`slip_limit_force="elastic"`), and with it the bed holds back the grains of models 14 and 15.
# The runs of 2026-12-14 had the other reading, `"applied"` (the force the grains feel), which is
# the contact model's default and the one the quick version above uses; the engine corrections of
# 2026-12-15 alone did not bring the effect back (with the applied reading the corrected engine
# still gave V_m ≈ 47 m/s in models 3, 13, 14 and 15 alike: docs/section3.md).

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
    figure.savefig(OUT / "06_restitution.png", dpi=110)
    print(f"figure: {OUT / '06_restitution.png'}")
else:
    from pydem_edu.plot.section3 import compare_runs_figure

    figure = compare_runs_figure(runs, title="Restitution, paper scale: models 3, 13, 14, 15 (Figure 8); "
                                 "L in the legend from the box's upslope corner, x from the foot of the arc")
    figure.savefig(OUT / "06_restitution.png", dpi=110)
    print(f"figure: {OUT / '06_restitution.png'}; each model's own figures (snapshots as in Figure 8) in {RUNS}")

# %% [markdown]
# ## The flows: Figures 4c and 8, and animations
#
# Each paper-scale run writes `avalanche.png`, drawn like the paper's Figure 8: three snapshots of
# the mass, the velocity vectors in the 20 m window at t_s ≈ 15 s, and the window's velocity
# profile. The full version shows it for models 3, 13, 14 and 15, with each run's animation (this
# tutorial's runs write one; runs reused from an earlier `pydem-edu table2` without `--animation`
# have none: tutorial 4 explains). In a notebook the files appear inline; as a script the cell
# prints where they are. The quick version animates its four small avalanches.

# %%
if QUICK:
    for number, (name, (series, sim)) in enumerate(runs.items()):
        path = write_animation(OUT / f"06_flow_{number}", series["frame_time"], list(series["frame_centres"]),
                               sim.discs.radius, list(series["frame_speeds"]), sim.walls, title=name)
        show_file(path, f"{name}: animation (discs coloured by speed)")
else:
    for name, run in runs.items():
        show_file(run.directory / "avalanche.png", f"{name}: snapshots and the window's velocity vectors")
        show_file(animation_of(run.directory), f"{name}: animation")

# %% [markdown]
# ## Paper and ours
#
# * **The paper's claim** (§3.4 [16], Figure 8, Table 2 models 13–15; §3.5 [17]): a low CRd alone
#   (model 13) changes little against model 3; a low CRs (model 14) slows the grains at the bed
#   (V_m = 38.8 m/s) and raises G to 38°; both (model 15) give the shortest runout (L = 538.5 m,
#   G = 42.6°); "the control of CRs on the runout distance and on the deposit characteristics
#   appears to be stronger than that of the friction angle δ", and CRd matters only "when the
#   velocity gradient within the flow is high enough".
# * **Ours**: in the small avalanche above the centre of the mass stops at 14.2, 9.2, 7.3 and
#   7.3 m for models 3, 13, 14 and 15, and friction takes 6.78–7.44 MJ in every case against at most
#   0.60 MJ in the normal impacts. At paper scale (docs/results/table2_ensemble.md, five packings
#   at 3e8 N/m, mean ± sd): L = 884 ± 31, 713 ± 21, 834 ± 43, 561 ± 39 m; G = 33.1 ± 0.072°,
#   33.1 ± 0.016°, 38 ± 0.11°, 42.5 ± 0.19°; V_m = 46.5 ± 0.18, 46 ± 0.34, 40.1 ± 0.58,
#   36 ± 1.5 m/s.
# * **Status** (docs/results/table2_ensemble.md, statements (c) and (d); docs/section3.md, "Where it
#   stands"): CRd matters only when CRs < 1, L15 < L13 < L14: **holds**, with one of the three
#   effect sizes within two standard errors of the paper's (± standard error: L15 / L14 =
#   0.672 ± 0.026, paper 0.681) and two short of it (G14 − G13 = 4.90 ± 0.05°, paper 6.1°;
#   V_m14 / V_m3 = 0.862 ± 0.006, paper 0.817: our model 14 slows less). CRs = 0.2 shortens the
#   flow more than raising δ does: **holds** against δ = 27–30°, **not decided** against 26°,
#   32.5° and 35° (L14 = 835 ± 19 m against L4 = 849 ± 29, L8b = 881 ± 34 and L9 = 906 ± 33 m,
#   ± standard error); at 6e8 N/m it was not decided against 26° and 27°
#   (docs/results/table2_stiffness/ensemble_6e8.md). In the small
#   avalanche CRd adds nothing once CRs = 0.2 (models 14 and 15 stop together): there the paper's
#   CRd effect **does not hold**.
# * **Why**: at paper scale the agreement rests on a reading the paper does not state, the elastic
#   force K_n U_n in the slip test of eq 6 (above; docs/paper-notes.md); with the other reading the
#   runs of 2026-12-14 lost the effect of CRs. It rests little on the stiffness we chose (3e8 N/m;
#   tutorial 3): at 6e8 N/m model 15 ran 599 ± 17 m, 11 % beyond the paper's 538 m (at 3e8 N/m
#   561 ± 39 m, 4 %), and L15 < L13 < L14 held there too, with L15 / L14 = 0.727 ± 0.024
#   (docs/results/table2_stiffness/ensemble_6e8.md). The small avalanche
#   uses the other reading, and its flow is three pairs thick, with little velocity gradient for
#   CRd to act on.
# * **Test it**: the reading. In Exercise 3, add `slip_limit_force="elastic"` to the two
#   `ContactModel(...)` (a few seconds): does the pair with CRs = 0.2 still slide like a block, and
#   with CRs = 1? Then in the small avalanche: give `small_avalanche` the contact models
#   `particle_model=ContactModel(HystereticCR(CR=crd), Coulomb(), slip_limit_force="elastic")` and
#   `wall_model=ContactModel(HystereticCR(CR=crs), Coulomb(), slip_limit_force="elastic")` for the
#   four cases of the first cell (a second or two each): do models 14 and 15 part, and does the
#   ledger's split between friction and the normal impacts change?

# %% [markdown]
# ## Exercises
#
# Each exercise is a thing to change and a checkpoint: the cell's `assert` holds for the values
# given, and must still hold for yours. Answers, with the numbers we measured:
# `tutorials/answers/06_restitution.md` (in the documentation site: Tutorials, Answers).
#
# **Exercise 1 — does the time step give the CR of models 13–15?** One impact at CR = 0.2, as in
# the models' grain–grain (CRd) and grain–bed (CRs) contacts: `normal_impact` with a disc on the
# bed and with two discs head-on (`against_wall=False`), at time steps `dt_safety` from 0.4 to
# 0.025 of the stability limit (0.1, the default, is what the avalanches above use). As the step
# shrinks, the measured (V_f/V_i)² approaches the law's CR. The checkpoint: at the finest step the
# error is below 0.1 % for both contacts and smaller than at the coarsest; only the two ends are
# compared, because between them the error need not fall at every halving (where in a step the
# first touch and the turning point fall changes with dt: tutorial 1, Exercise 2). Change `CR`
# and `STEPS`: how many steps does one impact last at the default?
#
# The coarsest step, 0.4, is 6.8 steps per contact period, fewer than the 10 the engine counts as
# accurate (tutorial 3, the time step): its two impacts are warned (`AccuracyWarning`), as this
# exercise means them to be, so the cell collects the warnings and prints how many there were.
# Keep `STEPS` at or below 0.45: a coarser step, fewer than 6 steps per contact, is refused.

# %%
CR, STEPS = 0.2, (0.4, 0.2, 0.1, 0.05, 0.025)
errors = {}
for name, on_bed in (("grain on the bed (CRs)", True), ("grain on grain (CRd)", False)):
    with warnings.catch_warnings(record=True) as warned:  # the warning of the 0.4 impact (the text above)
        warnings.simplefilter("always", AccuracyWarning)
        impacts = [normal_impact(HystereticCR(CR=CR), against_wall=on_bed, dt_safety=f) for f in STEPS]
    errors[name] = [abs(i.energy_ratio - CR) / CR for i in impacts]
    print(f"{name:23s} dt_safety {STEPS}: error " + ", ".join(f"{100 * e:.3f} %" for e in errors[name])
          + "; steps in contact " + ", ".join(str(i.steps_in_contact) for i in impacts)
          + "; steps per contact period " + ", ".join(f"{i.steps_per_contact:.1f}" for i in impacts)
          + f" ({len(warned)} AccuracyWarning: fewer than 10)")
finest, coarsest = STEPS.index(min(STEPS)), STEPS.index(max(STEPS))
assert all(e[finest] < 1e-3 and e[finest] < e[coarsest] for e in errors.values())

# %% [markdown]
# **Exercise 2 — a grazing impact.** The grains of an avalanche move nearly parallel to the bed,
# so they hit it at a small angle β. Eqs 8–9 act on the normal velocity only: an impact at speed v
# loses (1 − CR) of its normal kinetic energy m (v sin β)²/2 in the hysteresis of the normal
# spring, a fraction (1 − CR) sin² β of its kinetic energy, while friction acts on the tangential
# part. Throw a disc (no gravity; φm = δ = 25°) at 10 m/s onto the bed at `BETA` degrees and read
# the ledger after the bounce. The checkpoint: the normal hysteresis (`dissipated_normal`) is
# (1 − CR) m (v sin β)²/2 to within 1 % of the normal kinetic energy (the time step's error,
# Exercise 1), and at a grazing angle (β ≤ 20°) friction takes more than the hysteresis does.
# Change `BETA` and `CR`: at what angle do the two take the same?

# %%
BETA, CR, SPEED = 10.0, 0.2, 10.0
rock = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=25.0)
beta = math.radians(BETA)
model = ContactModel(HystereticCR(CR=CR), Coulomb())
sim = Simulation([Disc(0.3, rock, position=(0.0, 0.3003), velocity=(SPEED * math.cos(beta), -SPEED * math.sin(beta)))],
                 [Segment((-5.0, 0.0), (50.0, 0.0), rock, side="left")], particle_model=model, wall_model=model,
                 gravity=(0.0, 0.0))
touched = False
while not touched or len(sim.contacts):  # until the disc has left the bed
    sim.step()
    touched = touched or len(sim.contacts) > 0
mass, ledger = float(sim.bodies.mass[0]), sim.energy
kinetic, normal_part = 0.5 * mass * SPEED**2, 0.5 * mass * (SPEED * math.sin(beta)) ** 2
print(f"beta = {BETA} deg, CR = {CR}: the hysteresis took {100 * ledger.dissipated_normal / kinetic:.2f} % of the "
      f"kinetic energy ((1 - CR) sin^2 beta = {100 * (1.0 - CR) * normal_part / kinetic:.2f} %), friction "
      f"{100 * ledger.dissipated_friction / kinetic:.2f} %")
assert abs(ledger.dissipated_normal - (1.0 - CR) * normal_part) < 0.01 * normal_part
assert BETA > 20.0 or ledger.dissipated_friction > ledger.dissipated_normal

# %% [markdown]
# **Exercise 3 — a lasting contact dissipates nothing.** The dense C-type flow of the paper-scale
# runs is in lasting contact with the bed. Eqs 8–9 take energy only when an overlap is loaded and
# then unloaded, so a grain that slides on the bed without bouncing loses nothing in them, whatever
# its CR. Set one C pair (a rigid clump, as in the avalanche, lying on both its discs) on a 30°
# incline with δ = 25°, for each value of `CRS`, and let it slide for 2 s. The checkpoint: for
# every CRs, its acceleration (fitted after 0.5 s) is the sliding block's g(sin α − cos α tan δ) to
# within 1 %, and the hysteresis took less than 1 % of what friction took (the 1 % is for the
# first instants, when the pair is set down and rocks on its discs: those are impacts). Which CRs
# lets the pair rock on for the whole 2 s (look at how far its angle still moves after 0.5 s)?

# %%
CRS, ALPHA, DELTA = (1.0, 0.2), 30.0, 25.0
alpha = math.radians(ALPHA)
down, normal = np.array([math.cos(alpha), -math.sin(alpha)]), np.array([math.sin(alpha), math.cos(alpha)])
pair = ParticleShape("clump", ParticleShape.cluster_pair(0.3, 0.225).discs)  # a rigid C pair
(x0, _, r0), (x1, _, r1) = pair.discs
tilt = math.asin((r1 - r0) / (x1 - x0))  # turned until both discs touch the incline
lowest = min(x * math.sin(tilt) + y * math.cos(tilt) - r for x, y, r in pair.discs)
sliding = 9.81 * (math.sin(alpha) - math.cos(alpha) * math.tan(math.radians(DELTA)))
for crs in CRS:
    grain = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=DELTA)
    sim = Simulation([pair.make(grain, position=tuple(-lowest * normal * 1.0005), angle=-alpha + tilt)],
                     [Segment(tuple(-2.0 * down), tuple(40.0 * down), grain, side="left")],
                     particle_model=ContactModel(HystereticCR(CR=crs), Coulomb()),
                     wall_model=ContactModel(HystereticCR(CR=crs), Coulomb()))
    start = sim.bodies.position[0].copy()
    times, travelled, angles = [], [], []
    while sim.time < 2.0:
        sim.run(duration=0.01)
        times.append(sim.time)
        travelled.append(float((sim.bodies.position[0] - start) @ down))
        angles.append(float(sim.bodies.angle[0]))
    late = np.array(times) > 0.5
    acceleration = 2.0 * np.polyfit(np.array(times)[late], np.array(travelled)[late], 2)[0]
    rocking = np.degrees(np.ptp(np.array(angles)[late]))
    ledger = sim.energy
    print(f"CRs = {crs}: a = {acceleration:.4f} m/s^2 (sliding block {sliding:.4f}); friction took "
          f"{ledger.dissipated_friction / 1e3:6.2f} kJ, the hysteresis {ledger.dissipated_normal:6.2f} J; "
          f"the angle still moves by {rocking:.3f} deg after 0.5 s")
    assert abs(acceleration - sliding) < 0.01 * sliding
    assert ledger.dissipated_normal < 0.01 * ledger.dissipated_friction

# %% [markdown]
# **Try it**: CRs = 0.5 and 0.8: how fast does the runout fall between models 3 and 14? And with
# CRd = 0.2: does the particles' rebound matter once the bed takes the energy?
