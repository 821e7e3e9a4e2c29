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
# # Tutorial 10 — Writing your own contact law
#
# **Learning objectives**: after this tutorial you will be able to
#
# * write a normal contact law as a class over a batch of contacts, with its energy and stiffness,
#   and its one-contact function, which the compiled engine runs at the speed of a built-in law;
# * package it with an entry point (or load its file) so that every scenario finds it by name;
# * check it with `check_contact_law`, try it in the small avalanche, and name it in a scenario of
#   the paper's avalanche beside the built-in law.
#
# **Prerequisites**: tutorials 1 (the contact laws and their loops) and 4 (the small avalanche).
# Python: classes, NumPy arrays, and a package's `pyproject.toml` (for its entry point).
#
# **Time** (wall time on the project's 2-core VM): the cells print their own wall times; the first
# run of a new combination of laws also compiles it (15-25 s on that VM, once: the compiled code
# is kept on disk). The paper's avalanche in the last section runs at 5 times the paper's particle
# size in quick mode, at the quick version's size (3 times) in the full one.
#
# A contact law in pydem-edu is a small class over a *batch* of contacts (`contact_laws/base.py`):
# it receives arrays (overlap U_n, its increment, the stiffness K_n, the effective mass, ...) and
# its own per-contact history arrays, and returns the force arrays and the new history. It never
# sees the bodies: the engine builds the batch. A law in a package of your own becomes available
# by name to every scenario through the entry-point group `pydem_edu.contact_laws`.
#
# We write a *stiffening* elastic spring,
#
# $$ F_n = K_n\, U_0 \left(\frac{U_n}{U_0}\right)^{3/2}, $$
#
# put it in a package `my_laws` with its entry point, check it with `check_contact_law` (the same
# property suite the built-in laws pass, as scikit-learn's `check_estimator` does for estimators),
# swap it into the small avalanche of tutorial 4, and name it in a scenario of the paper's
# section 3 avalanche.
#
# The power 3/2 is Hertz's law for two *spheres* (a point contact whose contact area grows with the
# overlap). It is not the law of a 2-D disc: two discs, or a disc and a plane, are cylinders in line
# contact, and for them the force grows nearly linearly with the overlap, with only a logarithmic
# correction. In 2-D the linear spring of eq 4 is the better elastic model; the 3/2 law here is an
# exercise in writing a law whose stiffness changes with the overlap, not better physics.

# %%
import os
import sys
import textwrap
import time

import matplotlib.pyplot as plt
import numpy as np

import contact_laws
from contact_laws import ContactModel, Coulomb, HystereticCR, LinearElastic
from contact_laws.testing import check_contact_law
from pydem_edu.io.files import tutorial_output_directory
from pydem_edu.measure.impacts import normal_impact
from pydem_edu.runs.avalanche import run_avalanche
from pydem_edu.scenarios import follow_to_rest, small_avalanche
from pydem_edu.scenarios.avalanche import AvalancheScenario

QUICK = os.environ.get("PYDEM_EDU_FULL", "0") != "1"
OUT = tutorial_output_directory()  # $PYDEM_EDU_TUTORIAL_OUT, or tutorial_output/ at the repository root
OUT.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## The package
#
# Two files: the law, and the `pyproject.toml` that declares it under the entry-point group. After
# `pip install -e tutorial_output/my_laws`, `contact_laws.get("stiffening_spring")` finds it with no
# import in your scenario. Here we put the package on `sys.path` and register it by hand, which is
# what the entry point does when the package is installed. (Without a package: a single file that
# ends with `contact_laws.register(...)`, loaded with `contact_laws.load_law_file(path)` or, on the
# command line, `pydem-edu run my_scenario.toml --law-file my_law.py`.)
#
# The law has two texts of the same equation. The class's array methods are what the NumPy
# reference path runs, over a whole batch of contacts. The function `stiffening_spring_contact`
# is the same equation for one contact, on floats; `scalar_twin()` hands it and the law's
# parameters to the compiled engine, which compiles it into its contact loop exactly as it does
# the built-in laws' (`pydem_edu/compiled/kernel_cache.py`). Its arguments are the law's
# parameters, then (U_n, dU_n, dU_n/dt, K_n, m_eff, dt), then one value per history field (none
# here); it returns the force, the new history values and the stored energy.

