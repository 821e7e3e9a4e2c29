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
# # Tutorial 2 — Bodies: disc, clump, cluster; rolling against sliding
#
# **Learning objectives**: after this tutorial you will be able to
#
# * build the paper's particle types A, B and C and compute their shape factor S_f;
# * measure the acceleration of a rolling disc and of sliding clumps on an incline and compare them
#   with the closed forms below;
# * see why the ability to roll decides how far the paper's avalanches run (A > B > C);
# * find, with the sliders, the incline at which a disc starts to slip and a clump tips over.
#
# **Prerequisites**: tutorial 1 (the contact laws the bodies touch the incline with). Physics:
# Coulomb friction, and the moment of inertia of a disc (for rolling without slipping).
#
# **Time** (wall time on the project's 2-core VM, measured on 2026-12-15 with the other core busy
# with a background sweep: upper bounds):
# quick version 3 s (1.7 s of CPU), the sliders' default run included; full version (1.5 s of motion
# instead of 0.6 s) not measured.
#
# The paper's three particle types (section 3.2, Figure 3):
#
# * **A**: a disc of radius R = 0.3 m;
# * **B**: a *clump*, two discs of radius R whose centres are 0.36 m apart, joined rigidly;
# * **C**: two discs of 0.3 m and 0.225 m in contact, "jointed together by rigid contact laws"
#   (a `Cluster` with a bond, or, as the section 3 scenario builds it by default, a rigid `Clump`).
#
# Their *shape factor* S_f is the length over the width of the smallest rectangle around the
# particle. Shape matters because a disc can roll: on an incline of angle α with bed friction δ, a
# disc rolls without slipping as long as tan α ≤ 3 tan δ, with acceleration
#
# $$ a_{roll} = \tfrac{2}{3}\, g \sin\alpha , $$
#
# whatever δ, while a body that cannot roll slides at
#
# $$ a_{slide} = g(\sin\alpha - \cos\alpha \tan\delta) $$
#
# and stays put when tan α ≤ tan δ. We measure both on the same incline.

# %%
import math
import os

import matplotlib.pyplot as plt
import numpy as np

from contact_laws import ContactModel, Coulomb, HystereticCR
from pydem_edu import Material, Segment, Simulation
from pydem_edu.bodies.shapes import ParticleShape
from pydem_edu.io.files import tutorial_output_directory
from pydem_edu.plot import draw_discs

QUICK = os.environ.get("PYDEM_EDU_FULL", "0") != "1"
OUT = tutorial_output_directory()  # $PYDEM_EDU_TUTORIAL_OUT, or tutorial_output/ at the repository root
OUT.mkdir(parents=True, exist_ok=True)

SHAPES = {"A (disc)": ParticleShape.disc(0.3), "B (clump)": ParticleShape.clump_pair(0.3, 0.36),
          "C (two discs)": ParticleShape.cluster_pair(0.3, 0.225)}
rock = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=25.0)
for name, shape in SHAPES.items():
    print(f"{name:14s} discs {len(shape.discs)}, area {shape.area:.4f} m^2 (sum of discs), S_f = {shape.shape_factor:.2f}")

# %% [markdown]
# ## A disc, a clump and a pair on a 30° incline with δ = 25°
#
# tan 30° = 0.577 exceeds tan 25° = 0.466, so a sliding body accelerates at
# g(sin 30° − cos 30° tan 25°) = 0.94 m/s²; and tan 30° < 3 tan 25°, so the disc rolls at
# (2/3) g sin 30° = 3.27 m/s². Each body starts at rest, lying on the incline (the clump and the
# pair on both of their discs; the pair, with unequal discs, tilted until both touch); we follow
# its centre. The C pair is built here as a rigid clump (as the section 3 scenario does).

# %%
alpha = math.radians(30.0)
delta = 25.0
down = np.array([math.cos(alpha), -math.sin(alpha)])
normal = np.array([math.sin(alpha), math.cos(alpha)])
bed = Material(kn=1.5e8, ks=1.5e8, friction_deg=delta)
incline = Segment(tuple(-2.0 * down), tuple(40.0 * down), bed)
model = ContactModel(HystereticCR(CR=0.5), Coulomb())
duration = 0.6 if QUICK else 1.5


