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
# # Tutorial 1 — Contact laws and one bounce
#
# **Learning objectives**: after this tutorial you will be able to
#
# * read a force–overlap loop: the area inside it is the energy one impact dissipates;
# * see how eqs 8–9 (a force drop at the turning point) differ from a continuous hysteretic law and
#   from a viscous dashpot that lose the same energy;
# * measure eq 10, (V_f/V_i)² = CR, and know where it holds (an isolated impact, no gravity).
#
# **Prerequisites**: none; this is the first tutorial. Physics: the energy of a spring, K U²/2, and
# of a moving body, m v²/2; what a coefficient of restitution measures.
#
# **Time** (wall time on the project's 2-core VM, measured on 2026-12-15 with the other core busy
# with a background sweep: upper bounds):
# quick version 1.9 s; full version (ten values of CR instead of four) not measured.
#
# Banton et al. (2009) replace the usual viscous damping of DEM by a *hysteretic* normal law: a
# contact loads along the spring K_n (eq 8, dF_n = K_n dU_n) and unloads along the secant
# F_n = CR K_n U_n (eq 9). The energy given back is CR times the energy stored, so one bounce returns
#
# $$ \left(\frac{V_f}{V_i}\right)^2 = CR \qquad \text{(eq 10)}. $$
#
# Here we draw the force–overlap loop of four laws of `contact_laws/` for one impact of a disc on a
# wall, and then measure (V_f/V_i)² against CR.
#
# * `LinearElastic` (eq 4): F_n = K_n U_n, the loop is a line, nothing is lost.
# * `HystereticCR` (eqs 8–9): load along K_n, drop to the secant at the turning point, unload on it.
# * `WaltonBraun`: the continuous twin: unload and reload along K_n / CR, no force drop.
# * `LinearDashpot`: a spring and a viscous dashpot set for a restitution e; the loop is an ellipse-like
#   curve that ends in tension (the force is not clipped at zero), and (V_f/V_i)² = e².
#
# `QUICK = True` (the default) uses fewer CR values; set the environment variable
# `PYDEM_EDU_FULL=1` for the full figure.

# %%
import os
import warnings

import matplotlib.pyplot as plt
import numpy as np

from contact_laws import ContactModel, Frictionless, HystereticCR, LinearDashpot, LinearElastic, WaltonBraun
from pydem_edu import Disc, Material, Segment, Simulation
from pydem_edu.errors import AccuracyWarning
from pydem_edu.io.files import tutorial_output_directory
from pydem_edu.measure.impacts import normal_impact

QUICK = os.environ.get("PYDEM_EDU_FULL", "0") != "1"
OUT = tutorial_output_directory()  # $PYDEM_EDU_TUTORIAL_OUT, or tutorial_output/ at the repository root
OUT.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## One impact, step by step
#
# A disc of radius 0.3 m (the paper's A particle, density 3283 kg/m³) hits a wall at 2 m/s, without
# gravity or friction. Disc and wall both have k_n = 1.5e8 N/m, so the contact stiffness is
# K_n = 7.5e7 N/m (eq 1, springs in series). We step the simulation by hand and read the contact's
# overlap U_n and normal force F_n after every step from `sim.contacts`.

# %%
rock = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=0.0)


def force_overlap_loop(law, speed=2.0, dt_safety=0.1):
    """Overlap [m] and normal force [N] at every step of one impact at ``speed`` [m/s], and the energy ratio."""
    model = ContactModel(law, Frictionless())
    sim = Simulation([Disc(0.3, rock, position=(0.0, 0.3003), velocity=(0.0, -speed))],
                     [Segment((-3.0, 0.0), (3.0, 0.0), rock)], particle_model=model, wall_model=model,
                     gravity=(0.0, 0.0), dt_safety=dt_safety)
    overlaps, forces, touched = [0.0], [0.0], False
    while True:
        sim.step()
        contacts = sim.contacts
        if len(contacts):
            touched = True
            overlaps.append(float(contacts.overlap[0]))
            forces.append(float(contacts.normal_force[0]))
        elif touched:
            break
    overlaps.append(0.0)
    forces.append(0.0)
    ratio = (sim.bodies.velocity[0, 1] / speed) ** 2
    return np.array(overlaps), np.array(forces), ratio


