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
# # Tutorial 8 — The angle of repose and the calibration of φm (paper §4.2)
#
# **Learning objectives**: after this tutorial you will be able to
#
# * build a heap by pouring grains from a hopper and measure its angle of repose;
# * test the assumption behind the paper's calibration, that a larger φm gives a steeper heap;
# * see why rolling, not sliding, sets the angle of rigid, nearly round grains;
# * build the laboratory's own kind of pile, a wedge, and see one fitted damping give both
#   materials their angles.
#
# **Prerequisites**: tutorial 2 (the particle types, rolling against sliding); tutorial 9 uses the
# materials calibrated here. Physics: the angle of repose of a heap, and why a block on a plane
# slides once the plane is steeper than its friction angle.
#
# **Time** (wall time on the project's 2-core VM, with the other core busy with a background sweep:
# upper bounds): quick version 72 s (2026-12-18, the wedges included); full version 20 min of wall
# time before the wedge section was added (13.3 min of CPU; 2026-12-14, docs/results/tutorials.md),
# and that section's ten 800-particle wedges about 4 more minutes (their wall times in
# docs/results/section4.md, 11-37 s each).
#
# The laboratory materials of section 4 come with a measured angle of repose, not with a
# microscopic friction angle φm. The paper sets φm so that a simulated pile has the measured angle:
# φm = 28.5° gives 33.5° for the vestolen clumps (d/R = 1.2), φm = 26° gives 28° for glass discs.
#
# The first heap of this tutorial (docs/section4.md) is the one our first calibration attempts used:
# the particles are poured from a hopper onto a row of fixed particles, without damping (`HOPPER`
# below: the scenario's default heap is now the calibrated wedge of the section "The laboratory's
# pile"). At rest, the surface of each column is its highest particle, and a straight line is fitted
# to each flank between 15 % and 85 % of the heap's height (`pydem_edu.measure.repose`).
#
# Quick version: 200 particles in the hopper, one packing per material, four values of φm, and
# three quick wedges (400 particles) per material. `PYDEM_EDU_FULL=1`: 400 particles in the hopper,
# three packings, eight values of φm, the calibration for the paper's vestolen angle, and five
# wedges of 800 particles per material (about 25 minutes of wall time on the shared 2-core VM).

# %%
import os

import matplotlib.pyplot as plt

from pydem_edu.io.files import tutorial_output_directory
from pydem_edu.plot.section4 import calibration_figure, repose_figure
from pydem_edu.runs.repose import calibrate_friction, repose_study
from pydem_edu.scenarios.repose import PAPER_REPOSE, ReposeScenario
from pydem_edu.scenarios.repose import QUICK as QUICK_HEAP

QUICK = os.environ.get("PYDEM_EDU_FULL", "0") != "1"
OUT = tutorial_output_directory()  # $PYDEM_EDU_TUTORIAL_OUT, or tutorial_output/ at the repository root
OUT.mkdir(parents=True, exist_ok=True)
seeds = (0,) if QUICK else (0, 1, 2)
#: the first attempts' heap: poured from a hopper without damping (400 particles; 200 in the quick version)
HOPPER = {"pour_procedure": "hopper", "pour_damping": 0.0, "count": 200 if QUICK else 400}

# %%
studies, piles = {}, {}
for material in ("vestolen", "glass"):
    scenario = ReposeScenario(material=material, **HOPPER)
    studies[material], piles[material] = repose_study(scenario, seeds=seeds)  # the measurements; the heaps
    paper = PAPER_REPOSE[material]
    print(f"{material:8s} phi_m = {scenario.friction_deg:4.1f} deg: repose angle {studies[material]['mean_deg']:.1f} deg "
          f"(spread {studies[material]['std_deg']:.1f} over {len(seeds)} packing(s)); paper {paper['angle_deg']:g} deg")