def slide_or_roll(shape: ParticleShape):
    """Distance travelled along the incline [m] against time [s] for one body released at rest."""
    tilt = 0.0
    if len(shape.discs) == 2:  # lie on both discs: turn the pair until its two bottoms touch one line
        (x0, _, r0), (x1, _, r1) = shape.discs
        tilt = math.asin((r1 - r0) / (x1 - x0))
    lowest = min(x * math.sin(tilt) + y * math.cos(tilt) - r for x, y, r in shape.discs)  # below the centre
    kind = "clump" if shape.kind == "cluster" else shape.kind
    rigid = ParticleShape(kind, shape.discs)
    body = rigid.make(rock, position=tuple(-lowest * normal * 1.0005), angle=-alpha + tilt)
    sim = Simulation([body], [incline], particle_model=model, wall_model=model)
    start = sim.bodies.position[0].copy()
    times, travelled = [0.0], [0.0]
    every = max(1, round(0.01 / sim.dt))
    while sim.time < duration:
        sim.run(steps=every)
        times.append(sim.time)
        travelled.append(float((sim.bodies.position[0] - start) @ down))
    return np.array(times), np.array(travelled), sim


g = 9.81
theory = {"roll": 2.0 / 3.0 * g * math.sin(alpha),
          "slide": g * (math.sin(alpha) - math.cos(alpha) * math.tan(math.radians(delta)))}
results = {name: slide_or_roll(shape) for name, shape in SHAPES.items()}
fitted = {}
for name, (t, s, _) in results.items():
    late = t > 0.2 * duration  # after the first contact transients
    fitted[name] = 2.0 * np.polyfit(t[late], s[late], 2)[0]
    print(f"{name:14s} acceleration along the incline: {fitted[name]:.3f} m/s^2")
disc, *sliders = fitted.values()
print("measured: the disc's acceleration is " + " and ".join(f"{disc / a:.2f}" for a in sliders)
      + " times the clump's and the pair's")
print(f"theory: rolling disc {theory['roll']:.3f} m/s^2, sliding body {theory['slide']:.3f} m/s^2, "
      f"ratio {theory['roll'] / theory['slide']:.2f}")

# %%
figure, (left, right) = plt.subplots(1, 2, figsize=(12, 4.2), layout="constrained")
for name, (t, s, _) in results.items():
    left.plot(t, s, label=name)
t = np.linspace(0.0, duration, 50)
left.plot(t, 0.5 * theory["roll"] * t**2, "k--", lw=1, label="(2/3) g sin α t²/2 (rolling)")
left.plot(t, 0.5 * theory["slide"] * t**2, "k:", lw=1, label="g(sin α − cos α tan δ) t²/2 (sliding)")
left.set_xlabel("time [s]")
left.set_ylabel("distance down the incline [m]")
left.set_title("Rolling against sliding: α = 30°, δ = 25°")
left.legend(fontsize=8)
for k, (name, shape) in enumerate(SHAPES.items()):
    body = ParticleShape("clump" if shape.kind != "disc" else "disc", shape.discs).make(rock, position=(1.6 * k, 0.0))
    sim = Simulation([body], [], gravity=(0.0, 0.0))
    draw_discs(right, sim.disc_positions, sim.discs.radius).set_facecolor(f"C{k}")
    right.text(1.6 * k, -0.55, f"{name}\nS_f = {shape.shape_factor:.2f}", ha="center", va="top", fontsize=9)
right.set_xlim(-0.6, 4.2)
right.set_ylim(-1.0, 0.6)
right.set_aspect("equal")
right.set_axis_off()
right.set_title("The paper's particle types (Figure 3)")
figure.savefig(OUT / "02_bodies.png", dpi=110)
print(f"figure: {OUT / '02_bodies.png'}")