laws = {"LinearElastic": LinearElastic(), "HystereticCR(CR=0.3)": HystereticCR(CR=0.3),
        "WaltonBraun(CR=0.3)": WaltonBraun(CR=0.3), "LinearDashpot(e=0.3**0.5)": LinearDashpot(e=0.3**0.5)}
loops = {name: force_overlap_loop(law) for name, law in laws.items()}
for name, (_, force, ratio) in loops.items():
    print(f"{name:28s} (V_f/V_i)^2 = {ratio:.4f}, smallest F_n during the contact {force.min() / 1e3:8.2f} kN per m")

# %% [markdown]
# The area inside each loop is the energy the contact dissipated. The hysteretic laws and the
# dashpot set for e² = 0.3 lose the same 70 % of the impact energy, by different paths:
# `HystereticCR` at the turning point, where its force drops from K_n U_max to the secant
# CR K_n U_max before it unloads along the secant; `WaltonBraun` without a drop, by unloading along
# the stiffer K_n / CR; the dashpot all along the loading and unloading. The dashpot's loop ends
# below zero, in tension: as the disc leaves, the overlap is small but still shrinking fast, so the
# damping term c_n dU_n/dt outweighs the spring K_n U_n and the contact *pulls* on the disc for its
# last steps (the printout's smallest F_n is negative). `LinearDashpot` does not clip the force at
# zero, as LAMMPS's `gran/hooke`, the standard linear spring–dashpot, does not by default: that is
# what makes its restitution exactly e. A real contact cannot pull; a dashpot clipped at zero would
# return a little more than e², since the pull it drops would have slowed the disc's departure.
#
# ## (V_f/V_i)² against CR
#
# `normal_impact` (in `pydem_edu.measure.impacts`) runs one such impact and measures the energy
# ratio of the normal velocity. At the automatic time step (0.1 of the stability limit) the
# hysteretic laws return CR to better than a tenth of a percent (the turning point of eq 9 is
# resolved inside its step, see docs/concepts.md); the dashpot is off by a few percent, the error of
# its first touch, which shrinks only in proportion to the time step (Exercise 2).

# %%
crs = np.array([0.1, 0.3, 0.6, 1.0]) if QUICK else np.linspace(0.1, 1.0, 10)
measured = {name: [normal_impact(make(cr)).energy_ratio for cr in crs]
            for name, make in (("HystereticCR", lambda cr: HystereticCR(CR=cr)),
                               ("WaltonBraun", lambda cr: WaltonBraun(CR=cr)),
                               ("LinearDashpot(e = sqrt(CR))", lambda cr: LinearDashpot(e=float(np.sqrt(cr)))))}
for name, values in measured.items():
    worst = max(abs(v - cr) / cr for v, cr in zip(values, crs, strict=True))
    print(f"{name:28s} largest relative error of (V_f/V_i)^2 against CR: {100 * worst:.2f} %")

# %%
figure, (left, right) = plt.subplots(1, 2, figsize=(12, 4.5), layout="constrained")
for name, (overlap, force, ratio) in loops.items():
    left.plot(1e3 * overlap, 1e-3 * force, ".-", ms=2, label=f"{name}: $(V_f/V_i)^2$ = {ratio:.3f}")
left.set_xlabel("overlap $U_n$ [mm]")
left.set_ylabel("normal force $F_n$ [kN per m]")
left.set_title("Force-overlap loops of one impact at 2 m/s")
left.legend(fontsize=8)
right.plot([0, 1], [0, 1], color="0.6", lw=1, label="eq 10: $(V_f/V_i)^2$ = CR")
for (name, values), marker in zip(measured.items(), "osd", strict=True):
    right.plot(crs, values, marker, label=name)
right.set_xlabel("CR")
right.set_ylabel("measured $(V_f/V_i)^2$")
right.set_title("One impact's energy ratio against CR")
right.legend(fontsize=8)
figure.savefig(OUT / "01_contact_laws.png", dpi=110)
print(f"figure: {OUT / '01_contact_laws.png'}")

