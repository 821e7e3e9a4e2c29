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

# %%

# %% [markdown]
# # Tutorial 3 — Mechanics and measurements (paper §2–3.1, eqs 1–6, Table 1)
#
# **Learning objectives**: after this tutorial you will be able to
#
# * draw the stick–slip loop of one contact (eqs 5–6) and read from its area the energy friction
#   dissipates;
# * combine two materials into one contact (eqs 1–3, springs in series) and predict how deep a grain
#   rests in its support;
# * say what limits the time step, what happens above the limit, and why the engine takes a tenth of
#   it;
# * explain why Table 1's particle stiffness, 1.5e3 N/m, cannot be used, and why the section 3
#   avalanche uses 3e8 N/m, a value chosen by measuring its fit to Table 2;
# * fill the release box by REDF and test the paper's claim that gravity does not change the packing;
# * measure what Table 2 reports, as the project defines it: the gap rules, L, F, G, σ, Lf, Tf of
#   the deposit and N_d, V_m, ζ in the window; and explain why a front measured by the gap rule
#   jumps.
#
# **Prerequisites**: tutorials 1 (the normal laws, eqs 8–10, and one impact) and 2 (discs and
# clumps). Physics: a spring's energy, Coulomb friction, the period of a mass on a spring.
#
# **Time** (wall time on the project's 2-core VM, measured on 2026-12-19 while another engineer's
# two-worker sweep shared it: upper bounds): quick version 8 s, the exercises included; full version
# 87 s (the release box packed at the paper's size, 1769 C particles, takes 73 s of it).
#
# Tutorials 4–6 run avalanches and set their numbers beside Table 2's. This one takes apart what they
# rest on, one piece per section, each measured: the tangential contact (eqs 5–6) and the pair rules
# (eqs 1–3) the paper states; the time step and the stiffness it does not discuss, and the one
# stiffness it prints that cannot be right; the REDF packing of the release box; and the
# measurements of section 3.1 and Table 2, with the rules the project had to choose where the paper
# leaves them open (docs/paper-notes.md, measurements). Every number quoted below was printed by the
# cells above it, in the quick version, on 2026-12-19; the full version's are marked as such.
#
# `QUICK = True` (the default) packs the quick version's box (particles three times the paper's
# size, as `pydem-edu table2 --quick` does) and uses fewer points in the sweeps; `PYDEM_EDU_FULL=1`
# packs the paper's own box.

# %%
import math
import os
import warnings

import matplotlib.pyplot as plt
import numpy as np

from contact_laws import Coulomb, LinearElastic
from contact_laws.base import ContactBatch, combined_friction, series_stiffness
from pydem_edu import CundallLocalDamping, Disc, Leapfrog, Material, PreflightError, Segment, Simulation, timestep
from pydem_edu.errors import AccuracyWarning
from pydem_edu.io.files import tutorial_output_directory
from pydem_edu.measure.deposit import deposit_metrics, front_position, gap_rule_extent, rear_position
from pydem_edu.measure.flow import SlopeWindow, coordination, flow_statistics, particle_view
from pydem_edu.measure.impacts import normal_impact
from pydem_edu.packing.redf import redf_pack
from pydem_edu.plot import draw_discs, draw_walls
from pydem_edu.scenarios import at_rest, small_avalanche
from pydem_edu.scenarios.avalanche import PARTICLE_TYPES, AvalancheScenario, build, prepare
from pydem_edu.state import assemble

QUICK = os.environ.get("PYDEM_EDU_FULL", "0") != "1"
OUT = tutorial_output_directory()  # $PYDEM_EDU_TUTORIAL_OUT, or tutorial_output/ at the repository root
OUT.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## One contact in shear: the stick–slip loop (eqs 5–6)
#
# The tangential force of a contact is a spring in the increments of the relative tangential
# displacement U_s, capped by a Coulomb slider:
#
# $$ \frac{dF_s}{dU_s} = K_s \quad \text{(eq 5)},
# \qquad |F_s| \le \max\left[R_s,\; F_n \tan\varphi_m\right] \quad \text{(eq 6)} .$$
#
# While |F_s| is below the cap the contact *sticks*: the spring stores energy and gives it back.
# At the cap it *slips*: the contact slides at constant force and the work done is lost, which is
# what the engine's ledger books as friction. `Coulomb` (`contact_laws/coulomb.py`) is this law;
# below we call it exactly as the engine does, on a `ContactBatch` of one contact, and drive U_s
# back and forth through two cycles at a constant normal force: the weight of an A disc per metre of
# thickness, F_n = ρπR²g, with φm = 25° and K_s = 7.5e7 N/m (two grains of k_s = 1.5e8 N/m in
# series, eq 2). F_s is the force on the first body, opposing its relative motion; we plot −F_s,
# the force needed to shear the contact. R_s = 0, as in all the paper's models (no cohesion).

# %%
K_S = float(series_stiffness(1.5e8, 1.5e8))  # two grains of k_s = 1.5e8 N/m in series (eq 2) [N/m]
F_N = 3283.0 * math.pi * 0.3**2 * 9.81  # the weight of an A disc [N per m of thickness]
PHI = 25.0  # phi_m [deg]
AMPLITUDES = (3e-5, 1e-4, 3e-4) if QUICK else (3e-5, 6e-5, 1e-4, 2e-4, 3e-4, 5e-4)


def shear_cycles(amplitude, ks=K_S, normal_force=F_N, phi_deg=PHI, Rs=0.0, cycles=2, steps_per_cycle=400):
    """Two sinusoidal cycles of tangential displacement U_s [m] of one contact under a constant normal force,
    through the law the engine calls (Coulomb.shear_force).  Returns U_s, the force -F_s needed to shear
    the contact [N], and the work that force did in the last cycle [J per m]: what friction dissipated."""
    law, one = Coulomb(Rs=Rs), np.ones(1)
    u = amplitude * np.sin(np.linspace(0.0, 2.0 * np.pi * cycles, cycles * steps_per_cycle + 1))
    history, force = law.new_history(1), [0.0]
    for du in np.diff(u):
        batch = ContactBatch(overlap=1e-4 * one, overlap_increment=0.0 * one, normal_rate=0.0 * one,
                             shear_increment=du * one, kn=7.5e7 * one, ks=ks * one,
                             tan_friction=math.tan(math.radians(phi_deg)) * one, effective_mass=928.0 * one, dt=1e-5)
        shear, history = law.shear_force(batch, normal_force * one, history)
        force.append(-float(shear[0]))  # F_s is the force on the first body, opposing its relative motion
    force = np.array(force)
    u_last, f_last = u[-steps_per_cycle - 1:], force[-steps_per_cycle - 1:]
    return u, force, float(np.sum(0.5 * (f_last[1:] + f_last[:-1]) * np.diff(u_last)))


limit = F_N * math.tan(math.radians(PHI))
print(f"F_n = {F_N:.0f} N, K_s = {K_S:.3g} N/m: F_s^max = F_n tan(phi_m) = {limit:.0f} N, reached after "
      f"U_s = F_s^max / K_s = {1e6 * limit / K_S:.1f} micrometres of elastic shear")
loops = {a: shear_cycles(a) for a in AMPLITUDES}
for a, (_, _, work) in loops.items():
    expected = 4.0 * limit * max(a - limit / K_S, 0.0)
    print(f"amplitude {1e6 * a:5.0f} um: friction took {work:7.4f} J per cycle (4 F_max (A - F_max/K_s) = {expected:7.4f} J)")

