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
# # Tutorial 7 — Damping against restitution
#
# **Learning objectives**: after this tutorial you will be able to
#
# * measure the drag that local damping puts on a grain in free flight, where no contact acts;
# * show that one bounce cannot tell damping from restitution (the same (V_f/V_i)²);
# * see how far apart the two are in a flow, and why: damping acts everywhere and all the time.
#
# **Prerequisites**: tutorial 1 (eqs 8–10 and one bounce) and tutorial 4 (the small avalanche).
# Physics: free fall, and the work of a force that opposes the motion.
#
# **Time** (wall time on the project's 2-core VM, measured on 2026-12-15 with the other core busy
# with a background sweep: upper bounds):
# quick version 5 s; full version 1.8 min (χ = 0.03, 0.1 and 0.3 in a larger avalanche; measured
# on 2026-12-14, docs/results/tutorials.md).
#
# The paper's argument (sections 1 and 2): many DEM studies of avalanches dissipate energy with
# Cundall's *local damping* (eq 7), a force opposing every body's motion,
#
# $$ F_{d,k} = -\chi\, |F_k|\, \mathrm{sign}(V_k), \qquad k = x, y, $$
#
# applied per component to the resultant force F (and likewise to the moment). It is meant for
# quasi-static problems; in a flow it acts on *every* body at *every* step, also in free flight: a
# falling grain accelerates at g(1 − χ) instead of g. Banton et al. dissipate energy only where it
# is lost in nature, in the contacts, with a coefficient of rebound CR (eqs 8–9).
#
# "Per component" matters: eq 7 takes, for k = x and for k = y separately, the k component of the
# resultant and the sign of the k component of the body's velocity. So it is not Galilean
# invariant: the velocity is measured against the fixed bed, and a grain carried along in a moving
# mass is braked against every push of its neighbours, which the same contact forces would not do
# seen from a frame moving with the mass (there the velocity, and its sign, are different). Nor is
# it rotation invariant: a grain moving along x with a resultant along y is not damped at all
# (χ|F_x| = 0 and sign(V_y) = 0), but turn the axes by 45° and both components of force and
# velocity are nonzero, and it is, by χ|F|. A physical dissipation depends on neither the frame's
# velocity nor its orientation.
#
# One bounce cannot tell them apart: without gravity, local damping turns an elastic impact into one
# with (V_f/V_i)² = (1 − χ)/(1 + χ), exactly what `HystereticCR(CR=(1 − χ)/(1 + χ))` does. A flow
# can. We measure (1) the drag in free fall, (2) the single-bounce equivalence, (3) the same small
# avalanche with damping and with the equivalent restitution, including Crosta et al.'s χ = 0.03.

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

from contact_laws import HystereticCR, LinearElastic
from pydem_edu import CundallLocalDamping, Disc, Material, NoDamping, Simulation
from pydem_edu.io.files import tutorial_output_directory
from pydem_edu.measure.impacts import normal_impact
from pydem_edu.scenarios import at_rest, small_avalanche

QUICK = os.environ.get("PYDEM_EDU_FULL", "0") != "1"
OUT = tutorial_output_directory()  # $PYDEM_EDU_TUTORIAL_OUT, or tutorial_output/ at the repository root
OUT.mkdir(parents=True, exist_ok=True)
CHIS = (0.03, 0.1, 0.3)

# %% [markdown]
# ## 1. Free fall under local damping
#
# A disc falls from rest for half a second with nothing to touch.

# %%
rock = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=25.0)
fall = {}
for chi in (0.0, *CHIS):
    sim = Simulation([Disc(0.3, rock, position=(0.0, 0.0))], [],
                     damping=CundallLocalDamping(chi) if chi else NoDamping(), dt=1e-4)
    times, speeds = [], []
    while sim.time < 0.5:
        sim.run(steps=50)
        times.append(sim.time)
        speeds.append(-sim.bodies.velocity[0, 1])
    fall[chi] = (np.array(times), np.array(speeds))
    acceleration = np.polyfit(fall[chi][0], fall[chi][1], 1)[0]
    print(f"chi = {chi:4.2f}: free-fall acceleration {acceleration:.4f} m/s^2, g(1 - chi) = {9.81 * (1 - chi):.4f}")