# %%
package = OUT / "my_laws"
(package / "my_laws").mkdir(parents=True, exist_ok=True)
(package / "pyproject.toml").write_text(textwrap.dedent('''
    [project]
    name = "my-laws"
    version = "0.1"
    dependencies = ["pydem-edu"]

    [project.entry-points."pydem_edu.contact_laws"]
    stiffening_spring = "my_laws.stiffening:StiffeningSpring"
'''))
(package / "my_laws" / "__init__.py").write_text("")
(package / "my_laws" / "stiffening.py").write_text(textwrap.dedent('''
    """A stiffening elastic normal spring, F_n = K_n U_0 (U_n / U_0)^(3/2) (Hertz's power for spheres)."""

    import math

    import numpy as np

    from contact_laws.base import NormalLaw, require_in_range


    class StiffeningSpring(NormalLaw):
        r"""F_n = K_n U_0 (U_n/U_0)^{3/2}: softer than K_n below U_0, stiffer above; elastic.

        Parameters: ``reference_overlap`` U_0 [m] > 0, where the spring has the secant stiffness
        K_n.  History per contact: none.  Stored energy: (2/5) F_n U_n.  The tangent stiffness is
        (3/2) K_n (U_n/U_0)^(1/2): ``stiffness_factor`` assumes U_n <= 4 U_0 (3 K_n).
        """

        def __init__(self, reference_overlap: float = 1e-3) -> None:
            self.reference_overlap = require_in_range("reference_overlap", reference_overlap, 0.0, np.inf,
                                                      low_inclusive=False, unit="m")

        def get_params(self):
            return {"reference_overlap": self.reference_overlap}

        def normal_force(self, batch, history):
            u0 = self.reference_overlap
            overlap = np.maximum(batch.overlap, 0.0)
            return batch.kn * u0 * (overlap / u0) ** 1.5, history

        def stored_energy(self, batch, normal_force, history):
            return 0.4 * normal_force * np.maximum(batch.overlap, 0.0)

        def stiffness_factor(self):
            return 3.0

        def expected_energy_ratio(self):
            return 1.0

        def scalar_twin(self):
            return stiffening_spring_contact, (self.reference_overlap,)


    def stiffening_spring_contact(reference_overlap, overlap, overlap_increment, normal_rate, kn,
                                  effective_mass, dt):
        """One contact of StiffeningSpring: (F_n [N], stored energy [J])."""
        u = max(overlap, 0.0)
        force = kn * reference_overlap * math.pow(u / reference_overlap, 1.5)
        return force, 0.4 * force * u
'''))
sys.path.insert(0, str(package))
from my_laws.stiffening import StiffeningSpring  # noqa: E402

if "stiffening_spring" not in contact_laws.available():
    contact_laws.register("stiffening_spring", StiffeningSpring)
law = contact_laws.make("stiffening_spring", reference_overlap=1e-3)
print(law, "registered as 'stiffening_spring'")

# %% [markdown]
# **Editing the law.** The cell above writes `stiffening.py` every time it runs, so change the law
# in the cell's text (or skip the cell once the file exists and edit the file). In a running
# notebook, running the `import` again does not pick up an edited file: Python imports a module once
# per session. `import importlib, my_laws.stiffening; importlib.reload(my_laws.stiffening)` executes
# the file again; then build the law from the reloaded class,
# `law = my_laws.stiffening.StiffeningSpring(reference_overlap=1e-3)`. `contact_laws.register`
# refuses to put a second, different class under a name it already holds, so the reloaded class
# cannot be registered again as `"stiffening_spring"`: restart the kernel to use the name with the
# new class (an installed package's entry point, too, is read once per session).

# %% [markdown]
# ## The property suite
#
# `check_contact_law` checks shapes and independence of the contacts in a batch, and runs single
# impacts (disc–wall and disc–disc, three speeds and stiffnesses) through the engine: an elastic
# law must return (V_f/V_i)² = 1 within 3 %, and no law may create energy. It raises an
# AssertionError listing the failures, or returns what it measured.

# %%
report = check_contact_law(law)
print({k: v for k, v in report.items() if k != "law"})

# %% [markdown]
# ## Swapped into the small avalanche
#
# Particle contacts with the stiffening spring (elastic, as CRd = 1) and the bed with
# `HystereticCR(CR=1)`, against the default linear `HystereticCR(CR=1)` for both. The hysteretic
# law with CR = 1 is a linear spring, so the only difference is the shape of the force–overlap
# curve. Being elastic, neither dissipates in the normal direction: friction does it all.