# %% [markdown]
# The loop is a parallelogram: up the spring's slope K_s, along the cap, down the slope, along the
# other cap. The contact starts to slip after F_max/K_s = 56.6 µm of elastic shear (F_max = 4246 N
# here). At an amplitude of 30 µm it never slips: the loop closes on itself as a line and friction
# takes nothing (0.0000 J per cycle). At 100 µm and 300 µm it takes 0.7368 J and 4.1337 J per cycle,
# the parallelogram's area 4 F_max (A − F_max/K_s) (0.7369 J and 4.1339 J; the difference is the
# sampling of the cycle in 400 steps). The shear spring's K_s sets only the elastic part, which is
# micrometres here: once grains slide by millimetres, as in a flow, the dissipation is nearly the
# rigid-plastic 4 F_max A, and K_s hardly matters to it (Exercise 1).

# %%
figure, (left, right) = plt.subplots(1, 2, figsize=(12, 4.4), layout="constrained")
for a, (u, force, work) in loops.items():
    left.plot(1e6 * u, 1e-3 * force, label=f"amplitude {1e6 * a:.0f} µm: {work:.3f} J per cycle")
for sign in (1, -1):
    left.axhline(sign * 1e-3 * limit, color="0.5", ls=":", lw=1)
left.text(0.02, 0.93, r"$\pm F_n \tan\varphi_m$ (eq 6)", transform=left.transAxes, fontsize=8, color="0.4")
left.set_xlabel("tangential displacement $U_s$ [µm]")
left.set_ylabel("force to shear the contact, $-F_s$ [kN per m]")
left.set_title("Stick-slip: the spring of eq 5 capped by eq 6")
left.legend(fontsize=8, loc="lower right")
span = np.linspace(0.0, 1.05 * max(AMPLITUDES), 200)
right.plot(1e6 * span, 4.0 * limit * np.maximum(span - limit / K_S, 0.0), color="0.4",
           label=r"$4 F_{max}(A - F_{max}/K_s)$, the parallelogram's area")
right.plot(1e6 * span, 4.0 * limit * span, color="0.7", ls="--", label=r"rigid-plastic, $4 F_{max} A$")
right.plot([1e6 * a for a in loops], [w for *_, w in loops.values()], "o", label="Coulomb law, measured")
right.set_xlabel("amplitude A [µm]")
right.set_ylabel("energy dissipated per cycle [J per m]")
right.set_title("Friction dissipates only when the contact slips")
right.legend(fontsize=8)
figure.savefig(OUT / "03_stick_slip.png", dpi=110)
print(f"figure: {OUT / '03_stick_slip.png'}")

# %% [markdown]
# ## Two materials, one contact: springs in series (eqs 1–3)
#
# Each material has its own stiffness; a contact between two of them is two springs in series,
#
# $$ K_n = \frac{k_{ni}\, k_{nj}}{k_{ni} + k_{nj}} \quad \text{(eq 1)}, \qquad
# K_s = \frac{k_{si}\, k_{sj}}{k_{si} + k_{sj}} \quad \text{(eq 2)}, \qquad
# \varphi_m = \min(\varphi_{mi}, \varphi_{mj}) \quad \text{(eq 3)}, $$
#
# and against the bed the substratum's k_ns, k_ss and δ take the place of particle j's
# (`series_stiffness` and `combined_friction` in `contact_laws/base.py`; eq 1 prints k_ni twice, a
# misprint: docs/paper-notes.md, misprints). Then we rest an A disc (k = 1.5e8 N/m) on beds from a
# hundred times softer to a hundred times stiffer than the grain, and read the overlap at rest:
# m g / K_n.

# %%
k, tan25, tan30 = 1.5e8, math.tan(math.radians(25.0)), math.tan(math.radians(30.0))
print(f"eq 1, two grains of k_n = {k:.2g} N/m:  K_n = {float(series_stiffness(k, k)):.3g} N/m")
print(f"eq 1, Table 1 as printed, grain on grain: K_n = {float(series_stiffness(1.5e3, 1.5e3)):.4g} N/m; "
      f"grain on the bed (k_ns = 1.5e8): K_n = {float(series_stiffness(1.5e3, 1.5e8)):.6g} N/m")
print(f"eq 2, Table 1 as printed, grain on the bed (k_ss = 1.5e3): K_s = {float(series_stiffness(1.5e3, 1.5e3)):.4g} N/m")
print(f"eq 1, the section 3 avalanche (3e8 N/m everywhere): K_n = {float(series_stiffness(3e8, 3e8)):.3g} N/m")
print(f"eq 3, phi_mi = 25 deg against delta = 30 deg: phi = "
      f"{math.degrees(math.atan(float(combined_friction(tan25, tan30)))):.1f} deg")

RATIOS = (0.01, 0.1, 1.0, 10.0, 100.0) if QUICK else tuple(np.logspace(-2, 2, 13))
grain = Material(density=3283.0, kn=k, ks=k, friction_deg=25.0)
resting = []
for ratio in RATIOS:
    bed = Material(kn=ratio * k, ks=ratio * k, friction_deg=25.0)
    sim = Simulation([Disc(0.3, grain, position=(0.0, 0.3))], [Segment((-2.0, 0.0), (2.0, 0.0), bed)],
                     damping=CundallLocalDamping(0.7))  # damping only to settle it quickly
    sim.run(duration=1.0)
    weight = float(sim.bodies.mass[0]) * 9.81
    resting.append(float(sim.contacts.overlap[0]))
    predicted = weight / float(series_stiffness(k, ratio * k))
    print(f"k_bed = {ratio:7.3g} k: overlap at rest {1e6 * resting[-1]:8.2f} um, m g / K_n (eq 1) "
          f"{1e6 * predicted:8.2f} um")

# %% [markdown]
# Two grains of 1.5e8 N/m meet with K_n = 7.5e7 N/m, half of either; the section 3 avalanche's
# 3e8 N/m gives 1.5e8 N/m. The softer spring sets the contact: on a bed a hundred times stiffer than
# the grain the disc rests 61.31 µm deep, m g/k of its own spring, and on one a hundred times softer
# 6.13 mm, m g/k_bed of the bed's. That is why Table 1's set cannot be rescued by its stiff bed:
# the grain's printed k_n = 1.5e3 N/m against the bed's 1.5e8 N/m gives K_n = 1499.99 N/m, the
# grain's own, and two grains meet at 750 N/m (the stiffness section below). Eq 3 takes the smaller angle:
# 25° for a grain of φm = 25° on a bed of δ = 30°. The measured overlaps are m g / K_n to the
# printed digits, except the softest bed's (6130.40 µm against 6131.44 µm: 1 s of damped settling
# leaves it 0.02 % short).

# %%
figure, ax = plt.subplots(figsize=(6.5, 4.4), layout="constrained")
ratio_line = np.logspace(-2.2, 2.2, 200)
ax.loglog(ratio_line, 1e6 * weight / series_stiffness(k, ratio_line * k), color="0.3", label="m g / K_n, K_n of eq 1")
ax.loglog(ratio_line, 1e6 * weight / (ratio_line * k), ":", color="0.6", label="m g / k_bed (the bed's spring alone)")
ax.axhline(1e6 * weight / k, ls="--", color="0.6", label="m g / k (the grain's spring alone)")
ax.loglog(RATIOS, 1e6 * np.array(resting), "o", label="measured: a disc at rest on the bed")
ax.set_xlabel("bed stiffness over grain stiffness, k_bed / k")
ax.set_ylabel("overlap at rest [µm]")
ax.set_title("Springs in series: the softer one sets the contact")
ax.legend(fontsize=8)
figure.savefig(OUT / "03_series.png", dpi=110)
print(f"figure: {OUT / '03_series.png'}")

