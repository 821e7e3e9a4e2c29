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
# # Tutorial 4 — Particle shape (paper §3.2, models 1–3, Figures 4 and 5)
#
# **Learning objectives**: after this tutorial you will be able to
#
# * run the same avalanche with the three particle shapes and compare their fronts and centres of
#   mass;
# * read the frictional work rate (Figure 5) from the energy ledger, and tell the energy friction
#   took from the energy still kinetic when a run stops;
# * see why shape matters through rolling: discs roll, pairs slide and pack;
# * predict from a body's ledger and its shape how it moves on an incline: friction's share of the
#   energy, and the angle above which a two-disc clump tips over and rolls (the exercises).
#
# **Prerequisites**: tutorials 1 (contact laws), 2 (the particle types, rolling against sliding) and
# 3 (the measurements: the front's gap rule, the centre of mass).
# Physics: potential, kinetic and dissipated energy, which the ledger keeps apart (docs/concepts.md).
#
# **Time** (wall time on the project's 2-core VM, measured on 2026-12-15 with the other core busy
# with a background sweep: upper bounds):
# quick version 23 s with its three animations, the exercises included (measured with nothing else
# running); full version 12.7 min (models 1–3 from
# scratch, two at a time; measured on 2026-12-14, docs/results/tutorials.md).
#
# Models 1, 2 and 3 of Table 2 differ only in the particles' shape: A discs, B clumps (two discs
# 1.2 R apart), C pairs of unequal discs; φm = δ = 25°, CR = 1 everywhere. The paper finds that
# the runout falls from A to C (L = 1196, 1123, 842 m; our means over five packings at paper
# scale: 1434 ± 56, 1077 ± 90 and 884 ± 31 m, mean ± standard deviation,
# docs/results/table2_ensemble.md), and its Figure 5 shows *when* friction does its work: the
# three frictional work rates grow alike, peak as the mass reaches the flat, and then fall off
# fastest for C, whose pairs cannot roll and pack into a compact deposit, while the discs roll on
# and go on dissipating slowly. The figure does not say that the more elongated particles lose
# more to friction in all, and our paper-scale runs gave about equal totals (8.7, 7.4 and 8.7 GJ
# per metre of thickness for A, B and C, in the single runs of 2026-12-14, before the engine
# corrections of 2026-12-15; the ensemble does not tabulate the totals, the full version prints
# them for the runs it draws): with CR = 1 friction is the only sink, so it ends up taking nearly
# all of the potential energy the mass loses, whatever the shape.
#
# The quick version (the default) runs the same three shapes in `small_avalanche`, the paper's
# set-up shrunk about twenty-fold (a few seconds each); `PYDEM_EDU_FULL=1` runs the paper's
# models 1–3 themselves (`pydem-edu table2`, 4–10 minutes each on one core, two at a time) and
# draws the same comparison from them. Set `PYDEM_EDU_RUNS` to a directory that already holds
# finished runs (for instance the runs behind docs/results/table2.md) and they are reused.

# %%
import math
import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from contact_laws import ContactModel, Coulomb, HystereticCR
from pydem_edu import Material, Segment, Simulation
from pydem_edu.bodies.shapes import ParticleShape
from pydem_edu.io.files import tutorial_output_directory
from pydem_edu.plot import draw_discs, draw_walls
from pydem_edu.plot.animation import write_animation
from pydem_edu.plot.notebook import animation_of, show_file
from pydem_edu.scenarios import follow_to_rest, small_avalanche

QUICK = os.environ.get("PYDEM_EDU_FULL", "0") != "1"
OUT = tutorial_output_directory()  # $PYDEM_EDU_TUTORIAL_OUT, or tutorial_output/ at the repository root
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
    return follow_to_rest(sim, max_time=30.0, frame_interval=0.4), sim  # frames every 0.4 s, for the animations