# %% [markdown]
# Our hopper heaps are flatter than the paper's at the same φm (docs/section4.md, "Where it stands":
# 28.3° and 14.3° with 400 particles, three packings each). Discs roll: a pile of perfect discs in
# 2-D stands only as steep as its rolling allows, whatever φm. The vestolen clumps do not roll
# *freely* as a disc does, since turning a clump lifts its centre of mass, so they stand steeper;
# but a clump this close to round (S_f = 1.6) can still roll by tipping over one of its discs (see
# below), and it is that rolling, not sliding, that limits their heap. It is not the glass beads'
# bounce: their rebound between particles, CRd = 0.85 (e ≈ 0.92, measured for glass beads by
# Foerster et al. 1994), is our choice, not the paper's, which gives no value of CRd (its Table 4
# gives only the restitution of the beads on the linings), and a lower CRd makes the glass heap
# slightly flatter still, not steeper (docs/section4.md, stage G: −1.5° at CRd = 0.37).

# %%
for material, study in studies.items():
    pile = piles[material][0]
    figure = repose_figure(pile.centres, pile.radii, pile.walls, study["runs"][0]["fit"],
                           title=f"{material}, phi_m = {study['phi_m']:g} deg")
    figure.savefig(OUT / f"08_repose_{material}.png", dpi=110)
    print(f"figure: {OUT / f'08_repose_{material}.png'}")

# %% [markdown]
# ## Does φm set the angle?
#
# The calibration of §4.2 rests on one assumption: the steeper the grains' friction, the steeper
# the heap, so that one φm gives the measured angle. Before calibrating, look: the same vestolen
# heap for φm from 10° to 45° (quick: 200 particles, one packing; full: 400 particles, two packings
# per angle, about ten minutes).

# %%
scan_angles = (10.0, 20.0, 28.5, 45.0) if QUICK else (5.0, 10.0, 15.0, 20.0, 25.0, 28.5, 35.0, 45.0)
scan_seeds = (0,) if QUICK else (0, 1)
# the paper's phi_m = 28.5 deg is the heap measured above: it is not run again
scan = [studies["vestolen"] if phi == studies["vestolen"]["phi_m"] else
        repose_study(ReposeScenario(material="vestolen", phi_m=phi, **HOPPER), seeds=scan_seeds)[0]
        for phi in scan_angles]  # [0]: the study (the heaps themselves are not drawn here)
for study in scan:
    print(f"vestolen phi_m = {study['phi_m']:4.1f} deg: repose angle {study['mean_deg']:5.2f} +- {study['std_deg']:.2f} deg")

figure, ax = plt.subplots(figsize=(7, 4.5), layout="constrained")
ax.errorbar([s["phi_m"] for s in scan], [s["mean_deg"] for s in scan], yerr=[s["std_deg"] for s in scan], fmt="o-",
            capsize=3, label="pydem-edu heaps (mean and spread over the packings)")
ax.plot(scan_angles, scan_angles, color="0.6", lw=1, label="repose angle = phi_m")
ax.plot([PAPER_REPOSE["vestolen"]["phi_m"]], [PAPER_REPOSE["vestolen"]["angle_deg"]], "s", color="0.3", ms=8,
        label="paper (PFC2D): 28.5 deg -> 33.5 deg")
ax.set_xlabel("interparticle friction phi_m [deg]")
ax.set_ylabel("angle of repose [deg]")
ax.set_title("vestolen clumps: the heap against phi_m")
ax.grid(alpha=0.3)
ax.legend(fontsize=8)
figure.savefig(OUT / "08_repose_against_friction.png", dpi=110)
print(f"figure: {OUT / '08_repose_against_friction.png'}")