# %% [markdown]
# ## 2. One bounce: damping and restitution agree
#
# An elastic disc (`LinearElastic`) hits a wall at 2 m/s without gravity, under local damping χ;
# the same impact without damping under `HystereticCR(CR = (1 − χ)/(1 + χ))`.

# %%
for chi in CHIS:
    damped = normal_impact(LinearElastic(), damping=CundallLocalDamping(chi)).energy_ratio
    rebound = normal_impact(HystereticCR(CR=(1 - chi) / (1 + chi))).energy_ratio
    print(f"chi = {chi:4.2f}: (V_f/V_i)^2 with damping {damped:.4f}, with CR = (1-chi)/(1+chi) {rebound:.4f}, "
          f"(1-chi)/(1+chi) = {(1 - chi) / (1 + chi):.4f}")

# %% [markdown]
# ## 3. The same avalanche, two ways of losing energy
#
# `small_avalanche` releases layers of B clumps on a 45° slope, arc and run-out (the paper's
# Figure 2 shrunk about twenty-fold). For each χ we run it twice, to rest:
#
# * **damping**: contacts elastic in the normal direction (CR = 1), `CundallLocalDamping(χ)`;
# * **restitution**: no damping, CRd = CRs = (1 − χ)/(1 + χ): the same single-bounce loss.

# %%
size = {"n_rows": 4, "n_columns": 12} if QUICK else {"n_rows": 6, "n_columns": 20}
chis = (0.03, 0.3) if QUICK else CHIS
runs = {}
for chi in chis:
    cr = (1 - chi) / (1 + chi)
    for label, options in ((f"damping chi = {chi:g}", {"CRd": 1.0, "CRs": 1.0, "damping": CundallLocalDamping(chi)}),
                           (f"restitution CR = {cr:.3f}", {"CRd": cr, "CRs": cr})):
        sim = small_avalanche(**size, **options)
        times, centres_x = [0.0], [float(np.mean(sim.bodies.position[:, 0]))]
        every = max(1, round(0.1 / sim.dt))
        while sim.time < 60.0:
            sim.run(steps=every)
            times.append(sim.time)
            centres_x.append(float(np.mean(sim.bodies.position[:, 0])))
            if sim.time > 2.0 and at_rest(sim, speed=0.1):
                break
        runs[label] = (np.array(times), np.array(centres_x), sim.disc_positions.copy())
        print(f"{label:28s} centre of the mass at rest x = {centres_x[-1]:6.1f} m, after {times[-1]:5.1f} s")

# %% [markdown]
# Damping acts on the grains in flight and on the whole flowing mass at every step, so the damped
# mass is slower and stops shorter, for the same single-bounce loss. The larger χ, the larger the
# difference: at χ = 0.3 much of the damped mass never leaves the slope.
#
# That is not because a force of 0.3 |F| holds a grain the way friction does. One grain sliding
# alone down the 45° slope feels a resultant (gravity, the bed's reaction and friction) pointing
# down the slope, the way it moves; eq 7 takes χ|F_k| off each component, so the grain still
# accelerates, at (1 − χ) times its undamped rate, and where the resultant vanishes so does the
# damping. In a dense mass it is different. A grain's contact forces change from step to step as its
# neighbours push it this way and that, so the components F_k of its resultant swing through large
# values of either sign while their mean, which drives the grain down the slope, is small. The
# damping χ|F_k| follows the size of those swings, not their mean, and always opposes the grain's
# velocity: averaged over the fluctuations it is a resistance that does not depend on the speed,
# like friction, and once it exceeds the mean driving force it holds the grains on the slope.
#
# At χ = 0.03 (Crosta et al.) the drag in free fall is only 3 % of g, but it is paid during the whole
# descent, and the difference in the deposit is not small: in the full version the damped mass's
# centre comes to rest at x = 9.2 m, against 14.5 m with the matching restitution, 5.3 m shorter
# (docs/results/tutorials.md: the full runs of 2026-12-14, before the engine corrections of
# 2026-12-15, not yet re-run); in the quick version above (run of 2026-12-15, after the start-up
# fix), 11.3 m against 14.3 m. A drag of 3 % of g takes a fifth (quick) to more than a third (full)
# off the distance the centre travels beyond the foot of the arc (x = 0).