if QUICK:
    runs = {f"type {kind}": run_to_rest(small_avalanche(n_rows=4, n_columns=12, particle_type=kind, CRd=1.0,
                                                        CRs=1.0))
            for kind in ("A", "B", "C")}
    for name, (series, sim) in runs.items():
        rate = np.gradient(series["friction"], series["time"])
        print(f"{name}: front {series['front'][-1]:5.1f} m, centre of mass {series['centre'][-1]:5.1f} m "
              f"after {series['time'][-1]:4.1f} s; "
              f"friction took {series['friction'][-1] / 1e6:.2f} MJ (peak rate {rate.max() / 1e6:.2f} MW), "
              f"still kinetic {sim.energy.kinetic / 1e6:.2f} MJ")
else:
    from pydem_edu.io.runs import load_avalanche_run
    from pydem_edu.runs.table2 import run_table2

    # The paper-scale runs go to PYDEM_EDU_RUNS (default tutorial_output/paper_runs); tutorials 4, 5
    # and 6 share it, so a model that one of them finished is not run again.
    RUNS = Path(os.environ.get("PYDEM_EDU_RUNS", OUT / "paper_runs"))
    run_table2(OUT / "04_table2", models=["model1", "model2", "model3"], runs_dir=RUNS, reuse=True, animation=True)
    runs = {f"type {kind} (model {k})": load_avalanche_run(RUNS / f"model{k}") for k, kind in ((1, "A"), (2, "B"), (3, "C"))}
    for name, run in runs.items():
        ours, paper = run.metrics["ours"], run.metrics["paper"]
        print(f"{name}: L = {ours['L']:.0f} m (paper {paper['L']:.0f}), G = {ours['G']:.1f} deg (paper {paper['G']:.1f}), "
              f"friction took {run.series['dissipated_friction_J'][-1] / 1e9:.2f} GJ per m "
              f"(peak rate {run.series['friction_power_W'].max() / 1e6:.0f} MW per m)")