# %% [markdown]
# The angle rises with φm only while the grains slide. Measured at full size (400 particles, two
# or three packings per angle, on 2026-12-14): 8.9° at φm = 5°, 15.6° at 10°, 21.5° at 15°, 24.7°
# at 20°, 28.3° at 25°, and then 27.5°, 28.3° and 28.2° at 28.5°, 35° and 45°: a plateau at
# about 28°. (Below it the heap stands steeper than φm: the clumps interlock.) Once the contacts
# hardly slide, the heap fails by rolling, which friction does not resist. Clumps of two
# overlapping discs do roll, though not as a disc does: a disc turns without lifting its centre,
# while a clump rolls by tipping over its front disc, pivoting about that disc's contact, and each
# tip first lifts its centre of mass. It tips when the overturning moment of its weight (and of the
# grains pushing from behind) about that contact wins over the restoring one. On a plane, a clump
# with d/R = 1.2 lying on both its discs (S_f = 1.6) tips over its lower disc once the incline
# passes atan(0.6 R / R) ≈ 31°, if friction holds it from sliding first; on the bumpy flank of a
# heap the angle differs, but it is set by the same geometry. Elongation is what resists rolling:
# the longer the clump (the larger d/R), the further its centre of mass lies from the pivot and the
# steeper the slope it needs to tip (tutorial 2's answers work out the C pair, S_f = 1.75: 34° or
# more). The contact point does not slide while the clump pivots, so more φm does not stop it: the
# angle is set by the grains' shape and by how the heap is built, not by φm. The
# paper's 33.5° lies above our plateau: no φm gives it with our procedure. What PFC2D did
# differently is not in the paper (the pile's construction and any damping in it are not
# described); a rolling resistance, or grains less round, would raise the plateau. The quick
# version's 200-particle heaps are noisier and level off lower, at about 23–27° (one packing per
# φm). The section on the wedge below shows a procedure that does give the paper's angles.

# %% [markdown]
# ## The laboratory's pile: a wedge behind a gate
#
# The laboratory angles were measured on "a wedge-type pile", and the paper does not say how its
# simulated pile was built. The scenario's default heap is that kind of pile
# (`pour_procedure="wedge"`): the grains fill a box against a back wall, a gate is removed, they run
# out onto the fixed-particle base, and the angle is that of the wedge left against the wall. While
# they move, Cundall's local damping χ = 0.33 acts on them (`pour_damping`): the value fitted on
# glass (φm = 26° → 28°) with 800 particles over 30 packings (docs/section4.md, "Can one heap
# procedure calibrate both materials?"). The question of this section: with χ fitted on glass, does
# vestolen at its own φm come out at its 33.5°? Quick: 400 particles, three packings per material;
# full: 800 particles, five packings.

# %%
wedge_seeds = (0, 1, 2) if QUICK else (0, 1, 2, 3, 4)
wedges, wedge_piles = {}, {}
for material in ("vestolen", "glass"):
    scenario = ReposeScenario(material=material, **(QUICK_HEAP if QUICK else {}))  # the defaults: the calibrated wedge
    wedges[material], wedge_piles[material] = repose_study(scenario, seeds=wedge_seeds)
    study = wedges[material]
    print(f"{material:8s} wedge of {scenario.count}, chi = {scenario.pour_damping:g}: "
          f"{', '.join(f'{a:.1f}' for a in study['angles_deg'])} deg; mean {study['mean_deg']:.1f} +- "
          f"{study['std_deg']:.1f}; paper {PAPER_REPOSE[material]['angle_deg']:g} deg")
    pile = wedge_piles[material][0]
    figure = repose_figure(pile.centres, pile.radii, pile.walls, study["runs"][0]["fit"],
                           title=f"{material} wedge, phi_m = {study['phi_m']:g} deg, chi = {scenario.pour_damping:g}")
    figure.savefig(OUT / f"08_wedge_{material}.png", dpi=110)
    print(f"figure: {OUT / f'08_wedge_{material}.png'}")
wedge_gap = wedges["vestolen"]["mean_deg"] - wedges["glass"]["mean_deg"]
hopper_gap = studies["vestolen"]["mean_deg"] - studies["glass"]["mean_deg"]
print(f"vestolen - glass: {wedge_gap:.1f} deg in the wedge, {hopper_gap:.1f} deg in the hopper heap; paper 5.5 deg")
# the checkpoint: the wedge puts the two materials nearer the paper's 5.5 deg apart than the hopper does
assert abs(wedge_gap - 5.5) < abs(hopper_gap - 5.5)