# %% [markdown]
# ## The time step: stable, and accurate
#
# The engine integrates the motion with centred differences (`Leapfrog`, PFC2D's scheme). On a
# spring of frequency ω that scheme is stable only for ω Δt < 2: above it every step multiplies the
# error. For a contact the fastest frequency is ω = √(K w), with w the inverse effective mass the
# contact force sees; for a disc w = 3/m, not 1/m, because the tangential spring at the contact point
# pushes the disc *and* turns it (1/m + R²/I = 3/m). `pydem_edu/timestep.py` computes the limit
# Δt_crit = 2/ω over every kind of contact present, and the automatic time step is a tenth of it
# (`dt_safety = 0.1`). Each simulation reports it before the first step (`sim.preflight_report`)
# and refuses a `dt` above it. Then two experiments: the engine's own `Leapfrog` on a bare spring
# at ω Δt around 2, and one elastic impact (`normal_impact`) at steps from 0.05 to 1 of Δt_crit.
# The three coarsest of those steps are what the same pre-flight check warns about or refuses as
# inaccurate (below); the experiment turns the refusal off (`min_steps_per_contact=0`) to show what
# it prevents.

# %%
rock = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=25.0)
floor = [Segment((-2.0, 0.0), (2.0, 0.0), rock)]
sim = Simulation([Disc(0.3, rock, position=(0.0, 0.3))], floor)
print(sim.preflight_report)
mass, K = float(sim.bodies.mass[0]), float(series_stiffness(rock.kn, rock.kn))
print(f"2 / sqrt(K 3/m) = {2.0 / math.sqrt(3.0 * K / mass):.4g} s (rotation included); 2 / sqrt(K/m) = "
      f"{2.0 / math.sqrt(K / mass):.4g} s (the normal mode alone); pi sqrt(m/K) = {math.pi * math.sqrt(mass / K):.4g} s")
try:
    Simulation([Disc(0.3, rock, position=(0.0, 0.3))], floor, dt=1.05 * sim.preflight_report.stability_limit)
except PreflightError as error:
    print("refused:", error)


def leapfrog_spring(omega_dt, steps=60):
    """A disc on a linear spring K that also pulls (the contact's normal mode, with nothing else), advanced by
    the engine's own Leapfrog at dt = omega_dt / omega.  Returns the largest |y| / y_0 so far, from step 0 on."""
    state, *_ = assemble([Disc(0.3, rock, position=(0.0, 1e-4))])
    integrator, omega = Leapfrog(), math.sqrt(K / mass)

    def forces(s):
        return np.column_stack([np.zeros(1), -K * s.position[:, 1]]), np.zeros(1)

    excursion = [1.0]  # step 0: released from rest at y_0
    for _ in range(steps):
        integrator.step(state, forces, omega_dt / omega)
        excursion.append(abs(float(state.position[0, 1])) / 1e-4)
    return np.maximum.accumulate(excursion)


OMEGA_DT = (0.5, 1.5, 1.9, 2.05, 2.2)
spring = {w: leapfrog_spring(w) for w in OMEGA_DT}
for w, e in spring.items():
    print(f"omega dt = {w:4.2f}: largest |y|/y0 after {len(e) - 1} steps {e[-1]:.3g}")
SAFETY = (0.05, 0.1, 0.2, 0.4, 0.7, 1.0)


def preflight_verdict(steps_per_contact):
    """What the pre-flight check does by default with a time step of ``steps_per_contact`` T / dt."""
    if steps_per_contact < timestep.MIN_STEPS_PER_CONTACT:
        return "refused"
    return "warned (AccuracyWarning)" if steps_per_contact < timestep.ACCURATE_STEPS_PER_CONTACT else "accepted"


# 0.4 is warned and 0.7 and 1.0 refused by default (the text below): the refusal is turned off for the
# experiment, and its AccuracyWarnings are collected and the first printed, as one of its results
with warnings.catch_warnings(record=True) as warned:
    warnings.simplefilter("always", AccuracyWarning)
    impacts = [normal_impact(LinearElastic(), dt_safety=f, min_steps_per_contact=0.0) for f in SAFETY]
for f, i in zip(SAFETY, impacts, strict=True):
    print(f"dt = {f:4.2f} dt_crit = T / {i.steps_per_contact:4.1f}: an elastic impact lasts {i.steps_in_contact:3d} "
          f"steps, (V_f/V_i)^2 = {i.energy_ratio:.4f}; by default {preflight_verdict(i.steps_per_contact)}")
print(f"{len(warned)} AccuracyWarnings; the first: {warned[0].message}")

# %% [markdown]
# For an A disc on a bed of the same 1.5e8 N/m (K_n = 7.5e7 N/m) the limit is 4.062 ms, √3 below the
# normal mode's own 2√(m/K) = 7.036 ms, and a dt 5 % above it is refused with the limit in the
# message. On the bare spring, 60 steps of `Leapfrog` keep the excursion at its start (1) for
# ω Δt = 0.5 to 1.9; at 2.05 it has grown by 2.13e11, at 2.2 by 6.54e22: that is what "unstable"
# means, and why the engine will not take such a step.
#
# Stable is not accurate. A contact lasts π√(m/K) = 11.05 ms, 27.2 automatic steps: the elastic
# impact measured 27 steps in contact and (V_f/V_i)² = 1.0002. At 0.4 Δt_crit it lasts 6 steps and
# returns 1.0131, at Δt_crit 2 steps and 1.4147, 41 % more energy than it brought. (It is still
# stable there: the normal mode alone has √3 of margin.) Since both the contact's duration and the
# limit scale as √(m/K), the number of steps per impact does not depend on the size or the
# stiffness of the grains (Exercise 3), and neither does the accuracy bought by `dt_safety`.
#
# So the pre-flight check judges accuracy as well as stability: it counts the steps per contact,
# T / Δt with T = π√(m_eff/K) (π√3 / (2 dt_safety) for a disc), warns below 10 (an
# `AccuracyWarning`: one impact may be off by up to 2.4 %) and refuses below 6
# (`min_steps_per_contact`, a `PreflightError`: up to 18 % off, and energy created). For discs that
# is a warning above dt_safety = 0.27 and a refusal above 0.45: 0.4 is warned, 0.7 and 1.0 are
# refused (the grey bands of the figure). The cell above asked for them anyway with
# `min_steps_per_contact=0`, the switch for a study of the scheme itself, and collected the
# warnings it still gets instead of letting each cell print them; in a simulation of your own, keep
# the default and heed the warning.

# %%
figure, (left, right) = plt.subplots(1, 2, figsize=(12, 4.4), layout="constrained")
for w, e in spring.items():
    left.semilogy(np.arange(len(e)), e, label=rf"$\omega\,\Delta t$ = {w:g}")
left.set_xlabel("step")
left.set_ylabel("largest excursion so far, |y| / y$_0$")
left.set_title(r"Leapfrog on one spring: stable only for $\omega\,\Delta t$ < 2")
left.legend(fontsize=8)
right.semilogx(SAFETY, [i.energy_ratio for i in impacts], "o-")
for f, i in zip(SAFETY, impacts, strict=True):
    right.annotate(f"{i.steps_in_contact} steps", (f, i.energy_ratio), textcoords="offset points", xytext=(-14, 8),
                   fontsize=8)
right.axhline(1.0, color="0.6", lw=1)
per_unit_safety = sim.preflight_report.contact_period / sim.preflight_report.stability_limit  # steps x dt_safety
warned_from, refused_from = (per_unit_safety / n for n in (timestep.ACCURATE_STEPS_PER_CONTACT,
                                                           timestep.MIN_STEPS_PER_CONTACT))