# %% [markdown]
# In the small avalanche, as in the paper, the discs carry their mass furthest: a disc rolls, and
# rolling costs no frictional work. The frictional work rate of Figure 5 peaks higher for B and C,
# but mostly because they are heavier (below): per tonne, the three peaks are close. By the end,
# friction has taken about half as much energy from the discs as from the clumps and pairs, but not
# because rolling saved them energy, and not because it is still kinetic: the printout shows next
# to nothing still kinetic in any of the three (0.02 MJ for the discs at 30 s). With CR = 1 there
# is no other sink, so in each run friction took nearly all the potential energy the mass lost, and
# the discs simply have less to lose: 48 discs have a little more than half the mass of 48 clumps
# or pairs (about 45 t per metre of thickness against 78 t for B and 71 t for C: one disc against
# two, the B clump's lens overlap counted once), and their layer, shorter along the slope, starts a
# little lower. Per tonne, friction took about the same from all three shapes (a little less from
# the discs, whose centre of mass starts lower and so drops less). At paper scale the box is filled
# to the same porosity whatever the shape, so the masses are close (A and C alike, B about 14 %
# lighter, since a clump's lens overlap counts once in its mass; docs/concepts.md), and so are the
# totals (below). The pairs (C), the least able to roll, come to rest first, with their centre of
# mass shortest. With fifty particles the fronts are ragged: a few grains bounce ahead, so a front
# says little about the mass behind it.
#
# At paper scale the order is the paper's. Table 2's ensemble (docs/results/table2_ensemble.md:
# five packings per model, run on 2026-12-18/19 at 3e8 N/m, after the engine corrections and the
# start-up fix) gives, as mean ± standard deviation over the packings, L = 1434 ± 56, 1077 ± 90 and
# 884 ± 31 m for A, B and C (paper 1196, 1123, 842) and G = 26.2 ± 0.13°, 30.5 ± 0.33° and
# 33.1 ± 0.072° (paper 25.7°, 29.2°, 31.9°); docs/section3.md tests the order on these means. The
# single runs of 2026-12-14 behind the full version's figure in docs/results/tutorials.md, at
# 6e8 N/m and before those corrections, gave L = 1281, 1147 and 804 m: each within 1.5 standard
# deviations of the means of the 6e8 N/m ensemble (1464 ± 136, 1049 ± 66, 893 ± 62 m;
# docs/results/table2_stiffness/ensemble_6e8.md), which is what one realization is worth, and
# 2.7, 0.8 and 2.6 standard deviations from today's. In those runs the total frictional work was
# about the same for the three shapes (8.7, 7.4 and 8.7 GJ per metre of thickness): with CR = 1
# friction is the only sink, so it takes nearly all of the potential energy the mass loses.
# What shape changes is *when*: in those runs the three rates grow alike, peak as the mass reaches
# the flat (about 15 s in ours, 10–12 s in the paper), and then fall off fastest for C, whose pairs
# pack and stop, while the discs roll on and dissipate slowly for another 20 s: the paper's
# Figure 5. The window's velocity profile shows the paper's Figure 4: the pairs flow as a dense
# layer about 3 m thick at a near-constant 47 m/s, the discs as a dilute, 30 m thick cloud (the
# runs of 2026-12-14). The ensemble's window gives V_m = 43.9 ± 0.75, 44.7 ± 0.47 and
# 46.5 ± 0.18 m/s for A, B and C (paper about 47 m/s for all three) and a coordination number
# ζ = 0 ± 0, 0.0653 ± 0.027 and 0.581 ± 0.4 (paper 0.2, 0.2 and 2.4): the denser the flow, the more
# contacts, as in the paper, but three to four times fewer of them.
#
# Reading the full version's deposit panel: the x axis starts at the foot of the arc (x = 0, where
# the horizontal plane begins), but the L in the legend is Table 2's runout, measured from the
# box's upslope corner at x = −383.2 m. A front drawn at x = 900 m is therefore L = 1283 m.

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
    figure.savefig(OUT / "04_particle_shape.png", dpi=110)
    print(f"figure: {OUT / '04_particle_shape.png'}")
else:
    from pydem_edu.plot.section3 import compare_runs_figure

    figure = compare_runs_figure(runs, title="Particle shape, paper scale: models 1-3 (Figures 4 and 5); "
                                 "L in the legend from the box's upslope corner, x from the foot of the arc")
    figure.savefig(OUT / "04_particle_shape.png", dpi=110)
    print(f"figure: {OUT / '04_particle_shape.png'}; each model's own figures in {RUNS}/model1-3")

# %% [markdown]
# ## The flow itself: Figure 4 and an animation
#
# Each paper-scale run writes `avalanche.png`, drawn like the paper's Figure 4: three snapshots of
# the whole mass, the velocity vectors of the grains in the 20 m window on the slope at t_s ≈ 15 s,
# and the window's velocity profile. The full version shows it here for models 1–3, and the run's
# animation beside it: `pydem-edu run model1 --out DIR` writes one (an MP4 with ffmpeg, else a
# GIF), as does this tutorial's `run_table2(..., animation=True)` (`pydem-edu table2 --animation`);
# runs reused from an earlier `pydem-edu table2` without it have none, and the cell says so. In a
# notebook the files appear inline; as a script the cell prints where they are. The quick version
# animates its three small avalanches from the frames `follow_to_rest` kept (a few seconds each).

# %%
if QUICK:
    for name, (series, sim) in runs.items():
        path = write_animation(OUT / f"04_flow_{name.replace(' ', '_')}", series["frame_time"],
                               list(series["frame_centres"]), sim.discs.radius, list(series["frame_speeds"]),
                               sim.walls, title=f"{name}: the small avalanche")
        show_file(path, f"{name}: animation (discs coloured by speed)")