# %%
bed = ContactModel(HystereticCR(CR=1.0), Coulomb())
runs = {}
for name, particles in (("linear (HystereticCR, CR = 1)", ContactModel(HystereticCR(CR=1.0), Coulomb())),
                        ("stiffening spring", ContactModel(law, Coulomb()))):
    sim = small_avalanche(n_rows=3 if QUICK else 6, n_columns=8 if QUICK else 20, particle_type="C",
                          particle_model=particles, wall_model=bed)
    started = time.perf_counter()
    runs[name] = follow_to_rest(sim, max_time=8.0 if QUICK else 60.0)
    print(f"{name:32s} kernel {sim.kernel:8s} centre of mass at the end x = {runs[name]['centre'][-1]:5.1f} m "
          f"after {sim.time:.1f} s; {sim.step_count} steps of {1e6 * sim.dt:.0f} us in {time.perf_counter() - started:.1f} s "
          "of wall time")

# %% [markdown]
# `sim.kernel` shows `compiled` for the new law too: its `scalar_twin()` gave the engine its
# one-contact function, compiled into the same loop as the built-in laws (its first run includes
# the compile, printed in its wall time; a second run, or a new Python session, finds the compiled
# code on disk). A law without `scalar_twin()` runs on the NumPy reference path, correct but
# several times slower; `check_contact_law` (above) checks that the function and the array methods
# compute the same thing, contact by contact.
#
# One promise of the law does not hold in the avalanche. `stiffness_factor()` returns 3, the tangent
# stiffness (3/2) K_n (U_n/U_0)^(1/2) at U_n = 4 U_0, and the engine chooses the time step for that
# stiffness. But the grains fall 12 m and more (√(2 g h) ≈ 15 m/s without losses), and they hit each
# other at several m/s (the bed keeps the linear law), so the overlaps between grains go far beyond
# 4 U_0. This cell does not measure them; a rough estimate shows how far: equating the spring's
# stored energy (2/5) K_n U_0^(−1/2) U_n^(5/2) with m_eff v²/2 for two pairs (m_eff ≈ 700 kg,
# K_n = 7.5e7 N/m) gives an overlap of about 6 U_0 at 3 m/s and about 17 U_0 at 10 m/s; at 17 U_0
# the contact is 6.2 K_n stiff, twice the 3 K_n assumed. The run stays stable because the automatic
# time step is a tenth of the stability limit, a margin that absorbs this, but the stiffest
# contacts are resolved by fewer steps than the pre-flight check believes. A law whose stiffness
# grows without bound has no honest constant `stiffness_factor`: give it one for the largest
# overlap you expect (and check that overlap), or choose U_0 so that the overlaps stay below 4 U_0.

# %%
figure, (left, right) = plt.subplots(1, 2, figsize=(12, 4.2), layout="constrained")
u = np.linspace(0.0, 3e-3, 100)
k_n = 7.5e7
left.plot(1e3 * u, 1e-3 * k_n * u, label="linear: K_n U_n")
left.plot(1e3 * u, 1e-3 * k_n * 1e-3 * (u / 1e-3) ** 1.5, label="stiffening: K_n U_0 (U_n/U_0)^1.5")
left.set_xlabel("overlap [mm]")
left.set_ylabel("normal force [kN per m]")
left.set_title("The two laws")
left.legend(fontsize=8)
for name, series in runs.items():
    right.plot(series["time"], series["centre"], label=name)
right.set_xlabel("time [s]")
right.set_ylabel("x of the centre of the mass [m]")
right.set_title("The small avalanche with each")
right.legend(fontsize=8)
figure.savefig(OUT / "10_your_own_contact_law.png", dpi=110)
print(f"figure: {OUT / '10_your_own_contact_law.png'}")

# %% [markdown]
# ## Named in a scenario: the paper's avalanche
#
# A registered law is a name a scenario can use: `normal_law = "stiffening_spring"` with its
# parameters as a table, `law_parameters = { reference_overlap = 0.001 }`, in a scenario file, or
# the same keywords in Python. The paper's coefficients of rebound CRd and CRs set a law's rebound
# parameter (`rebound_parameter`, CR for `HystereticCR`); our spring is elastic and has none, so it
# runs model 3, whose CRd = CRs = 1. Both runs below are the section 3 avalanche of Figure 2 from the
# same packing, the built-in law and ours, each to rest or to its time limit, and print the
# paper's run-out L beside ours (`pydem-edu run` writes the same files).

# %%
site = (dict(particle_scale=5.0, porosity=0.3, max_settle_time=0.5, max_duration=6.0, flow_time=1.0)
        if QUICK else {})