# %%
figure, axes = plt.subplots(1, 3, figsize=(16, 4.5), layout="constrained")
for chi, (t, v) in fall.items():
    axes[0].plot(t, v, label=f"chi = {chi:g}" if chi else "no damping")
axes[0].set_xlabel("time [s]")
axes[0].set_ylabel("falling speed [m/s]")
axes[0].set_title("Free fall: a = g(1 - chi)")
axes[0].legend(fontsize=8)
# a distinct colour for every run (damping and its matching restitution are told apart by colour,
# line style and marker; the legend pairs them by chi, in the order damping, restitution)
colour = {label: f"C{k % 10}" for k, label in enumerate(runs)}
for label, (t, centre_x, _) in runs.items():
    axes[1].plot(t, centre_x, color=colour[label], ls="-" if "damping" in label else "--", label=label)
axes[1].set_xlabel("time [s]")
axes[1].set_ylabel("x of the centre of the mass [m]")
axes[1].set_title("The same avalanche: damping (solid) and restitution (dashed)")
axes[1].legend(fontsize=8)
for k, (label, (_, _, centres)) in enumerate(runs.items()):
    axes[2].scatter(centres[:, 0], centres[:, 1] + 3.0 * k, s=6, color=colour[label],
                    marker="o" if "damping" in label else "^", label=label)
axes[2].set_xlabel("x [m]")
axes[2].set_ylabel("y [m] (each deposit raised 3 m)")
axes[2].set_title("Deposits at rest: damping (circles), restitution (triangles)")
axes[2].legend(fontsize=7)
figure.savefig(OUT / "07_damping_against_restitution.png", dpi=110)
print(f"figure: {OUT / '07_damping_against_restitution.png'}")

# %% [markdown]
# ## Paper and ours
#
# * **The paper's claim**: local damping (eq 7) "induces an artificial energy dissipation, causing
#   a nonphysical slowing down of the particles" (§2 [8]); hence restitution at the contacts.
# * **Ours**: a falling disc accelerates at g(1 − χ) (section 1); one elastic bounce under χ returns
#   (1 − χ)/(1 + χ), as CR = (1 − χ)/(1 + χ) does (section 2); the damped avalanche's centre stops
#   3 m (quick) to 5.3 m (full, before the engine corrections) short of the matching restitution's
#   (section 3).
# * **Status**: holds: the same energy in one bounce, a drag everywhere else.
# * **Why**: eq 7 acts on the resultant of every body at every step, in flight too, and on the
#   fluctuating contact forces of a dense mass; restitution acts only while a contact unloads.
# * **Test it**: Exercise 1 (a rotated frame: eq 7 is not rotation invariant); the slider below; the
#   quick avalanche with χ = 0.1.

# %% [markdown]
# ## Sliders: χ against CR
#
# Opened in JupyterLab (`pip install -e ".[notebooks]"`), the next cell gives a slider for Cundall's
# χ and draws a disc falling for half a second under it, beside free fall, and prints one elastic
# impact's (V_f/V_i)² under that χ against the CR = (1 − χ)/(1 + χ) that would dissipate the same in
# that impact. The same energy in one bounce; a drag everywhere else. As a script, or without
# ipywidgets, it draws χ = 0.3 once.

# %%
try:
    import ipywidgets
except ImportError:  # a script, or the test environment: no widgets
    ipywidgets = None


def draw_damping(chi=0.3):
    sim = Simulation([Disc(0.3, rock, position=(0.0, 0.0))], [], damping=CundallLocalDamping(chi) if chi else NoDamping(),
                     dt=1e-4)
    times, speeds = [0.0], [0.0]
    while sim.time < 0.5:
        sim.run(steps=50)
        times.append(sim.time)
        speeds.append(-sim.bodies.velocity[0, 1])
    damped = normal_impact(LinearElastic(), damping=CundallLocalDamping(chi)).energy_ratio if chi else 1.0
    _, ax = plt.subplots(figsize=(6, 4), layout="constrained")
    ax.plot(times, speeds, label=f"local damping chi = {chi:.2f}")
    ax.plot(times, 9.81 * np.array(times), "k--", label="free fall (restitution does not touch it)")
    ax.set(xlabel="time [s]", ylabel="falling speed [m/s]",
           title=f"one bounce: (Vf/Vi)^2 = {damped:.3f} with chi; CR = (1-chi)/(1+chi) = {(1 - chi) / (1 + chi):.3f}")
    ax.legend()
    plt.show()