else:
    for name, run in runs.items():
        show_file(run.directory / "avalanche.png", f"{name}: snapshots and the window's velocity vectors (Figure 4)")
        show_file(animation_of(run.directory), f"{name}: animation")

# %% [markdown]
# ## Paper and ours
#
# * **The paper's claim** (§3.2 [13], Figures 4–5, Table 2 models 1–3; §3.5 [17]): "the greatest
#   runout distance L and the lowest travel angles F and G ... are reached for circular particles",
#   G increases with the shape factor (25.7°, 29.2°, 31.9° for A, B, C; L = 1196, 1123, 842 m);
#   the flow becomes denser and thinner with S_f (ζ = 0.2 for A and B, 2.4 for C, whose pairs slide
#   as a 3 m layer), at about the same V_m of 47 m/s; C's frictional work rate falls off fastest.
# * **Ours**: in the small avalanche above the centre of mass ends at 28.9, 19.0 and 12.0 m for
#   A, B and C (A and B at the 30 s limit, the discs still rolling), and over three packings every
#   disc run carries its centre further than every pair run (Exercise 3). At paper scale
#   (docs/results/table2_ensemble.md, five packings per model at 3e8 N/m, mean ± sd): L = 1434 ± 56,
#   1077 ± 90, 884 ± 31 m; G = 26.2 ± 0.13°, 30.5 ± 0.33°, 33.1 ± 0.072°; V_m = 43.9 ± 0.75,
#   44.7 ± 0.47, 46.5 ± 0.18 m/s; ζ = 0 ± 0, 0.0653 ± 0.027, 0.581 ± 0.4.
# * **Status**: the §3.5 statement on shape, L3 < L2 < L1 and G1 < G2 < G3, **holds** on the
#   means, each step resolved beyond two standard errors (docs/results/table2_ensemble.md,
#   statement (b); docs/section3.md, "Where it stands"). G is within 10 % of the paper's for all
#   three, L for B and C; the discs' L is 20 % beyond the paper's (model 1 is one of the ensemble's
#   three misses, with models 8b and 10). The denser flow of C holds in its order (ζ rises from A to
#   C), not in its size: our ζ is three to four times lower.
# * **Why** (docs/section3.md lists the candidates): the discs run out in a dilute, saltating flow
#   with CR = 1, where any damping PFC2D applied without saying so would act most; PFC2D's contact
#   detection; for ζ, the window's definition and how contacts are counted in it. Not, for the
#   discs, our stiffness: it is a parameter we chose (3e8 N/m, of two measured values that fit
#   Table 2 about equally, for its longer time step; the paper's cannot be used: tutorial 3), and at 6e8 N/m model 1 missed as
#   far (1464 ± 136 m, 22 % beyond; docs/results/table2_stiffness/ensemble_6e8.md).
# * **Test it**: the unstated damping. Run the quick avalanche of A and of C with a little of it,
#   `small_avalanche(n_rows=4, n_columns=12, particle_type="A", CRd=1.0, CRs=1.0,
#   damping=CundallLocalDamping(0.03))` (import `CundallLocalDamping` from `pydem_edu`; tutorial 7),
#   with `follow_to_rest` as above: if the discs' centre of mass loses a larger share of its run
#   than the pairs' does, a hidden damping would bring model 1 nearer the paper and move model 3
#   less.