# %% [markdown]
# The disc runs away at (2/3) g sin α: rolling costs no friction work. The clump and the pair slide
# at g(sin α − cos α tan δ), with 3.5 times less acceleration: 3.270 / 0.943 = 3.47 in theory, and
# the fits printed above measure the same 3.47 (3.269 m/s² for the disc, 0.943 m/s² for both
# sliders). This is the paper's section 3.2 in miniature: the
# more a particle can roll, the further the avalanche runs (A > B > C).
#
# ## Paper and ours
#
# * **The paper's claim** (§3.2 [12], Figure 3): the shape factors are S_f = 1, 1.6 and 1.75 for
#   A, B and C; "A-type particles are perfect discs and can roll without dissipating energy", B's
#   "rather regular shape ... allows rolling", while C's hollows "favor tangling"; hence the greatest
#   runout for discs (§3.2 [13]).
# * **Ours**: S_f = 1.00, 1.60 and 1.74 (the first cell). On the 30° incline with δ = 25° the disc
#   rolls at 3.269 m/s², the (2/3) g sin α = 3.270 of a disc that loses no energy on the way, and
#   the clump and the pair slide at 0.943 m/s² (g(sin α − cos α tan δ) = 0.943), 3.47 times slower
#   (above); the sliders below print the share friction takes. Lying on both discs, the B clump does
#   not roll on this incline: with φm = δ = 35° it stays within 6.31 mm (Exercise 2).
# * **Status**: rolling without dissipation holds for the disc; S_f holds for A and B, and C's
#   1.74 is 0.01 below the paper's 1.75; whether B "allows rolling" depends on the slope: on a plane
#   it can only tip over one of its discs, which needs a slope steeper than atan(d / 2R) = 31.0° for
#   d = 1.2 R: not decided by the runs above, which are all at 30°.
# * **Why**: the 0.01 is the rectangle's orientation. Ours is the smallest-area rectangle over all
#   orientations (`ParticleShape.shape_factor`), which for two unequal discs turns a little away from
#   their line of centres; aligned with that line the rectangle is (0.6 + 0.45) m by 0.6 m, 1.75.
#   A two-disc body rolls only by lifting its centre of mass over the lower disc.
# * **Test it**: in the sliders below, the B clump with δ = 45° (it cannot slide) on inclines of
#   29.5° and 32.5°: it stays below its tipping angle (31.0°) and tumbles above it; change d/R and
#   find the new angle. For the shape factor, compute the rectangle aligned with C's line of
#   centres from `SHAPES["C (two discs)"].discs`, (x₁ + r₁ − x₀ + r₀) / (2 r₀), and compare it with
#   the printed 1.74.
#
# ## Sliders: one body on an incline
#
# Opened in JupyterLab (`pip install -e ".[notebooks]"`), the next cell gives a menu for the body
# and sliders for the incline's angle α, the friction δ (the particle's φm and the bed's δ alike,
# so eq 3's min(φm, δ) is δ), the B clump's spacing d/R (1.2 is the paper's) and the duration, and
# draws the distance the body travels down the incline against time beside the closed form that
# applies: a disc rolls at (2/3) g sin α while tan α ≤ 3 tan δ and slips above; a clump or a pair
# stays while tan α ≤ tan δ and slides above, unless α is steeper than its tipping angle, where it
# tumbles over its lower disc (no closed form). The title gives the verdict, the fitted
# acceleration and the share of the lost potential energy friction took. Things to look for: the
# disc's acceleration that does not depend on δ until it slips; the clump that tips at
# atan(d / 2R); the C pair, with its small disc down the slope here, that tips only above about
# 51°. As a script, or without ipywidgets, the cell draws the default (the rolling disc) once.

# %%
try:
    import ipywidgets
except ImportError:  # a script, or the test environment: no widgets
    ipywidgets = None

BODIES = ("A (disc)", "B (clump)", "C (pair)")


