# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Tutorial 6 — Damping against restitution
#
# The paper's argument (sections 1 and 2): many DEM studies of avalanches dissipate energy with
# Cundall's *local damping* (eq 7), a force opposing every body's motion,
#
# $$ F_d = -\chi\, |F|\, \mathrm{sign}(v), $$
#
# applied per component to the resultant force F (and moment). It is meant for quasi-static
# problems; in a flow it acts on *every* body at *every* step, also in free flight: a falling grain
# accelerates at g(1 − χ) instead of g. Banton et al. dissipate energy only where it is lost in
# nature, in the contacts, with a coefficient of rebound CR (eqs 8–9).
#
# One bounce cannot tell them apart: without gravity, local damping turns an elastic impact into one
# with (V_f/V_i)² = (1 − χ)/(1 + χ), exactly what `HystereticCR(CR=(1 − χ)/(1 + χ))` does. A flow
# can. We measure (1) the drag in free fall, (2) the single-bounce equivalence, (3) the same small
# avalanche with damping and with the equivalent restitution, including Crosta et al.'s χ = 0.03.

# %%
import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from contact_laws import HystereticCR, LinearElastic
from pydem_edu import CundallLocalDamping, Disc, Material, NoDamping, Simulation
from pydem_edu.measure.impacts import normal_impact
from pydem_edu.scenarios import at_rest, small_avalanche

QUICK = os.environ.get("PYDEM_EDU_FULL", "0") != "1"
OUT = Path(os.environ.get("PYDEM_EDU_TUTORIAL_OUT", "tutorial_output"))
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
# difference: at χ = 0.3 much of the damped mass never leaves the slope (a damping force of 0.3 |F|
# holds a grain on a 45° slope like extra friction). At χ = 0.03 (Crosta et al.) the drag in free
# fall is 3 % of g, paid during the whole descent; the difference in the deposit is small in this
# small, nearly elastic avalanche (its fastest grains reach the stop at the end of the run-out).

# %%
figure, axes = plt.subplots(1, 3, figsize=(16, 4.5), layout="constrained")
for chi, (t, v) in fall.items():
    axes[0].plot(t, v, label=f"chi = {chi:g}" if chi else "no damping")
axes[0].set_xlabel("time [s]")
axes[0].set_ylabel("falling speed [m/s]")
axes[0].set_title("Free fall: a = g(1 - chi)")
axes[0].legend(fontsize=8)
for k, (label, (t, centre_x, _)) in enumerate(runs.items()):
    axes[1].plot(t, centre_x, color=f"C{k // 2}", ls="-" if "damping" in label else "--", label=label)
axes[1].set_xlabel("time [s]")
axes[1].set_ylabel("x of the centre of the mass [m]")
axes[1].set_title("The same avalanche: damping (solid) and restitution (dashed)")
axes[1].legend(fontsize=8)
for k, (label, (_, _, centres)) in enumerate(runs.items()):
    axes[2].scatter(centres[:, 0], centres[:, 1] + 3.0 * k, s=4, color=f"C{k // 2}", label=label)
axes[2].set_xlabel("x [m]")
axes[2].set_ylabel("y [m] (each deposit raised 3 m)")
axes[2].set_title("Deposits at rest")
axes[2].legend(fontsize=7)
figure.savefig(OUT / "06_damping_against_restitution.png", dpi=110)
print(f"figure: {OUT / '06_damping_against_restitution.png'}")

# %% [markdown]
# **Try it**: run the full version (`PYDEM_EDU_FULL=1`), or put damping on *and* restitution, or
# set χ to the 0.7 that `AvalancheScenario` uses only while settling the mass in its box, before the
# release.