# %% [markdown]
# ## Exercises
#
# Each exercise is a thing to change and a checkpoint: the cell's `assert` holds for the values
# given, and must still hold for yours. Answers, with the numbers we measured:
# `tutorials/answers/04_particle_shape.md` (in the documentation site: Tutorials, Answers).
#
# **Exercise 1 — where a rolling disc's energy goes.** The avalanche's ledger, for one body: set a
# disc and a B clump at rest on the incline of tutorial 2 (α = 30°, φm = δ = 25°) and, after 1 s,
# compare the potential energy each has lost with the work friction did and with how its kinetic
# energy is split. A body sliding down the incline loses to friction tan δ · m g cos α per metre,
# tan δ / tan α of the potential energy it loses; a disc rolling without slipping loses nothing
# (its contact point does not slide), and its kinetic energy is split 2 : 1 between translation
# and rotation (I = m R²/2 and ω = v/R: rotation is 1/3 of it). Change `ALPHA` and `DELTA`, keeping
# δ < α (the clump slides), α < 31° (above, the clump tips over: Exercise 2) and tan α ≤ 3 tan δ
# (the disc rolls: tutorial 2, Exercise 1). The checkpoint: friction takes less than 0.1 % of the
# disc's potential energy and rotation holds 1/3 of its kinetic energy to within 1 %; the clump's
# friction share is within 2 % of tan δ / tan α (the tolerance covers the first instants, after the
# clump is set down on the incline and before it slides steadily, when its contacts build up).

# %%
ALPHA, DELTA = 30.0, 25.0
g = 9.81


def released_on_incline(shape: ParticleShape, alpha_deg: float, friction_deg: float, duration: float):
    """A body of ``shape`` set at rest on an incline of ``alpha_deg``, lying on its discs (phi_m = delta =
    ``friction_deg``, CR = 0.5), run for ``duration`` [s]: (distance down the incline [m], the simulation,
    the start position of the body's centre)."""
    alpha = math.radians(alpha_deg)
    down, normal = np.array([math.cos(alpha), -math.sin(alpha)]), np.array([math.sin(alpha), math.cos(alpha)])
    material = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=friction_deg)
    incline = Segment(tuple(-2.0 * down), tuple(80.0 * down), material, side="left")  # a solid bed below
    lowest = min(y - r for _, y, r in shape.discs)  # the lowest point below the centre, long axis along the incline
    body = shape.make(material, position=tuple(-lowest * normal * 1.0005), angle=-alpha)
    model = ContactModel(HystereticCR(CR=0.5), Coulomb())
    sim = Simulation([body], [incline], particle_model=model, wall_model=model)
    start = sim.bodies.position[0].copy()
    sim.run(duration=duration)
    return float((sim.bodies.position[0] - start) @ down), sim, start


block_share = math.tan(math.radians(DELTA)) / math.tan(math.radians(ALPHA))
shares = {}
for name, shape in (("disc", ParticleShape.disc(0.3)), ("B clump", ParticleShape.clump_pair(0.3, 0.36))):
    travelled, sim, start = released_on_incline(shape, ALPHA, DELTA, duration=1.0)
    ledger = sim.energy
    drop = float(sim.bodies.mass[0] * g * (start[1] - sim.bodies.position[0, 1]))  # potential energy lost [J per m]
    shares[name] = {"friction": ledger.dissipated_friction / drop, "rotation": ledger.kinetic_rotation / ledger.kinetic}
    print(f"{name:8s} {travelled:5.3f} m in 1 s: lost {drop / 1e3:5.2f} kJ of potential energy; friction took "
          f"{100 * shares[name]['friction']:6.3f} % of it, rotation holds {100 * shares[name]['rotation']:5.2f} % "
          f"of the kinetic energy")
print(f"a sliding block: friction takes tan(delta)/tan(alpha) = {100 * block_share:.2f} %")
assert shares["disc"]["friction"] < 1e-3 and abs(shares["disc"]["rotation"] - 1.0 / 3.0) < 0.01 / 3.0
assert abs(shares["B clump"]["friction"] - block_share) < 0.02 * block_share