def incline_motion(shape: ParticleShape, alpha_deg: float, delta_deg: float, duration: float):
    """A body of ``shape`` (rigid) set at rest on an incline of ``alpha_deg``, lying on its discs, with
    phi_m = delta = ``delta_deg``: (times [s], distance down the incline [m], tipping angle [deg], the
    share of the lost potential energy friction took)."""
    slope = math.radians(alpha_deg)
    along, up = np.array([math.cos(slope), -math.sin(slope)]), np.array([math.sin(slope), math.cos(slope)])
    tilt = 0.0
    if len(shape.discs) == 2:  # lie on both discs, as in slide_or_roll
        (x0, _, r0), (x1, _, r1) = shape.discs
        tilt = math.asin((r1 - r0) / (x1 - x0))
    lowest = min(x * math.sin(tilt) + y * math.cos(tilt) - r for x, y, r in shape.discs)
    grain = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=delta_deg)
    body = ParticleShape("clump" if shape.kind == "cluster" else shape.kind, shape.discs).make(
        grain, position=tuple(-lowest * up * 1.0005), angle=-slope + tilt)
    sim = Simulation([body], [Segment(tuple(-2.0 * along), tuple(60.0 * along), grain, side="left")],
                     particle_model=model, wall_model=model)
    # the body tips once the vertical through its centre of mass passes the lower disc's contact
    centres, radii, centre = sim.disc_positions, sim.discs.radius, sim.bodies.position[0].copy()
    lower = int(np.argmax(centres @ along))
    contact = centres[lower] - radii[lower] * up
    tipping = math.degrees(math.atan2(float((contact - centre) @ along), float((centre - contact) @ up)))
    times, travelled = [0.0], [0.0]
    every = max(1, round(0.01 / sim.dt))
    while sim.time < duration:
        sim.run(steps=every)
        times.append(sim.time)
        travelled.append(float((sim.bodies.position[0] - centre) @ along))
    drop = float(sim.bodies.mass[0] * g * (centre[1] - sim.bodies.position[0, 1]))  # [J per m]
    return np.array(times), np.array(travelled), tipping, sim.energy.dissipated_friction / drop if drop > 0 else 0.0


def draw_incline(body="A (disc)", alpha=30.0, delta=25.0, d_over_R=1.2, duration=1.0):
    shape = {"A (disc)": ParticleShape.disc(0.3), "B (clump)": ParticleShape.clump_pair(0.3, d_over_R * 0.3),
             "C (pair)": SHAPES["C (two discs)"]}[body]
    t, s, tipping, friction_share = incline_motion(shape, alpha, delta, duration)
    sin_a, cos_a = math.sin(math.radians(alpha)), math.cos(math.radians(alpha))
    tan_a, tan_d = math.tan(math.radians(alpha)), math.tan(math.radians(delta))
    if body == "A (disc)":
        verdict, a_theory = ("rolls", 2.0 / 3.0 * g * sin_a) if tan_a <= 3.0 * tan_d else ("slips", g * (sin_a - cos_a * tan_d))
    elif alpha > tipping:
        verdict, a_theory = f"tips over (tipping angle {tipping:.1f} deg)", None
    else:
        verdict, a_theory = ("stays", 0.0) if tan_a <= tan_d else ("slides", g * (sin_a - cos_a * tan_d))
    late = t > 0.2 * duration
    fitted = 2.0 * np.polyfit(t[late], s[late], 2)[0]
    _, ax = plt.subplots(figsize=(6.5, 4), layout="constrained")
    ax.plot(t, s, label=f"{body}: fitted a = {fitted:.3f} m/s^2")
    if a_theory is not None:
        ax.plot(t, 0.5 * a_theory * t**2, "k--", lw=1, label=f"closed form: {verdict}, a = {a_theory:.3f} m/s^2")
    ax.set(xlabel="time [s]", ylabel="distance down the incline [m]",
           title=f"alpha = {alpha:g} deg, delta = {delta:g} deg: {verdict}\nfriction took "
                 f"{100 * friction_share:.3f} % of the potential energy lost")
    ax.title.set_fontsize(10)
    ax.legend(fontsize=8)
    plt.show()
    return fitted, friction_share