right.axvspan(warned_from, refused_from, color="0.93", label="warned: < 10 steps per contact")
right.axvspan(refused_from, max(SAFETY) * 1.1, color="0.82", label="refused: < 6 steps per contact")
right.legend(fontsize=8, loc="upper left")
right.set_xlabel(r"$\Delta t$ / $\Delta t_{crit}$ (dt_safety)")
right.set_ylabel("$(V_f/V_i)^2$ of one elastic impact")
right.set_title("Stable is not accurate: one impact at coarser steps")
figure.savefig(OUT / "03_time_step.png", dpi=110)
print(f"figure: {OUT / '03_time_step.png'}")

# %% [markdown]
# ## The stiffness: Table 1's 1.5e3 N/m refused, and the one we use
#
# Table 1 prints k_ni = k_si = 1.5e3 N/m for the particles, k_ns = 1.5e8 N/m and k_ss = 1.5e3 N/m
# for the substratum. The paper does not discuss the choice; a DEM grain is "rigid" only while its
# overlaps stay a small fraction of its radius. Two things push grains into each other: their weight,
# in a deposit, and impacts, in a flow. Below, Table 1 as printed is handed to the section 3 scenario
# and to the engine, which both refuse it before doing anything; then we compute both overlaps over
# seven decades of stiffness, measure the impact overlap, and read what the stiffness costs in time
# steps.

# %%
PRINTED = {"kn": 1.5e3, "ks": 1.5e3, "kn_bed": 1.5e8, "ks_bed": 1.5e3}  # Table 1 as printed [N/m]
try:
    AvalancheScenario.from_preset("model3", **PRINTED)
except PreflightError as error:
    print("AvalancheScenario:", error)
try:
    soft = Material(density=3283.0, kn=1.5e3, ks=1.5e3)
    Simulation([Disc(0.3, soft, position=(0.0, 0.3))], [Segment((-2.0, 0.0), (2.0, 0.0), Material(kn=1.5e8, ks=1.5e3))])
except PreflightError as error:
    print("Simulation:", error)
ours = AvalancheScenario.from_preset("model3")
print(f"what the section 3 avalanche uses: kn = ks = {ours.kn:.2g}, kn_bed = ks_bed = {ours.kn_bed:.2g} N/m; "
      f"the engine's default Material: kn = ks = {Material().kn:.2g} N/m")

largest = PARTICLE_TYPES["C"]  # the largest C particle of 30 % dispersity: sizes x 1.3
heavy = 3283.0 * largest.area * 1.3**2
small_radius = min(r for *_, r in largest.discs) * 1.3
minimum = {cr: timestep.minimum_stiffness(heavy, small_radius, 9.81, 0.05, cr) for cr in (1.0, 0.2)}
print(f"largest C particle {heavy:.0f} kg, smaller disc {small_radius:.4f} m: smallest workable kn "
      f"{minimum[1.0]:.3g} N/m (CR = 1), {minimum[0.2]:.3g} N/m (CR = 0.2, resting on the secant of eq 9)")
KN_MEASURED = (1.5e7, 1.5e8, 3e8) if QUICK else (1.5e7, 6e7, 1.5e8, 3e8, 6e8, 2.4e9)
hits = {kn: normal_impact(LinearElastic(), speed=10.0, kn=kn) for kn in KN_MEASURED}
for kn, hit in hits.items():
    print(f"kn = {kn:.2g} N/m: an A disc hitting the bed at 10 m/s sinks {hit.max_overlap / 0.3:.4f} radii "
          f"(10 sqrt(rho pi / K_n) = {10.0 * math.sqrt(3283.0 * math.pi / (kn / 2)):.4f}); at 90 m/s: "
          f"{90.0 * math.sqrt(3283.0 * math.pi / (kn / 2)):.2f} radii")
steps_per_second = {}
for kn in (1.5e3, 1.5e5, 1.5e7, 1.5e8, 3e8, 1.5e10):
    material = Material(density=3283.0, kn=kn, ks=kn)
    probe = Simulation([Disc(0.3, material, position=(0.0, 0.3))], [Segment((-2.0, 0.0), (2.0, 0.0), material)],
                       max_self_weight_overlap=1e6)  # the check switched off, to read dt
    steps_per_second[kn] = 1.0 / probe.dt
print("time steps per simulated second (an A disc on the bed, dt_safety = 0.1): "
      + ", ".join(f"{s:.3g} at {kn:.2g} N/m" for kn, s in steps_per_second.items()))

# %% [markdown]
# Both refuse it, with the reason. The scenario checks its largest particle, a C pair of 2451 kg
# per metre at the top of the 30 % size range: on a 750 N/m contact it would sink 32.06 m, 110 radii
# of its smaller disc, into what it rests on (the limit is 0.05 radii). The engine's own check, on
# one A disc, finds 12.14 m, 40.5 radii. Grains that pass through each other by tens of radii are
# not grains; whatever value PFC2D ran with, it was not this one (docs/paper-notes.md, stiffness,
# reads a misprinted exponent as possible, but the paper does not say).
#
# The weight alone would allow much softer grains than we use: the scenario's smallest workable
# stiffness is 3.29e6 N/m with CR = 1, and 1.64e7 N/m with CR = 0.2, because a grain that comes to
# rest on the secant of eq 9 sinks 1/CR times deeper. Impacts decide. A grain hitting the bed at
# speed v sinks v√(ρπ/K_n) radii, whatever its size (measured at 10 m/s: 0.3710, 0.1173 and
# 0.0830 radii at 1.5e7, 1.5e8 and 3e8 N/m, the formula's 0.3708, 0.1173, 0.0829). The fastest
# grains of the paper-scale runs with CR = 1 reach 80–120 m/s (docs/section3.md, item 8); at 90 m/s
# that is 3.34 radii at 1.5e7 N/m, 1.06 at the engine's default 1.5e8 N/m and 0.75 at 3e8 N/m, the
# avalanche's choice. At 1.5e8 N/m some quick models ended with grains interpenetrating, and 2 of
# 6 paper-scale runs of C particles stopped with two of them overlapping by 1.5 radii, the limit
# at which a run stops with an error (docs/section3.md, "The stiffness").
#
# Beyond what the impacts need, the stiffness is a parameter we choose: the paper's printed value
# is unusable, and it gives no other. We chose it by measurement. Table 2's 16 models were run on
# five packings each at 6e8 N/m (docs/results/table2_stiffness/ensemble_6e8.md) and at 3e8 N/m
# (docs/results/table2_ensemble.md, run on 2026-12-18 and 19), and the two fit the paper about
# equally: L within 10 % of the paper's in 13 of the 16 models (6e8: 12), F within 2° in 13 (12),
# G within 10 % in all 16 at both; the rms relative error over the 16 models is 7.7 % (6e8: 8.8 %)
# for L, 6.8 % (7.4 %) for F, 2.6 % (2.6 %) for G, 3.6 % (2.8 %) for V_m and 7.8 % (5.8 %) for
# T_f. Where they part is at the 10 % line: models 12 and 15 are within it at 3e8 N/m and not at
# 6e8, model 8b the other way. Neither decides the paper's "L rises with φm = δ" (1.69 ± 3.5 m/deg
# at 3e8 N/m, 4.4 ± 2.9 at 6e8; tutorial 5). 3e8 N/m stays the avalanche's value because it fits
# as well as 6e8 N/m and its time step is √2 longer; it is a choice made by measurement, not
# derived. The price is deeper overlaps: the largest overlap of each of the 80 paper-scale runs at
# 3e8 N/m is 0.33–1.07 of the smaller radius (median 0.62), of the 16 quick models 0.45–1.09,
# below the 1.5 at which a run stops. The other price is the time
# step, which shrinks as 1/√k_n: 2.46e3 steps per simulated second at 1.5e8 N/m, 3.48e3 at
# 3e8 N/m, 7.78 at Table 1's value (if it could run).