# %% [markdown]
# Measured (2026-12-18, quick version): vestolen 28.9°, 39.6° and 37.0° (mean 35.2°), glass 33.9°,
# 30.8° and 25.8° (mean 30.2°), 5.0° apart, where the quick hopper heaps stand 17.9° apart. A wedge
# spreads more from packing to packing than the hopper heap (a standard deviation of 4–6° here), in
# part because its angle is one short flank's, where the heap's is the mean of two; one wedge says
# little, the mean of several says what the procedure gives. The full version's 800-particle wedges,
# and the 20 per material of docs/results/section4.md, are the calibration's test. Do not make the
# wedge much smaller than the quick one: with 200 particles, vestolen stood *below* glass (22.9° against
# 31.0°, three packings each). Why the wedge and not the hopper? That is not measured here. One
# reading: in the hopper heap every grain falls from the outlet onto the crest and runs down a
# flank, where round discs roll far; in the wedge the grains against the back wall hardly move, and
# the angle is where the mass behind the gate stopped failing.

# %% [markdown]
# ## Paper and ours
#
# * **The paper's claim** (§4.2 [19], Table 5): φm was "set indirectly", by reproducing the angle of
#   repose of a pile on a horizontal plane covered with fixed particles: φm = 28.5° gives 33.5° for
#   the vestolen clumps, φm = 26° gives 28° for the glass beads. The calibration assumes that φm
#   sets the angle.
# * **Ours, the hopper heap**: the quick heaps above stand at 27.1° (vestolen, φm = 28.5°) and 9.2°
#   (glass, 26°); the vestolen heap gives 12.2°, 24.8°, 27.1° and 23.1° at φm = 10°, 20°, 28.5° and
#   45° (one packing each). At full size
#   (docs/section4.md, three packings of 400): 28.3° ± 1.3° and 14.3° ± 0.7°. The full
#   version's scan (docs/results/tutorials.md) levels off at about 28° from φm = 25° on, and the
#   calibration reports the paper's 33.5° as not reachable. Pouring with Cundall damping χ = 0.3
#   raises the glass heap from 9.2° to 29.4° (Exercise 1).
# * **Ours, the calibrated wedge** (the last section): the quick wedges stand at 35.2° (vestolen) and
#   30.2° (glass), three packings each; at full size (docs/results/section4.md, 20 wedges of 800 per
#   material) 33.2° ± 3.2° and 27.4° ± 2.9°.
# * **Status**: **holds with the wedge, not with the hopper heap.** The paper's calibration, read as
#   "one quantity fitted on one material gives the other's angle", holds once the pile is the
#   laboratory's wedge: χ = 0.33 fitted on glass, vestolen at the paper's φm within 0.3° of its
#   33.5°. With the hopper heap, at the paper's φm the heaps are 5° (vestolen) and 14° (glass)
#   flatter than the paper's, above φm ≈ 25° φm no longer sets the angle, so no φm gives 33.5°
#   (docs/section4.md, "Where it stands"). In neither procedure is φm what sets the angle.
# * **Why**: once the contacts hardly slide, a heap of rigid, nearly round grains fails by rolling,
#   which friction does not resist (above). How the paper's piles were made is not said: the damping
#   while the heap forms (Exercise 1: more than 20° for the glass heap) and the roughness of the base
#   (Exercise 2) move the angle more than φm does; a rolling resistance, which the paper does not
#   mention, would raise the plateau.
# * **Could the damping be the calibrated quantity instead of φm?** Measured over 478 heaps
#   (docs/section4.md, "Can one heap procedure calibrate both materials?"): not with this hopper
#   heap, yes with the laboratory's own kind of pile. In every hopper procedure tried (pour damping,
#   pile size, base discs, outlet height and width, a φm offset, the rebound CRd) vestolen stands
#   8.5° to 18.5° above glass, against the paper's 5.5°; fitting χ on glass predicts vestolen at
#   least 4° too steep (37.5° for 33.5° at best). The wedge left behind a gate with 800 particles
#   closes the gap: χ = 0.33 fitted on glass predicts vestolen at 33.6° (31.9–34.8° over resampled
#   packings), on the paper's 33.5°. That wedge is now the scenario's default heap; the section
#   above runs it, and docs/results/section4.md measures it again at χ = 0.33 over new packings.
# * **Test it**: the damping, on the vestolen hopper heap. Set `POUR_CHI = 0.7` (PFC2D's default
#   for quasi-static problems) and the material of Exercise 1 to `"vestolen"`: does a damped pour
#   bring the heap near 33.5°, and does φm then set the angle again (add a `phi_m=` to the
#   scenario)? From the shell: `pydem-edu repose --material vestolen --pour-procedure hopper
#   --pour-damping 0.7 --calibrate 33.5`; the calibrated wedge is `pydem-edu repose --material
#   vestolen` (add `--quick` for 400 particles).