# %% [markdown]
# ## Paper and ours
#
# * **The paper's claim**: a bounce off the substratum returns CR = (V_f/V_i)² (eq 10), which "can
#   also be expressed as the ratio of the bounce and drop heights" (§2 [9]).
# * **Ours**: eqs 8–9 return (V_f/V_i)² = CR within 0.2 % at the automatic time step, at any speed
#   (above; `contact_laws.testing`); dropped from 1 m under gravity, h₁/h₀ = 0.187 at CR = 0.2
#   (Exercise 3).
# * **Status**: eq 10 holds for an isolated impact; the height ratio falls a little below CR.
# * **Why**: gravity works on the disc while it sinks into the floor (m g U_max on loading), and the
#   secant of eq 9 does not give that work back: a loss of order U_max/h₀.
# * **Test it**: Exercise 3 with other drop heights and stiffnesses: the gap should shrink as U_max/h₀ does.

# %% [markdown]
# ## Sliders: one impact as you choose it
#
# Opened in JupyterLab (`pip install -e ".[notebooks]"`), the next cell gives sliders for the law, its
# CR, the impact speed and the time step (`dt_safety`, the fraction of the stability limit), and
# draws the force–overlap loop with the measured (V_f/V_i)². Things to look for: the loop's area
# against CR; the dashpot's force jump at touch and its tension at the end; the rebound that does
# not depend on the speed for these laws; the error that grows with the time step. As a script, or
# without ipywidgets, the cell draws the default impact once.
#
# The time step slider stops at 0.4. The engine judges a time step by the steps one contact lasts
# (π√3 / (2 dt_safety) for a disc: 27 at the default 0.1; tutorial 3 explains it): above
# dt_safety = 0.27, fewer than 10 steps, one impact may be off by a few percent and the engine
# says so with an `AccuracyWarning`, which appears under the figure at the slider's last two
# values (0.32 and 0.4); above 0.45, fewer than 6 steps, it refuses to run.

# %%
try:
    import ipywidgets
except ImportError:  # a script, or the test environment: no widgets
    ipywidgets = None

MAKE_LAW = {"HystereticCR": lambda cr: HystereticCR(CR=cr), "WaltonBraun": lambda cr: WaltonBraun(CR=cr),
            "LinearDashpot": lambda cr: LinearDashpot(e=cr**0.5)}


def draw_impact(law="HystereticCR", CR=0.3, speed=2.0, dt_safety=0.1):
    overlap, force, ratio = force_overlap_loop(MAKE_LAW[law](CR), speed=speed, dt_safety=dt_safety)
    _, ax = plt.subplots(figsize=(6, 4), layout="constrained")
    ax.plot(1e3 * overlap, force / 1e3, marker=".", markersize=3)
    ax.set(xlabel="overlap U_n [mm]", ylabel="F_n [kN per m]",
           title=f"{law}, CR = {CR:.2f}, {speed:g} m/s, dt_safety = {dt_safety:g}: (V_f/V_i)^2 = {ratio:.4f}")
    plt.show()
    return ratio


if ipywidgets is not None:
    ipywidgets.interact(draw_impact, law=list(MAKE_LAW), CR=ipywidgets.FloatSlider(value=0.3, min=0.05, max=1.0, step=0.05),
                        speed=ipywidgets.FloatSlider(value=2.0, min=0.5, max=10.0, step=0.5),
                        dt_safety=ipywidgets.FloatLogSlider(value=0.1, base=10, min=-2, max=-0.4, step=0.1))
else:
    print(f"(V_f/V_i)^2 = {draw_impact():.4f} (the sliders need ipywidgets: pip install -e \".[notebooks]\")")

# %% [markdown]
# ## Exercises
#
# Each exercise is a thing to change and a checkpoint: the cell's `assert` holds for the values
# given, and must still hold for yours. Answers, with the numbers we measured:
# `tutorials/answers/01_contact_laws.md` (in the documentation site: Tutorials, Answers).
#
# **Exercise 1 — eq 10 has no speed in it.** Change `SPEEDS` (m/s; try 0.1 or 20) and `CR`. The
# energy ratio of one impact stays CR. Why does the overlap at the turning point not matter?