# %%
kn_line = np.logspace(3, 10.3, 200)
figure, (left, right) = plt.subplots(1, 2, figsize=(12.5, 4.6), layout="constrained")
for cr, style in ((1.0, "-"), (0.2, "--")):
    left.loglog(kn_line, heavy * 9.81 / (cr * kn_line / 2) / small_radius, style, color="C0",
                label=f"self-weight overlap, largest C particle, CR = {cr:g}")
left.loglog(kn_line, 90.0 * np.sqrt(3283.0 * math.pi / (kn_line / 2)), color="C3", label="impact at 90 m/s")
left.loglog(kn_line, 10.0 * np.sqrt(3283.0 * math.pi / (kn_line / 2)), color="C1", label="impact at 10 m/s")
left.loglog(list(hits), [h.max_overlap / 0.3 for h in hits.values()], "o", color="C1", label="measured at 10 m/s")
for level, text in ((0.05, "pre-flight limit 0.05"), (1.5, "avalanche's max_overlap_fraction 1.5")):
    left.axhline(level, color="0.5", lw=0.8, ls=":")
    left.text(2e3, level * 1.15, text, fontsize=7, color="0.4")
for kn, text in ((1.5e3, "Table 1"), (minimum[0.2], "smallest workable"), (1.5e8, "engine"), (3e8, "avalanche")):
    left.axvline(kn, color="0.7", lw=0.8)
    left.text(kn * 1.1, 3e-4, text, rotation=90, fontsize=7, color="0.3")
left.set_ylim(1e-4, 300)
left.set_xlabel("k_n = k_n,bed [N/m] (K_n = k_n / 2, eq 1)")
left.set_ylabel("overlap / radius")
left.set_title("How far a stiffness lets grains sink into each other")
left.legend(fontsize=7, loc="upper right")
right.loglog(list(steps_per_second), list(steps_per_second.values()), "o-")
right.set_xlabel("k_n [N/m]")
right.set_ylabel("time steps per simulated second")
right.set_title(r"What it costs: $\Delta t \propto 1/\sqrt{k_n}$")
figure.savefig(OUT / "03_stiffness.png", dpi=110)
print(f"figure: {OUT / '03_stiffness.png'}")

# %% [markdown]
# ## REDF: filling the release box
#
# The paper fills its trapezoidal box by *radius expansion with decrease of friction* (REDF,
# Deluzarche et al. 2003; Chareyre and Villard 2005): small grains are placed at random, grown step
# by step, and whenever the pressure on the walls rises above a low limit their friction is lowered
# so that they slide past each other, until the asked porosity is reached at a low pressure
# (§2 [7]). `redf_pack` (`pydem_edu/packing/redf.py`) does this with the ordinary engine, no gravity:
# each stage grows the sizes (or holds them while the walls are pressed too hard), relaxes 100 steps
# with local damping (a preparation, not a flow) and measures the boundary pressure; past the limit,
# 1e-4 × k_n/2, the friction is halved, and once below 0.5° set to zero. The paper adds (§2 [7]):
# "Because of the low considered porosity value, applying gravity does not change the
# microstructure of the assembly of particles." We pack the box of model 3 (C particles), then
# settle it under gravity inside the box as the scenario does (`prepare`) and measure how far each
# particle moved.

# %%
scenario = AvalancheScenario.from_preset("model3", quick=QUICK)
packing = redf_pack(scenario.geometry.box_polygon(), scenario.shape, scenario.rock, porosity=scenario.porosity,
                    dispersity=scenario.dispersity, seed=scenario.seed, wall_material=scenario.bed)
summary, stages = packing.summary(), packing.stages
frictionless = next(k for k, s in enumerate(stages) if s["friction_deg"] == 0.0)
print(f"{summary['count']} C particles at porosity {summary['porosity']:.3f} in {summary['stages']} stages "
      f"({summary['steps']} steps, {summary['wall_time_s']:.1f} s); boundary pressure {summary['pressure_Pa'] / 1e3:.1f} kPa "
      f"(limit {1e-4 * 0.5 * scenario.kn / 1e3:.0f} kPa); friction zero from stage {frictionless + 1}, at "
      f"{stages[frictionless]['scale_factor']:.3f} of the full size (it started at {stages[0]['scale_factor']:.3f})")
before_sim, _ = build(scenario, packing)
before = particle_view(before_sim).position
prepared = prepare(scenario, packing)
after_view = particle_view(prepared.sim)
diameter = 2.0 * float(np.mean(prepared.sim.discs.radius))
moved = np.hypot(*(after_view.position - before).T) / diameter
contacts = prepared.sim.contacts
zeta_box = coordination(np.ones(len(after_view), dtype=bool), after_view.disc_particle, contacts.disc_a, contacts.disc_b)
print(f"under gravity, in the box, for {prepared.settle_time:.2f} s: the particles moved {moved.mean():.3f} mean disc "
      f"diameters on average (median {np.median(moved):.3f}, largest {moved.max():.2f}); contacts per particle at rest "
      f"{zeta_box:.2f}")

# %% [markdown]
# The quick box holds 182 C particles (three times the paper's size) at 24 % porosity: a box only
# about six particles thick cannot be packed to 18 % at a low pressure, which is why the quick
# scenario asks for less (docs/section3.md, item 10). REDF took 533 stages (53 300 steps, 1.5 s)
# and ended at 14.7 kPa, under its 15 kPa limit (1e-4 × k_n/2: it follows the stiffness). The
# friction did the work early: it was halved each time the walls felt the limit and was zero from
# stage 26 on, at 0.768 of the full size; the rest of the growth, from there to 1, was frictionless
# and slow. Under gravity, in 3.39 s of damped settling, the particles moved 0.289 mean disc
# diameters on average (median 0.204, largest 1.36): the grains near the box's downslope corner
# slid down into it (the figure's colours). At 24 % the paper's sentence does not hold. In the
# paper's own box at 18 % it does: the full version packed 1769 C particles (72.6 s, ending at
# 145.6 kPa, above the limit: REDF stops after 30 relaxations at full size when the pressure will
# not fall, the sign of a porosity at the edge of what two-disc particles reach) and gravity moved
# them by 0.094 diameters on average (median 0.083; the most, up to 1.87, in the box's sharp
# downslope corner) in 1.95 s of settling. (At 6e8 N/m, on 2026-12-15, the full version measured
# 0.022 diameters: four times less, but at either stiffness a small fraction of a diameter.)

# %%
figure, (left, right) = plt.subplots(1, 2, figsize=(13, 4.6), layout="constrained", width_ratios=(1.1, 1))
discs = draw_discs(left, prepared.sim.disc_positions, prepared.sim.discs.radius,
                   values=moved[after_view.disc_particle], vmin=0.0, vmax=max(0.5, float(np.percentile(moved, 95))))
figure.colorbar(discs, ax=left, label="moved under gravity [mean disc diameters]")
polygon = np.vstack([packing.polygon, packing.polygon[:1]])
left.plot(*polygon.T, color="0.2", lw=1)
left.set_aspect("equal")
left.autoscale_view()
left.set_title(f"REDF packing of the release box, {len(packing)} C particles, n = {packing.porosity:.2f}")
index = np.arange(1, len(stages) + 1)
right.plot(index, [s["scale_factor"] for s in stages], label="size factor (1 = full size)")
right.plot(index, [s["friction_deg"] / PHI for s in stages], label=f"friction / {PHI:g}°")
right.set_xlabel("REDF stage (100 steps each)")
right.set_ylim(0, 1.1)
twin = right.twinx()
twin.semilogy(index, [max(s["pressure_Pa"], 1.0) / (1e-4 * 0.5 * scenario.kn) for s in stages], color="C2", lw=0.6)
twin.axhline(1.0, color="C2", ls=":", lw=0.8)
twin.set_ylim(1e-3, 100)
twin.set_ylabel("boundary pressure / limit", color="C2")
right.legend(fontsize=8, loc="lower right")
right.set_title("Radius expansion with decrease of friction")
figure.savefig(OUT / "03_redf.png", dpi=110)
print(f"figure: {OUT / '03_redf.png'}")