deposits = {}
for law_name, parameters in (("hysteretic_cr", {}), ("stiffening_spring", {"reference_overlap": 1e-3})):
    scenario = AvalancheScenario.from_preset("model3", quick=True, normal_law=law_name, law_parameters=parameters,
                                             **site)
    out = OUT / f"10_model3_{law_name}"
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    metrics = run_avalanche(scenario, out, progress=False, vtk=False, animation=False, figures=False)
    deposits[law_name] = metrics
    paper_run_out = (metrics["paper"] or {}).get("L")
    print(f"{law_name:18s} L = {metrics['ours']['L']:7.1f} m (the paper's model 3, at its own particle size: "
          f"{paper_run_out} m); {metrics['stop_reason']} after {metrics['simulated_time_after_release_s']:.1f} s; "
          f"{time.perf_counter() - started:.1f} s of wall time")

# %% [markdown]
# ## Paper and ours
#
# * **The paper's claim** (§2 [8]): eqs 8–9 were used "instead of equation (4)" by adding, at each
#   contact and each step, external forces that correct PFC2D's normal force: "This introduction
#   induces a greater computation time but does not require to modify the global scheme of
#   resolution". And of such local laws: "The main difficulties ... lie in the definition and
#   determination of relevant parameters."
# * **Ours**: a new law goes in as a class and an entry point, with no change to the engine; the
#   stiffening spring passes `check_contact_law` (its impacts return (V_f/V_i)² within a fraction of
#   a percent of 1, printed above) and Hertz's contact time, a slope of −0.2 (Exercise 1). It runs
#   compiled, like the built-in law: the runs above and below print their steps and wall times; its
#   `stiffness_factor` of 3 makes its step √3 shorter, so it takes √3 times the steps.
# * **Status**: swapping a law without touching the scheme: **holds**, and at the built-in's speed
#   per step (our only cost is the shorter step; the paper's was a correcting force outside the
#   scheme). The difference between the two runs' centres or run-outs: **not decided** by one
#   packing; the Test it below is how to decide it.
# * **Why**: the stiffening law is softer than the linear one below U_0 and stiffer above, so its
#   impacts are shorter at the flow's speeds (Exercise 1: 10.1 ms against 11.0 ms at 0.5 m/s, 5.8 ms
#   at 8 m/s) and longer only in the gentlest ones, below about 0.3 m/s; a granular flow
#   amplifies any such change, as it does a change of packing (tutorial 4, Exercise 3). The
#   parameter that decides it, U_0, has no measured value here: the paper's difficulty in choosing
#   the parameters of local laws, met at once.
# * **Test it**: give both runs the same other packings, `seed=2` and `seed=3` in `small_avalanche`,
#   and a longer `max_time` (30 s, both to rest):
#   does the stiffening spring still carry the mass further? Then try `reference_overlap=1e-4`.

# %% [markdown]
# ## Exercises
#
# Answers, with the numbers we measured: `tutorials/answers/10_your_own_contact_law.md` (in the
# documentation site: Tutorials, Answers).
#
# **Exercise 1 — the contact time of a 3/2 law.** A linear spring's impact lasts π √(m/K_n) at any
# speed. For F ∝ U^(3/2) the contact is stiffer the deeper it goes, so a faster impact is shorter:
# Hertz's theory gives a duration ∝ V^(−1/5). Measure the duration of one impact (`normal_impact`,
# its `duration`) at the speeds `SPEEDS` for your law and for `LinearElastic`, and fit the slope of
# log(duration) against log(speed). The checkpoint: −0.2 ± 0.02 for the 3/2 law, 0 ± 0.01 for the
# linear one. Then change the exponent in `stiffening.py` (to 2, say) and predict the slope first.

# %%
SPEEDS = (0.5, 2.0, 8.0)
slopes = {}
for name, make in (("StiffeningSpring", lambda: StiffeningSpring(reference_overlap=1e-3)),
                   ("LinearElastic", LinearElastic)):
    durations = [normal_impact(make(), speed=v).duration for v in SPEEDS]
    slopes[name] = float(np.polyfit(np.log(SPEEDS), np.log(durations), 1)[0])
    print(f"{name:16s} contact durations {[f'{1e3 * d:.3f} ms' for d in durations]} at {SPEEDS} m/s: "
          f"slope {slopes[name]:+.3f}")
assert abs(slopes["StiffeningSpring"] + 0.2) < 0.02 and abs(slopes["LinearElastic"]) < 0.01