if ipywidgets is not None:
    ipywidgets.interact(draw_incline, body=list(BODIES),
                        alpha=ipywidgets.FloatSlider(value=30.0, min=5.0, max=60.0, step=0.5),
                        delta=ipywidgets.FloatSlider(value=25.0, min=0.0, max=60.0, step=0.5),
                        d_over_R=ipywidgets.FloatSlider(value=1.2, min=0.2, max=1.9, step=0.1),
                        duration=ipywidgets.FloatSlider(value=1.0, min=0.5, max=3.0, step=0.25))
else:
    fitted, friction_share = draw_incline()
    print(f"rolling disc: a = {fitted:.3f} m/s^2, friction took {100 * friction_share:.3f} % of the potential energy lost "
          "(the sliders need ipywidgets: pip install -e \".[notebooks]\")")

# %% [markdown]
# ## Exercises
#
# Each exercise is a thing to change and a checkpoint: the cell's `assert` holds for the values
# given, and must still hold for yours. Answers, with the numbers we measured:
# `tutorials/answers/02_bodies.md` (in the documentation site: Tutorials, Answers).
#
# **Exercise 1 — a disc that slips.** A disc rolls without slipping only while tan α ≤ 3 tan δ
# (δ ≥ 10.9° on the 30° incline). Lower the bed friction `DELTA` below that: the contact point now
# slides, friction is at its Coulomb limit, and the disc accelerates like a sliding body,
# g(sin α − cos α tan δ), while it spins up. The checkpoint compares the measured acceleration
# with the right closed form, whichever side of 10.9° you choose.

# %%
def on_incline(delta_deg: float) -> Segment:
    """The same incline with the bed friction delta_deg [deg]."""
    return Segment(tuple(-2.0 * down), tuple(40.0 * down), Material(kn=1.5e8, ks=1.5e8, friction_deg=delta_deg))


def acceleration(shape: ParticleShape) -> float:
    t, s, _ = slide_or_roll(shape)
    late = t > 0.2 * duration
    return 2.0 * np.polyfit(t[late], s[late], 2)[0]


DELTA = 5.0
incline = on_incline(DELTA)
tan_delta = math.tan(math.radians(DELTA))
slips = math.tan(alpha) > 3.0 * tan_delta
expected = g * (math.sin(alpha) - math.cos(alpha) * tan_delta) if slips else 2.0 / 3.0 * g * math.sin(alpha)
measured = acceleration(SHAPES["A (disc)"])
print(f"delta = {DELTA} deg: the disc {'slips' if slips else 'rolls'}; a = {measured:.3f} m/s^2 "
      f"(closed form {expected:.3f})")
assert abs(measured - expected) < 0.03 * expected

# %% [markdown]
# **Exercise 2 — a clump that stays.** Raise the friction to the incline's angle or above: the
# clump cannot slide (tan α ≤ tan φ) and stays where it was put, while the disc still rolls at
# (2/3) g sin α, whatever the friction. Mind eq 3: a contact takes the *smaller* of the two
# friction angles, the particle's φm and the bed's δ, so raising δ alone changes nothing while the
# particles keep φm = 25° (try it: set `PHI_M = 25.0` and the clump slides at 0.94 m/s² again, 0.17 m
# in 0.6 s). The checkpoint: the clump stays within 2 cm of where it was put (it rocks a little on
# its two discs after it is set down), the disc's acceleration is within 3 % of the rolling one.
# What would the pair of unequal discs do (try it)?

# %%
PHI_M = DELTA = 35.0
rock = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=PHI_M)
incline = on_incline(DELTA)
_, travelled, _ = slide_or_roll(SHAPES["B (clump)"])
rolling = acceleration(SHAPES["A (disc)"])
print(f"phi_m = delta = {DELTA} deg: the clump moved at most {1e3 * np.abs(travelled).max():.2f} mm in {duration} s; "
      f"the disc accelerates at {rolling:.3f} m/s^2 ((2/3) g sin alpha = {theory['roll']:.3f})")
assert np.abs(travelled).max() < 0.02 and abs(rolling - theory["roll"]) < 0.03 * theory["roll"]
incline = on_incline(delta)  # the tutorial's incline and particles again
rock = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=25.0)