# %% [markdown]
# ## What is measured: gap rules, L, F, G, σ, the window and ζ
#
# Table 2 describes each run by a few numbers, defined in §3.1 and the table's footnote; where the
# paper leaves a choice open the project made one (docs/paper-notes.md, measurements;
# `pydem_edu/measure/deposit.py` and `flow.py`):
#
# * **X_front, X_rear** (`gap_rule_extent`): the particles sorted by x are walked forward from the
#   median one; the first gap wider than **40** mean disc diameters ends the deposit, and X_front is
#   the last particle before it. Walking backward, a gap of **7.5** diameters gives X_rear. Lf =
#   X_front − X_rear.
# * **L** = X_front − x of the release box's upslope corner, and **F** = atan(H / L), the
#   Fahrböschung, H the drop from that corner to the bed under X_front (on the paper's site, once the
#   front is on the horizontal plane, the corner's height H = 364.6 m).
# * **G**, the travel angle: the slope of the line from the initial centre of mass G_i to the
#   deposit's G_f (mass-weighted; G_f over the particles between X_rear and X_front).
# * **σ**: the root-mean-square distance of the deposit's particles from their centre; **Tf** the
#   largest height of a particle's edge above the bed.
# * **The window**: a rectangle on the slope, centred where the slope is at H/3, 20 m long in the
#   paper's runs; at t_s (about 15 s in the paper) **N_d** is the number of particles in it (a pair
#   is one), **V_m** their mean speed and **ζ** the coordination number.
# * **ζ**: the text defines it as contacts over particles, the footnote as the mean number of
#   contacts per particle; the two differ by a factor of two, since a contact touches two particles.
#   The project takes the footnote's (each contact counted at both its particles; contacts with the
#   bed not counted).
#
# We measure all of them on the small avalanche of tutorials 4–6 (120 C pairs on a 45° slope,
# CRd = 0.5, CRs = 0.3): its "box corner" is the bed under the mass's upslope end, its window is 4 m
# long, at a third of that corner's height, and our t_s is the sample at which the window holds the
# most particles. The gap rule keeps the paper's 40 diameters (tutorials 4–6 use 10 in this small
# avalanche).

# %%
sim = small_avalanche(particle_type="C")  # CRd = 0.5, CRs = 0.3, 6 layers of 20 pairs
slope = sim.walls[1]  # the walls: ledge, slope, arc, flat, back stop, far stop
start = particle_view(sim)
diameter = 2.0 * float(np.mean(sim.discs.radius))
top, foot = np.asarray(slope.start), np.asarray(slope.end)
corner_x = float(start.position[:, 0].min())  # the upslope end of the mass, on the bed below it
corner = np.array([corner_x, top[1] + (corner_x - top[0]) * (foot[1] - top[1]) / (foot[0] - top[0])])
centre_start = np.average(start.position, axis=0, weights=start.mass)
window = SlopeWindow.on_slope(45.0, top, corner[1] / 3.0, width=4.0, depth=6.0)  # at H/3, scaled down
samples = []
while sim.time < 30.0:
    sim.run(duration=0.1)
    view, contacts = particle_view(sim), sim.contacts
    stats = flow_statistics(view, window, contacts.disc_a, contacts.disc_b, sim.time)
    samples.append({"time": sim.time, "N_d": stats.N_d, "V_m": stats.V_m, "zeta": stats.zeta,
                    "front": front_position(view.position[:, 0], diameter),
                    "rear": rear_position(view.position[:, 0], diameter), "discs": sim.disc_positions.copy(),
                    "inside": window.contains(view.position)[view.disc_particle]})
    if sim.time > 2.0 and at_rest(sim, speed=0.1):
        break
busiest = max(samples, key=lambda s: s["N_d"])  # our t_s: when the window holds the most particles
print(f"H = {corner[1]:.2f} m; at t_s = {busiest['time']:.1f} s the window holds N_d = {busiest['N_d']} particles, "
      f"V_m = {busiest['V_m']:.2f} m/s, zeta = {busiest['zeta']:.2f} contacts per particle (each contact counted at "
      f"both ends; contacts / particles = {busiest['zeta'] / 2:.2f})")
end = particle_view(sim)
deposit = deposit_metrics(end.position, end.radius, diameter, centre_start, corner, sim.walls[:4], masses=end.mass)
inside = (end.position[:, 0] >= deposit.X_rear) & (end.position[:, 0] <= deposit.X_front)
print(f"at rest after {sim.time:.1f} s: X_rear = {deposit.X_rear:.1f} m, X_front = {deposit.X_front:.1f} m, "
      f"L = {deposit.L:.1f} m, F = {deposit.F:.1f} deg, G = {deposit.G:.1f} deg, sigma = {deposit.sigma:.2f} m, "
      f"Lf = {deposit.Lf:.1f} m, Tf = {deposit.Tf:.2f} m; {100 * inside.mean():.0f} % of the particles in the deposit")
centre_end = np.average(end.position[inside], axis=0, weights=end.mass[inside])

# %% [markdown]
# The corner is H = 29.05 m above the flat. At t_s = 2.7 s the window holds N_d = 21 pairs moving at
# V_m = 10.41 m/s, with ζ = 3.76 contacts per particle in the footnote's reading, 1.88 in the
# text's: a dense flow (the paper's C-type models 3, 13: ζ = 2.4–2.6). The mass is at rest after
# 8.7 s: X_rear = −4.8 m (at the foot of the slope, just above the arc), X_front = 31.9 m (a grain
# ahead of the mass, within 40 diameters of it), so L = 63.4 m and F = 24.6°; the centre
# of mass travelled along G = 34.8°, steeper than F as in every row of Table 2 (the front runs
# further than the centre); σ = 7.74 m, Lf = 36.7 m, Tf = 3.63 m, and every particle lies in the
# deposit. The window's three curves show why t_s matters: N_d and ζ rise and fall as the mass
# passes through it within 4 s, while V_m keeps rising.

# %%
times = np.array([s["time"] for s in samples])
figure, axes = plt.subplots(1, 3, figsize=(16, 4.6), layout="constrained", width_ratios=(1, 0.8, 1.4))
ax = axes[0]
draw_discs(ax, busiest["discs"], sim.discs.radius, values=np.where(busiest["inside"], 1.0, 0.0), cmap="coolwarm",
           vmin=-0.2, vmax=1.2)
draw_walls(ax, sim.walls[:4])
ax.fill(*window.corners().T, facecolor="none", edgecolor="C2", lw=1.5)
ax.set_xlim(-40, 5)
ax.set_ylim(-2, 35)
ax.set_aspect("equal")
ax.set_title(f"t_s = {busiest['time']:.1f} s: the window on the slope at H/3")
ax = axes[1]
ax.plot(times, [s["N_d"] for s in samples], label="N_d (particles in the window)")
ax.plot(times, [s["V_m"] for s in samples], label="V_m [m/s]")
ax.plot(times, [5 * s["zeta"] for s in samples], label="5 ζ (ζ: contacts per particle)")
ax.axvline(busiest["time"], color="0.5", ls=":")
ax.set_xlim(0, 6)
ax.set_xlabel("time [s]")
ax.set_title("What the window sees")
ax.legend(fontsize=8)
ax = axes[2]
draw_discs(ax, samples[0]["discs"], sim.discs.radius).set_facecolor("0.85")
draw_discs(ax, sim.disc_positions, sim.discs.radius).set_facecolor("C0")
draw_walls(ax, sim.walls[:4])
ax.plot(*np.array([centre_start, centre_end]).T, "k-o", ms=4, label=f"G_i → G_f: G = {deposit.G:.1f}°")
ax.plot([corner[0], deposit.X_front], [corner[1], 0.0], "C3--", label=f"corner → X_front: F = {deposit.F:.1f}°")
ax.add_patch(plt.Circle(centre_end, deposit.sigma, fill=False, color="C2", label=f"σ = {deposit.sigma:.1f} m about G_f"))
for x, name in ((deposit.X_rear, "X_rear"), (deposit.X_front, "X_front")):
    ax.axvline(x, color="C1", lw=0.8)
    ax.text(x + 0.5, 25, name, color="C1", fontsize=8)