# %% [markdown]
# ## Exercises
#
# Each exercise is a thing to change and a checkpoint: the cell's `assert` holds for the values
# given, and must still hold for yours. Answers, with the numbers we measured:
# `tutorials/answers/08_angle_of_repose.md` (in the documentation site: Tutorials, Answers).
#
# **Exercise 1 — the damping while the heap forms.** The paper does not say how its heaps were
# made; PFC2D's default local damping for quasi-static problems is χ = 0.7. Pour the glass heap with
# Cundall damping `POUR_CHI` (the scenario's `pour_damping`) and without. The checkpoint: the damped
# heap stands at least 10° steeper. What does that say about a calibration of φm made on a heap
# whose making is not described?

# %%
POUR_CHI = 0.3
heaps = {chi: repose_study(ReposeScenario(material="glass", **(HOPPER | {"pour_damping": chi})),
                           seeds=seeds)[0]["mean_deg"] for chi in (0.0, POUR_CHI)}
print("glass heap: " + ", ".join(f"pour damping {chi:g}: {angle:.1f} deg" for chi, angle in heaps.items()))
assert heaps[POUR_CHI] > heaps[0.0] + 10.0

# %% [markdown]
# **Exercise 2 — the roughness of the base.** The heap stands on fixed discs of the material's own
# radius ("a horizontal plane covered with fixed particles", the paper says, without their size).
# Make them smaller (`base_disc_factor`, e.g. 0.3: a smoother base) and pour again, without damping.
# The checkpoint: the heap on the smoother base is flatter (the grains at its foot find fewer
# hollows to stop in). Then try a base of discs twice the size.

# %%
BASE = 0.3
smooth = repose_study(ReposeScenario(material="glass", base_disc_factor=BASE, **HOPPER), seeds=seeds)[0]["mean_deg"]
print(f"glass heap on base discs {BASE:g} x the particle radius: {smooth:.1f} deg (usual base: {heaps[0.0]:.1f} deg)")
assert smooth < heaps[0.0]

# %% [markdown]
# ## Calibration
#
# `calibrate_friction` bisects φm until the mean angle is within 0.5° of the target. It first runs
# the two ends of its range (5° and 45°) and stops there if the target is not between them: a
# bisection on a curve that levels off below the target would only walk to the end of the range
# and return a meaningless "best". Full version only (each evaluation is two heaps).

# %%
if not QUICK:
    result = calibrate_friction(ReposeScenario(material="vestolen", **HOPPER), PAPER_REPOSE["vestolen"]["angle_deg"])
    print(f"vestolen: {result['message']}")
    print(f"best: phi_m = {result['phi_m']:.2f} deg gives {result['angle_deg']:.2f} deg")
    for step in result["history"]:
        print(f"  phi_m = {step['phi_m']:6.2f} deg -> {step['mean_deg']:.2f} +- {step['std_deg']:.2f} deg")
    figure = calibration_figure(result, PAPER_REPOSE["vestolen"], title="vestolen: phi_m for the paper's 33.5 deg heap")
    figure.savefig(OUT / "08_calibration.png", dpi=110)
    print(f"figure: {OUT / '08_calibration.png'}")