# %%
SPEEDS, CR = (0.5, 2.0, 8.0), 0.3
ratios = [normal_impact(HystereticCR(CR=CR), speed=speed).energy_ratio for speed in SPEEDS]
print("(V_f/V_i)^2 at", SPEEDS, "m/s:", [f"{r:.5f}" for r in ratios])
assert all(abs(r - CR) < 0.01 * CR for r in ratios), "eq 10: one impact returns CR at any speed"

# %% [markdown]
# **Exercise 2 — the time step of one impact.** `dt_safety` is the time step as a fraction of the
# stability limit (0.1 by default). Make it coarser and finer and watch how fast each law's error
# falls. The checkpoint: the hysteretic law's error at the finest step is below 0.1 % and smaller
# than at the coarsest. Which law converges only to first order, and why (look at its first touch
# in docs/concepts.md)?
#
# The coarsest step, 0.4, is outside the range the engine counts as accurate (6.8 steps per
# contact, fewer than 10; the sliders above): each of its three impacts is warned, on purpose, so
# the cell collects the `AccuracyWarning`s and prints how many there were instead of three long
# messages. Coarser than 0.45 the engine refuses (a `PreflightError`); tutorial 3 shows why.

# %%
STEPS = (0.4, 0.2, 0.1, 0.05)
with warnings.catch_warnings(record=True) as warned:  # the warnings of the 0.4 impacts (the text above)
    warnings.simplefilter("always", AccuracyWarning)
    impacts = {name: [normal_impact(make(), dt_safety=f) for f in STEPS]
               for name, make in (("HystereticCR", lambda: HystereticCR(CR=0.3)),
                                  ("WaltonBraun", lambda: WaltonBraun(CR=0.3)),
                                  ("LinearDashpot", lambda: LinearDashpot(e=0.3**0.5)))}
errors = {name: [abs(i.energy_ratio - 0.3) / 0.3 for i in hits] for name, hits in impacts.items()}
for name, values in errors.items():
    print(f"{name:14s} relative error at dt_safety {STEPS}: " + ", ".join(f"{100 * e:.3f} %" for e in values))
print("steps per contact (the engine's count, T / dt): "
      + ", ".join(f"{i.steps_per_contact:.1f}" for i in impacts["HystereticCR"]))
print(f"{len(warned)} AccuracyWarnings: one for each impact with fewer than 10 steps per contact")
finest, coarsest = errors["HystereticCR"][STEPS.index(min(STEPS))], errors["HystereticCR"][STEPS.index(max(STEPS))]
assert finest < 1e-3 and finest < coarsest

# %% [markdown]
# **Exercise 3 — a bounce with gravity.** Drop the disc from 1 m onto the floor, with gravity, and
# measure the rebound height over the drop height, h₁/h₀. With CR = 1 it is 1; with CR = 0.2 it is
# a little *less* than 0.2. Change `CR` and the drop height `DROP`: by how much does h₁/h₀ fall below
# CR, and does it depend on the drop height? (Hint: gravity works on the disc while it sinks into
# the floor, and the secant unloading of eq 9 does not give that work back.)

# %%
CR, DROP = 0.2, 1.0
model = ContactModel(HystereticCR(CR=CR), Frictionless())
sim = Simulation([Disc(0.3, rock, position=(0.0, 0.3 + DROP))], [Segment((-5.0, 0.0), (5.0, 0.0), rock)],
                 particle_model=model, wall_model=model)
sim.run(until=lambda s: s.bodies.velocity[0, 1] > 0.0, check_every=1, max_duration=2.0)  # down, and back up
sim.run(until=lambda s: s.bodies.velocity[0, 1] < 0.0, check_every=1, max_duration=2.0)  # to the top
rebound = (sim.bodies.position[0, 1] - 0.3) / DROP
print(f"h1/h0 = {rebound:.4f} for CR = {CR}")
assert 0.85 * CR < rebound <= CR + 1e-3, "with gravity, a bounce returns a little less than CR"