ax.annotate("", (deposit.X_front, 31), (corner[0], 31), arrowprops={"arrowstyle": "<->"})
ax.text(0.5 * (corner[0] + deposit.X_front), 32, f"L = {deposit.L:.1f} m", ha="center", fontsize=8)
ax.set_xlim(-40, 62)
ax.set_ylim(-2, 36)
ax.set_aspect("equal")
ax.set_title("Deposit at rest (grey: the mass at release)")
ax.legend(fontsize=8, loc="upper right")
figure.savefig(OUT / "03_measurements.png", dpi=110)
print(f"figure: {OUT / '03_measurements.png'}")

# %% [markdown]
# ## Why fronts jump
#
# The gap rule makes X_front a *discontinuous* function of the particles' positions. A grain, or a
# chain of grains each within 40 diameters of the next, belongs to the deposit however far the chain
# reaches; the moment one gap in it passes 40 diameters, everything beyond is cut off and the front
# falls back to the last grain before that gap, tens of metres at once. The reverse happens too: when
# the mass moves up to within 40 diameters of a grain lying ahead, the front leaps forward to it.
# Tutorial 9 meets such jumps in its chutes, and in Table 2 a few grains thrown ahead can move L by
# tens of metres between neighbouring models. A synthetic example shows it without any simulation:
# a mass 20 m long (grains 0.6 m across, so 40 diameters are 24 m) slides 60 m and stops, while two
# grains leave its front at t = 0: A fast (40 m/s, braking at 4 m/s²) and B slower (30 m/s, braking
# at 6 m/s², at rest after 5 s). We apply `gap_rule_extent` at every 0.02 s.

# %%
D = 0.6  # mean diameter [m]: the gap rule's 40 diameters are 24 m
mass_x0 = np.linspace(10.0, 30.0, 101)  # the mass, 20 m long, its front at 30 m


def travelled(t, speed, deceleration):
    """Distance [m] covered by time t [s] by something starting at ``speed`` [m/s] and braking to rest."""
    t = np.minimum(t, speed / deceleration)
    return speed * t - 0.5 * deceleration * t**2


CLOCK = np.arange(0.0, 12.0, 0.02)  # the sampling times [s]


def fronts(speed_b=30.0, gap_diameters=40.0, clock=CLOCK):
    """X_front [m] of the mass and grains A and B at each time of ``clock`` [s], and their positions."""
    rows = []
    for t in clock:
        shift = travelled(t, 12.0, 1.2)  # the mass slides on and stops after 10 s, 60 m further
        a = 30.0 + travelled(t, 40.0, 4.0)  # grain A, thrown ahead fast
        b = 30.0 + travelled(t, speed_b, 6.0)  # grain B, thrown ahead slower, braking harder
        _, front = gap_rule_extent(np.concatenate([mass_x0 + shift, [a, b]]), gap_diameters * D)
        rows.append((t, 30.0 + shift, a, b, front))
    return np.array(rows).T


clock, mass_front, grain_a, grain_b, front = fronts()
for j in np.flatnonzero(np.abs(np.diff(front)) > 5.0):
    print(f"t = {clock[j + 1]:5.2f} s: X_front jumps from {front[j]:6.1f} m to {front[j + 1]:6.1f} m")
print(f"at the end: mass front {mass_front[-1]:.1f} m, grain B {grain_b[-1]:.1f} m, grain A {grain_a[-1]:.1f} m; "
      f"X_front = {front[-1]:.1f} m")

# %% [markdown]
# For the first 1.7 s the front is grain A, 93 m out: A is within 24 m of B and B within 24 m of
# the mass, a chain. At 1.74 s B's lead over the mass passes 24 m, and X_front drops from 92.9 m to
# the mass's front at 49.1 m, 44 m at once, although no grain moved as much as a metre in that
# 0.02 s. It then follows the mass, until at 6.14 s the mass comes within 24 m of B, which has
# stopped at 105 m: the front leaps forward from 81.0 m to 105.0 m. At the end the mass's front is at
# 90 m, B at 105 m counts, A at 230 m does not, and X_front = 105 m. L, F and Lf inherit these jumps,
# which is why one run's L is a noisy number (Exercise 4) and why the project reports Table 2 also as
# an ensemble over packings (docs/results/table2_ensemble.md).

# %%
figure, ax = plt.subplots(figsize=(8, 4.6), layout="constrained")
ax.plot(clock, mass_front, color="0.5", label="front of the mass")
ax.plot(clock, grain_a, color="C1", lw=1, label="grain A")
ax.plot(clock, grain_b, color="C2", lw=1, label="grain B")
ax.fill_between(clock, mass_front, mass_front + 40.0 * D, color="0.9", label="within 40 diameters of the mass")
ax.plot(clock, front, color="C3", lw=2.5, alpha=0.8, label="X_front (gap rule, 40 diameters)")
ax.set_xlabel("time [s]")
ax.set_ylabel("x [m]")
ax.set_title("Why fronts jump: the gap rule follows whichever grains are within 40 diameters")
ax.legend(fontsize=8)
figure.savefig(OUT / "03_front_jumps.png", dpi=110)
print(f"figure: {OUT / '03_front_jumps.png'}")

# %% [markdown]
# ## Paper and ours
#
# * **The paper's claims**: Table 1's particle stiffness is k_ni = k_si = 1.5e3 N/m; "because of the
#   low considered porosity value, applying gravity does not change the microstructure" of the REDF
#   packing (§2 [7]); the 40-diameter front "in most cases corresponds to the distance below which
#   99% of the particles are located" (§3.1 [10]).
# * **Ours**: the printed stiffness is refused by the scenario (its largest particle would sink
#   110 radii) and by the engine (an A disc, 40.5 radii); we use 3e8 N/m in the section 3 avalanche
#   (K_n = 1.5e8 N/m), where a 90 m/s impact sinks 0.75 radii and the largest overlaps of the
#   paper-scale runs are 0.33–1.07 of the smaller radius, and the engine's default 1.5e8 N/m
#   elsewhere. 3e8 N/m is chosen by measurement, not derived: the two stiffnesses run on all of
#   Table 2 (3e8 and 6e8 N/m) fit the paper about equally (L within 10 % in 13 of 16 models against
#   12, F within 2° in 13 against 12), and 3e8 N/m has the √2 longer time step. In the paper's
#   box at 18 % (full version) gravity moves the packed particles by 0.094 diameters on average; in
#   the quick box at 24 %, by 0.289. In the small avalanche above every particle lies behind
#   X_front; in the synthetic example one grain moves X_front by 44 m and then by 24 m.
# * **Status**: the stiffness is a misprint we cannot recover (we do not know PFC2D's value, only
#   that this one cannot be it); ours is a chosen parameter, so where 3e8 and 6e8 N/m disagree
#   (whether models 8b, 12 and 15 fall within 10 % of the paper's L: tutorials 5 and 6) the
#   agreement with the paper is partly chosen, not predicted; the microstructure claim holds at the
#   paper's porosity, not at the quick version's; the 99 % claim holds in our small avalanche, but
#   the rule behind it makes L jump.
# * **Why**: overlaps of tens of radii are not contacts between rigid grains, and impacts at flow
#   speeds, not the weight, set the stiffness a flow needs; above that, the paper leaves the
#   stiffness open, and between 3e8 and 6e8 N/m it moves the means of L by about their scatter
#   or less; a dense packing has no room to rearrange under gravity, a loose one has; a threshold
#   on a gap is a step function of the positions.
# * **Test it**: Exercise 2 (the smallest stiffness each model accepts); the full version (the
#   paper's box); Exercise 4 (how little it takes to move the front).