# %% [markdown]
# **Exercise 2 — when a clump rolls: the tipping angle.** A body of two discs can roll, by tipping
# over its lower disc: it tips once the vertical through its centre of mass passes beyond that
# disc's contact. For a B clump lying on both discs (centres d apart, radius R), that is on an
# incline steeper than atan(d / 2R): 31° for the paper's d = 1.2 R. Give it enough friction (60°)
# that it cannot slide, and release it on inclines 1.5° below and 1.5° above that angle. Change
# `SPACING`, the distance of the two centres (between 0 and 2R = 0.6 m; 0 is a disc, which tips at
# any angle). The checkpoint: below, the clump stays within 2 cm of where it was put; above, it
# tumbles more than 0.5 m down the incline in 3 s. The margin of 1.5° is there because the clump,
# set down on the incline, rocks a little, and the rocking can carry it over when the incline is
# within a fraction of a degree of the tipping angle. Which of the small avalanche's 45° slope and
# its flat can the B clumps roll on?

# %%
SPACING = 0.36  # [m], d = 1.2 R: the paper's B clump
tipping = math.degrees(math.atan(SPACING / (2.0 * 0.3)))
moved = {}
for alpha_deg in (tipping - 1.5, tipping + 1.5):
    moved[alpha_deg], sim, _ = released_on_incline(ParticleShape.clump_pair(0.3, SPACING), alpha_deg, 60.0,
                                                   duration=3.0)
    print(f"d = {SPACING} m, incline {alpha_deg:5.2f} deg (tipping angle {tipping:5.2f}): moved {moved[alpha_deg]:7.3f} m "
          f"down the incline in 3 s, turned by {math.degrees(sim.bodies.angle[0]) + alpha_deg:7.1f} deg")
below, above = moved[tipping - 1.5], moved[tipping + 1.5]
assert abs(below) < 0.02 and above > 0.5

# %% [markdown]
# **Exercise 3 — one packing or a trend?** The quick runs above are one packing each. Run the
# discs (A) and the pairs (C) of a smaller avalanche (3 layers of 10, as tutorials 5 and 6 use)
# for several packings (`SEEDS`; `small_avalanche`'s seed sets the particles' sizes) and look at
# the spread of the centre of mass and of the front at rest. The checkpoint: every disc run carries
# its centre of mass further than every pair run (the shape effect is larger than the spread over
# packings), and the pairs' front scatters more than their centre of mass (the standard deviation
# over the mean: the front is a few grains, the centre the whole mass). Add seeds (each run takes
# a second or two; a spread needs at least two): does the checkpoint still hold?

# %%
SEEDS = (1, 2, 3)
at_end = {kind: {"centre": [], "front": []} for kind in ("A", "C")}
for kind, ends in at_end.items():
    for seed in SEEDS:
        series = follow_to_rest(small_avalanche(n_rows=3, n_columns=10, particle_type=kind, CRd=1.0, CRs=1.0,
                                                seed=seed), max_time=30.0)
        ends["centre"].append(series["centre"][-1])
        ends["front"].append(series["front"][-1])
    print(f"type {kind}: centre of mass at " + ", ".join(f"{x:5.1f}" for x in ends["centre"])
          + " m; front at " + ", ".join(f"{x:5.1f}" for x in ends["front"]) + f" m (seeds {SEEDS})")
spread = {key: float(np.std(at_end["C"][key], ddof=1) / np.mean(at_end["C"][key])) for key in ("centre", "front")}
print(f"pairs (C): spread over the seeds (standard deviation / mean) {100 * spread['centre']:.1f} % for the centre "
      f"of mass, {100 * spread['front']:.1f} % for the front")
assert min(at_end["A"]["centre"]) > max(at_end["C"]["centre"]) and spread["front"] > spread["centre"]

# %% [markdown]
# **Try it**: `small_avalanche(particle_type="A", particle_friction_deg=35, CRd=1.0, CRs=1.0)`: does
# more friction stop discs? (Rolling discs hardly feel φm; tutorial 5 looks at friction.) Keep
# `CRd=1.0, CRs=1.0` to compare with the runs above: without them `small_avalanche` takes its
# defaults CRd = 0.5 and CRs = 0.3, and the impacts then dissipate energy too.