if ipywidgets is not None:
    ipywidgets.interact(draw_damping, chi=ipywidgets.FloatSlider(value=0.3, min=0.0, max=0.9, step=0.01))
else:
    draw_damping()

# %% [markdown]
# ## Exercises
#
# Each exercise is a thing to change and a checkpoint: the cell's `assert` holds for the values
# given, and must still hold for yours. Answers, with the numbers we measured:
# `tutorials/answers/07_damping_against_restitution.md` (in the documentation site: Tutorials,
# Answers).
#
# **Exercise 1 — eq 7 depends on the axes.** Throw a disc horizontally at 5 m/s under gravity with
# χ = `CHI`, once in the usual axes and once with the whole problem (gravity and the throw) turned by
# `TURN` degrees; turn the second trajectory back and compare. A physical law gives the same path;
# local damping, applied per component, does not, except when the turn is a multiple of 90°. The
# checkpoint: the two paths part by more than 1 cm after 1 s at 45°, and coincide at 0° and 90°.

# %%
CHI, SPEED = 0.3, 5.0


def thrown(turn_deg: float) -> np.ndarray:
    """The disc's position after 1 s, thrown at SPEED along x' under gravity along -y' (axes turned by turn_deg),
    given back in the unturned axes [m]."""
    # rounded, so that a quarter turn is exact (cos 90 deg = 6e-17 in floating point would give the
    # throw a tiny x velocity, whose sign eq 7 then damps from the first step)
    c, s = round(np.cos(np.radians(turn_deg)), 12), round(np.sin(np.radians(turn_deg)), 12)
    turn = np.array([[c, -s], [s, c]])
    throw, gravity = turn @ np.array([SPEED, 0.0]), turn @ np.array([0.0, -9.81])
    sim = Simulation([Disc(0.3, rock, velocity=tuple(throw))], [], gravity=tuple(gravity),
                     damping=CundallLocalDamping(CHI))
    sim.run(duration=1.0)
    return turn.T @ sim.bodies.position[0]


for TURN in (0.0, 45.0, 90.0):
    print(f"turned by {TURN:4.0f} deg: the disc ends at {np.round(thrown(TURN), 4)} m (unturned axes)")
apart = {turn: float(np.hypot(*(thrown(turn) - thrown(0.0)))) for turn in (45.0, 90.0)}
print(f"distance from the unturned path after 1 s: {apart[45.0]:.4f} m at 45 deg, {apart[90.0]:.2e} m at 90 deg")
assert apart[45.0] > 0.01 and apart[90.0] < 1e-9

# %% [markdown]
# **Exercise 2 — which χ gives one bounce's CR?** Without gravity, local damping turns an elastic
# impact into one with (V_f/V_i)² = (1 − χ)/(1 + χ). Invert it: the χ that gives the CR = 0.2 of
# the paper's models 13-15, and check it with `normal_impact` at a fine time step (`dt_safety=0.025`:
# the damping force flips its sign at the turn of the impact somewhere inside a step, an error that
# shrinks with dt: +2.7 % at the default 0.1, +0.4 % at 0.025). The checkpoint: the measured ratio is
# within 1 % of CR.

# %%
CR = 0.2
chi_for_cr = (1.0 - CR) / (1.0 + CR)
ratio = normal_impact(LinearElastic(), damping=CundallLocalDamping(chi_for_cr), dt_safety=0.025).energy_ratio
print(f"chi = (1 - CR)/(1 + CR) = {chi_for_cr:.4f}: one elastic impact returns (V_f/V_i)^2 = {ratio:.4f} (CR = {CR})")
assert abs(ratio - CR) < 0.01 * CR

# %% [markdown]
# **Try it**: run the full version (`PYDEM_EDU_FULL=1`), or put damping on *and* restitution, or
# set χ to the 0.7 that `AvalancheScenario` uses only while settling the mass in its box, before the
# release.