# %% [markdown]
# ## Exercises
#
# Each exercise is a thing to change and a checkpoint: the cell's `assert` holds for the values
# given, and must still hold for yours. Answers, with the numbers we measured:
# `tutorials/answers/03_mechanics.md` (in the documentation site: Tutorials, Answers).
#
# **Exercise 1 — the energy of a stick–slip cycle.** Change the amplitude `AMPLITUDE`, the normal
# force `NORMAL_FORCE`, the friction angle `PHI_M`, the shear stiffness `KS` and the shear strength
# `RS` of eq 6 (the paper's models all have R_s = 0). The checkpoint: friction takes
# 4 F_max (A − F_max/K_s) per steady cycle, nothing below A = F_max/K_s, to within 1 % of
# 4 F_max A, with F_max = max[R_s, F_n tan φm]. Below what amplitude does a contact dissipate
# nothing? What does doubling K_s change, and what does doubling F_n change? What loop does
# R_s = 2 F_n tan φm give?

# %%
AMPLITUDE, NORMAL_FORCE, PHI_M, KS, RS = 2e-4, F_N, 25.0, K_S, 0.0
_, force, work = shear_cycles(AMPLITUDE, ks=KS, normal_force=NORMAL_FORCE, phi_deg=PHI_M, Rs=RS)
f_max = max(RS, NORMAL_FORCE * math.tan(math.radians(PHI_M)))
expected = 4.0 * f_max * max(AMPLITUDE - f_max / KS, 0.0)
print(f"A = {1e6 * AMPLITUDE:g} um, F_max = {f_max:.0f} N, K_s = {KS:.3g} N/m: friction took {work:.4f} J per cycle, "
      f"4 F_max (A - F_max/K_s) = {expected:.4f} J; the largest force {force.max():.0f} N")
assert abs(work - expected) < 0.01 * 4.0 * f_max * AMPLITUDE

# %% [markdown]
# **Exercise 2 — the smallest stiffness a model accepts.** `AvalancheScenario` refuses a stiffness
# under which its largest particle (size factor 1 + dispersity) would sink more than 0.05 of its
# smaller disc's radius into its support at rest, on the secant CR K_n of eq 9 if CR < 1. Work out
# that stiffness with `timestep.minimum_stiffness` for `MODEL` (try model 1, A discs, and model 15,
# CR = 0.2) and for the quick version's particles (`QUICK_SIZES = True`: three times the size). The
# checkpoint: the scenario accepts 1.01 times it and refuses 0.99 times it. How deep would a grain
# hitting the bed at 90 m/s sink at that stiffness? Why does the quick version need a stiffer spring?

# %%
MODEL, QUICK_SIZES = "model15", False
chosen = AvalancheScenario.from_preset(MODEL, quick=QUICK_SIZES)
size = 1.0 + chosen.dispersity  # the largest particle
particle_mass = chosen.density * math.pi * sum(r * r for *_, r in chosen.shape.discs) * size**2
radius = min(r for *_, r in chosen.shape.discs) * size
rest = min(chosen.CRd, chosen.CRs) if chosen.normal_law == "hysteretic_cr" else 1.0
needed = timestep.minimum_stiffness(particle_mass, radius, 9.81, 0.05, rest)


def accepted(kn):
    try:
        AvalancheScenario.from_preset(MODEL, quick=QUICK_SIZES, kn=kn, ks=kn, kn_bed=kn, ks_bed=kn)
    except PreflightError:
        return False
    return True


print(f"{MODEL}: largest particle {particle_mass:.0f} kg, smaller disc {radius:.4f} m, CR at rest {rest:g}: smallest "
      f"kn {needed:.3g} N/m; a 90 m/s impact would sink {90.0 * math.sqrt(chosen.density * math.pi / (needed / 2)):.2f} "
      "radii there")
assert accepted(1.01 * needed) and not accepted(0.99 * needed)

# %% [markdown]
# **Exercise 3 — steps per impact do not depend on the grains.** Run one elastic impact
# (`normal_impact`) for grains of very different size and stiffness, against the bed and head-on
# between two grains (`against_wall=False`), at the time step `SAFETY` of the stability limit (up to
# 0.45: a coarser one is refused, and above 0.27 each impact is warned, as above). The checkpoint:
# each lasts π√3 / (2 × SAFETY) steps (27.2 at the default 0.1), to within one step. Why √3? Why
# can the engine choose dt_safety once for every material?

# %%
SAFETY = 0.1
GRAINS = ((0.3, 1.5e8), (0.003, 1e6), (3.0, 3e8))  # (radius [m], k_n [N/m]): a rock, a glass bead, a boulder
predicted_steps = math.pi * math.sqrt(3.0) / (2.0 * SAFETY)
for radius, kn in GRAINS:
    for on_bed in (True, False):
        hit = normal_impact(LinearElastic(), radius=radius, kn=kn, dt_safety=SAFETY, against_wall=on_bed)
        print(f"R = {radius:5g} m, k_n = {kn:.2g} N/m, {'on the bed' if on_bed else 'head-on   '}: "
              f"{hit.steps_in_contact} steps in contact (pi sqrt(3) / (2 dt_safety) = {predicted_steps:.1f}), "
              f"(V_f/V_i)^2 = {hit.energy_ratio:.4f}")
        assert abs(hit.steps_in_contact - predicted_steps) <= 1.0

# %% [markdown]
# **Exercise 4 — how little it takes to move the front.** In the synthetic example above, grain B
# leaves at 30 m/s and, at rest, lies within 40 diameters of the mass: it is the front. Change its
# launch speed (`SPEEDS_B`, m/s) and the threshold `GAP_DIAMETERS` (try 10, the small avalanche's
# rule in tutorials 4–6, and 100). The checkpoint: at the end X_front is B's resting place when B
# lies within the gap of the mass's front, and the mass's front otherwise; and a change of B's
# speed from 31.5 to 32 m/s moves the final front by more than 20 m, a third of the mass's whole
# travel. At what speed of B does the final front jump, and why can the jump never be much more
# than the gap itself once B is the only grain beyond the mass?

# %%
SPEEDS_B, GAP_DIAMETERS = (30.0, 31.5, 32.0), 40.0
finals = {}
for speed in SPEEDS_B:
    _, mass_end, _, b_end, x_front = (row[-1] for row in fronts(speed_b=speed, gap_diameters=GAP_DIAMETERS))
    finals[speed] = x_front
    print(f"B at {speed:4.1f} m/s stops at {b_end:6.1f} m, {b_end - mass_end:5.1f} m ahead of the mass: "
          f"final X_front = {x_front:6.1f} m")
    assert x_front == (b_end if b_end - mass_end <= GAP_DIAMETERS * D else mass_end)
if GAP_DIAMETERS == 40.0 and {31.5, 32.0} <= set(finals):
    assert finals[31.5] - finals[32.0] > 20.0
