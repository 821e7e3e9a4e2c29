"""The compiled contact kernel computes what the NumPy reference computes.

Same scene, both kernels: the trajectories, the contact arrays and the energy ledger agree to
rounding over a few hundred steps (both paths do the same floating-point operations per contact;
only the order of the force sums onto bodies differs, a relative 1e-16 per step that a dense
granular scene amplifies only slowly).  The one-contact twins of the laws and of the wall
distance are checked against their array versions on random inputs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from contact_laws import ContactModel, Coulomb, Frictionless, HystereticCR, LinearElastic, WaltonBraun
from contact_laws.base import ContactBatch, NormalLaw
from pydem_edu import Arc, CundallLocalDamping, Segment, Simulation, VelocityVerlet, slope_arc_flat
from pydem_edu.compiled import geometry as compiled
from pydem_edu.scenarios.column_collapse import column_collapse
from pydem_edu.walls import WallArrays

from .helpers import BED, mixed_bodies, registered_normal_laws, registered_tangential_laws


def _mixed_scene(kernel: str, particle_model: ContactModel, wall_model: ContactModel, **options) -> Simulation:
    """49 discs, clumps and clusters dropped (g = 40 m/s^2) into a bowl: a one-sided floor and arc, a wall."""
    rng = np.random.default_rng(7)
    walls = [Segment((-2.0, -0.6), (9.0, -0.6), BED, side="left"),
             Arc((3.2, 4.0), 5.5, 200.0, 340.0, BED, side="inside"),
             Segment((-0.8, -2.0), (-0.8, 9.0), BED)]
    return Simulation(mixed_bodies(rng, n_side=7, spacing=1.08, speed=0.5), walls, particle_model=particle_model,
                      wall_model=wall_model, gravity=(0.0, -40.0), kernel=kernel, **options)


# scene -> (builder, steps): long enough for tens of particle and wall contacts, short enough
# that rounding differences have not grown past 1e-10 m (measured: 1e-12 m at these step counts).
# The hysteretic scene is chaotic: measured, the kernels agree bitwise for 1100 steps, within
# 1e-13 m at 1700, and a contact's loading/unloading decision flips near step 1900 (4e-7 m at 2000).
SCENES = {
    "column, dashpot + Coulomb, ledger": (
        lambda kernel: column_collapse(12, 12, track_energy=True, kernel=kernel), 1200),
    "column, Verlet, no ledger": (
        lambda kernel: column_collapse(10, 10, integrator=VelocityVerlet(), kernel=kernel), 1200),
    "mixed bodies, hysteretic CR + Walton-Braun walls": (lambda kernel: _mixed_scene(
        kernel, ContactModel(HystereticCR(CR=0.3), Coulomb()), ContactModel(WaltonBraun(CR=0.6), Coulomb(Rs=50.0)),
        damping=CundallLocalDamping(0.1)), 1700),
    "mixed bodies, hysteretic CR + Walton-Braun walls, damping, ledger": (lambda kernel: _mixed_scene(
        kernel, ContactModel(HystereticCR(CR=0.3), Coulomb()), ContactModel(WaltonBraun(CR=0.6), Coulomb(Rs=50.0)),
        damping=CundallLocalDamping(0.1), track_energy=True), 1700),
    "mixed bodies, elastic frictionless": (lambda kernel: _mixed_scene(
        kernel, ContactModel(LinearElastic(), Frictionless()), ContactModel(LinearElastic(), Frictionless())), 2100),
}


@pytest.mark.parametrize("scene", SCENES)
def test_compiled_kernel_follows_the_numpy_reference(scene):
    build, steps = SCENES[scene]
    reference, fast = build("numpy"), build("compiled")
    assert (reference.kernel, fast.kernel) == ("numpy", "compiled")
    reference.run(steps=steps)
    fast.run(steps=steps)
    scale = float(np.max(np.abs(reference.bodies.position)))
    np.testing.assert_allclose(fast.bodies.position, reference.bodies.position, rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(fast.bodies.velocity, reference.bodies.velocity, rtol=0, atol=1e-8)
    np.testing.assert_allclose(fast.bodies.angular_velocity, reference.bodies.angular_velocity, rtol=0, atol=1e-8)
    a, b = reference.contacts, fast.contacts
    assert len(a) == len(b) >= 10
    assert np.sum(a.is_wall) >= 2
    for name in ("body_a", "body_b", "wall", "disc_a", "disc_b"):
        order_a = np.lexsort((a.disc_b, a.wall, a.disc_a))
        order_b = np.lexsort((b.disc_b, b.wall, b.disc_a))
        np.testing.assert_array_equal(getattr(b, name)[order_b], getattr(a, name)[order_a])
    for name in ("overlap", "normal_force", "shear_force", "normal", "point"):
        expected = getattr(a, name)[order_a]
        np.testing.assert_allclose(getattr(b, name)[order_b], expected, rtol=1e-7,
                                   atol=1e-9 * float(np.max(np.abs(expected))))
    if reference.track_energy:
        # term by term; the positions agree to 1e-11 of the scene, the energies to the same order
        for field in ("kinetic", "gravitational", "strain_normal", "strain_shear", "strain_bond", "dissipated_normal",
                      "dissipated_friction", "dissipated_damping", "dissipated_bond", "residual"):
            assert getattr(fast.energy, field) == pytest.approx(getattr(reference.energy, field), rel=1e-8, abs=1e-6)
        if "damping, ledger" in scene:  # the mixed scene's terms compared are not zero
            assert reference.energy.dissipated_friction > 0.0 and reference.energy.dissipated_damping > 0.0


#: every registered law through both kernels: each normal law with Coulomb, each tangential law with
#: the linear spring (the registry, not a list: tests/helpers.py)
REGISTERED_MODELS = [ContactModel(law, Coulomb()) for law in registered_normal_laws((0.3,))] + [
    ContactModel(LinearElastic(), law) for law in registered_tangential_laws()]


@pytest.mark.parametrize("model", REGISTERED_MODELS, ids=repr)
def test_every_registered_law_runs_compiled_as_the_numpy_reference(model):
    runs = {}
    for kernel in ("numpy", "compiled"):
        sim = column_collapse(8, 8, model=model, kernel=kernel)
        assert sim.kernel == kernel
        sim.run(steps=800)
        runs[kernel] = sim
    assert len(runs["numpy"].contacts) >= 8
    scale = float(np.max(np.abs(runs["numpy"].bodies.position)))
    np.testing.assert_allclose(runs["compiled"].bodies.position, runs["numpy"].bodies.position, rtol=0,
                               atol=1e-11 * scale)
    np.testing.assert_allclose(runs["compiled"].bodies.velocity, runs["numpy"].bodies.velocity, rtol=0, atol=1e-8)


def test_compiled_kernel_is_chosen_only_when_every_law_has_a_twin():
    class Stiffening(NormalLaw):
        """A third-party law with no one-contact twin."""

        def normal_force(self, batch, history):
            return batch.kn * np.maximum(batch.overlap, 0.0) * 1.1, history

        def stored_energy(self, batch, normal_force, history):
            return 0.5 * normal_force**2 / (1.1 * batch.kn)

    assert column_collapse(3, 3).kernel == "compiled"
    odd = ContactModel(Stiffening(), Coulomb())
    assert column_collapse(3, 3, model=odd).kernel == "numpy"
    with pytest.raises(ValueError, match=r"particle_model.*Stiffening.*compiled twin"):
        column_collapse(3, 3, model=odd, kernel="compiled")
    with pytest.raises(ValueError, match="kernel = 'fast' is not one of"):
        column_collapse(3, 3, kernel="fast")


finite = st.floats(-1e3, 1e3, allow_nan=False)
positive = st.floats(1e-3, 1e3, allow_nan=False)


@given(overlap=st.floats(-1e-3, 1e-2), increment=st.floats(-1e-3, 1e-3), rate=st.floats(-5.0, 5.0),
       kn=st.floats(1e5, 1e9), mass=positive, history=st.floats(0.0, 1e6), cr=st.floats(0.05, 1.0))
def test_normal_twins_compute_what_the_array_laws_compute(overlap, increment, rate, kn, mass, history, cr):
    batch = ContactBatch(np.array([overlap]), np.array([increment]), np.array([rate]), np.array([0.0]),
                         np.array([kn]), np.array([kn]), np.array([0.5]), np.array([mass]), 1e-5)
    for law in registered_normal_laws((cr,)):
        arrays = {}
        for name in law.history_fields:  # a value of the field's kind
            if name == "max_overlap":
                arrays[name] = np.array([abs(history) * 1e-8 + max(overlap, 0.0)])  # U_max >= U_n
            elif "rate" in name:
                arrays[name] = np.array([rate - increment * 1e4])  # the rate of the last step
            else:
                arrays[name] = np.array([history])
        force, new = law.normal_force(batch, arrays)
        stored = law.stored_energy(batch, force, new)
        twin, params = law.scalar_twin()
        old = [arrays[name][0] for name in law.history_fields]
        f, *h, e = twin(*params, overlap, increment, rate, kn, mass, 1e-5, *old)
        assert len(h) == len(law.history_fields), law
        assert f == pytest.approx(float(force[0]), rel=1e-12, abs=1e-9), law
        assert e == pytest.approx(float(stored[0]), rel=1e-12, abs=1e-12), law
        for value, name in zip(h, law.history_fields, strict=True):
            assert value == pytest.approx(float(new[name][0]), rel=1e-12, abs=1e-15), law


@given(increment=st.floats(-1e-3, 1e-3), ks=st.floats(1e5, 1e9), tan=st.floats(0.0, 2.0),
       normal_force=st.floats(-1e3, 1e6), before=st.floats(-1e6, 1e6), rs=st.floats(0.0, 1e4))
def test_tangential_twins_compute_what_the_array_laws_compute(increment, ks, tan, normal_force, before, rs):
    batch = ContactBatch(np.array([1e-3]), np.array([0.0]), np.array([0.0]), np.array([increment]),
                         np.array([ks]), np.array([ks]), np.array([tan]), np.array([1.0]), 1e-5)
    for law in (*registered_tangential_laws(), Coulomb(Rs=rs)):
        arrays = {"shear_force": np.array([before])} if law.history_fields else {}
        force, new = law.shear_force(batch, np.array([normal_force]), arrays)
        stored = law.stored_energy(batch, force, new)
        twin, params = law.scalar_twin()
        f, *h, e = twin(*params, increment, ks, tan, normal_force, *([before] if law.history_fields else []))
        assert len(h) == len(law.history_fields), law
        assert f == pytest.approx(float(force[0]), rel=1e-12, abs=1e-9), law
        assert e == pytest.approx(float(stored[0]), rel=1e-12, abs=1e-12), law
        if law.history_fields:
            assert h[0] == pytest.approx(float(new["shear_force"][0]), rel=1e-12, abs=1e-9), law


WALLS = [Segment((0.0, 0.0), (4.0, 1.0), BED), Segment((0.0, 0.0), (4.0, 1.0), BED, side="left", end_caps=(False, True)),
         Segment((4.0, 1.0), (6.0, -1.0), BED, side="right", end_caps=(True, False)),
         Arc((1.0, 2.0), 2.5, 190.0, 350.0, BED), Arc((1.0, 2.0), 2.5, 190.0, 350.0, BED, side="inside"),
         Arc((-3.0, 0.0), 1.5, -60.0, 60.0, BED, side="outside", end_caps=(True, True))]


#: a profile with a convex corner (ledge -> slope) and two tangent joints (slope -> arc -> flat)
PROFILE = slope_arc_flat(45.0, 3.0, 2.0, 4.0, BED, foot_x=2.0, back_length=2.0)


@given(x=st.floats(-6.0, 8.0), y=st.floats(-4.0, 5.0), profile=st.booleans())
def test_wall_distance_twin_matches_wall_arrays(x, y, profile):
    walls = WallArrays.from_walls(PROFILE if profile else WALLS)
    index = np.arange(len(walls))
    distance, normal, capped = walls.distance_and_gap(np.tile([x, y], (len(walls), 1)), index)
    for k in index:
        d, n_x, n_y, c = compiled.wall_distance(x, y, k, walls.kind, walls.p0, walls.p1, walls.angle0, walls.span,
                                                walls.caps, walls.side, walls.neighbour, walls.neighbour_end, walls.corner)
        assert c == pytest.approx(capped[k], abs=1e-12), (k, x, y)
        if math.isinf(distance[k]):
            assert math.isinf(d), (k, x, y)
            continue
        assert d == pytest.approx(distance[k], abs=1e-12), (k, x, y)
        if abs(distance[k]) > 1e-9:
            assert (n_x, n_y) == pytest.approx(tuple(normal[k]), abs=1e-9), (k, x, y)


class _Stiffer(LinearElastic):
    """A user's law: F = 2 K_n U, overriding the array methods only (the twin is LinearElastic's)."""

    def normal_force(self, batch, history):
        return 2.0 * batch.kn * np.maximum(batch.overlap, 0.0), history

    def stored_energy(self, batch, normal_force, history):
        return 0.25 * normal_force**2 / batch.kn


def test_an_inherited_twin_is_not_used_for_a_law_that_overrides_its_equation():
    """kernel='auto' must run _Stiffer's own equation (through NumPy), not its parent's twin: the
    disc bounces off the floor as with kernel='numpy' (before: the compiled loop ran F = K_n U)."""
    runs = {}
    for kernel in ("auto", "numpy"):
        sim = column_collapse(3, 3, model=ContactModel(_Stiffer(), Coulomb()), kernel=kernel)
        sim.run(steps=400)
        runs[kernel] = sim
    assert runs["auto"].kernel == "numpy"
    np.testing.assert_array_equal(runs["auto"].bodies.position, runs["numpy"].bodies.position)
    with pytest.raises(ValueError, match=r"_Stiffer overrides its array methods but inherits scalar_twin\(\) from "
                                         r"LinearElastic"):
        column_collapse(3, 3, model=ContactModel(_Stiffer(), Coulomb()), kernel="compiled")


def test_check_contact_law_compares_a_twin_with_the_array_methods():
    """A law that declares its own twin but whose twin computes another equation is caught."""
    from contact_laws.linear_elastic import linear_elastic_contact
    from contact_laws.testing import check_contact_law

    class WrongTwin(_Stiffer):
        def scalar_twin(self):
            return linear_elastic_contact, ()

    with pytest.raises(AssertionError, match="compiled twin linear_elastic_contact disagrees with the array methods"):
        check_contact_law(WrongTwin())
    measured = check_contact_law(_Stiffer())  # its inherited twin is not used: reported, not a failure
    assert "not used" in measured["compiled_twin"]
    assert check_contact_law(HystereticCR(CR=0.3))["twin_worst_relative_error"] < 1e-12
    assert check_contact_law(Coulomb(Rs=10.0))["twin_worst_relative_error"] < 1e-12


#: run in a fresh interpreter with NUMBA_NUM_THREADS=2: the same column collapse on the serial kernel
#: (threads=1), and on the parallel one with two threads and with one (numba.set_num_threads held at
#: 1), through the compiled loop and one Python step at a time; the arrays go to the .npz named by argv[1]
_TWO_THREADS_SCRIPT = """
import sys
import numba
import numpy as np
from pydem_edu.compiled import kernel_cache
from pydem_edu.scenarios.column_collapse import column_collapse

assert numba.config.NUMBA_NUM_THREADS == 2, numba.config.NUMBA_NUM_THREADS
set_num_threads = numba.set_num_threads
LEDGER = ("kinetic_translation", "kinetic_rotation", "gravitational", "strain_normal", "strain_shear",
          "dissipated_normal", "dissipated_friction", "dissipated_damping")
arrays = {}
for loop in ("python", "compiled"):  # the Python steps first: they call the parallel pass from Python
    for run, threads in (("serial", 1), ("parallel2", 2), ("parallel1", 2)):
        numba.set_num_threads = set_num_threads if run != "parallel1" else (lambda n: set_num_threads(1))
        sim = column_collapse(12, 12, track_energy=True, kernel="compiled", threads=threads)
        if loop == "python":
            sim._compiled_loop_applies = lambda: False
        parallel = kernel_cache.kernel_for(sim.particle_model, sim.wall_model, parallel=True).module
        used_before = len(parallel.pair_forces.signatures)
        sim.run(steps=1200)
        if loop == "python" and run != "parallel1":  # the parallel module's pairs ran only for threads > 1
            assert (len(parallel.pair_forces.signatures) > used_before) == (run == "parallel2")
        assert numba.get_num_threads() == (1 if run == "parallel1" else 2) or run == "serial"
        key = f"{loop}_{run}"
        for name in ("position", "velocity", "angle", "angular_velocity"):
            arrays[f"{key}_{name}"] = getattr(sim.bodies, name)
        arrays[f"{key}_ledger"] = np.array([getattr(sim.energy, k) for k in LEDGER])
        arrays[f"{key}_contacts"] = np.array(len(sim.contacts))
np.savez(sys.argv[1], **arrays)
"""


def test_the_parallel_kernel_takes_the_serial_steps_bit_for_bit_on_any_machine(tmp_path):
    """``Simulation(threads=2)`` runs the stages of the step on the threads over fixed pieces
    (pydem_edu.compiled.chunks), the serial kernel runs the same pieces one after the other: the
    trajectory and the energy ledger are the same to the last bit on the serial kernel and on the
    parallel one with two threads or one.  tests/test_compiled_steps.py checks it in this process,
    and skips where Numba has one thread; here a fresh interpreter is given two threads
    (NUMBA_NUM_THREADS=2, allowed on a one-core machine: the threads then share the core), so the
    parallel kernel runs and is compared on every machine."""
    import os
    import subprocess
    import sys

    out = tmp_path / "threads.npz"
    subprocess.run([sys.executable, "-c", _TWO_THREADS_SCRIPT, str(out)], check=True,
                   env={**os.environ, "NUMBA_NUM_THREADS": "2"})
    with np.load(out) as runs:
        for loop in ("python", "compiled"):
            for name in ("position", "velocity", "angle", "angular_velocity", "contacts", "ledger"):
                for run in ("parallel2", "parallel1"):
                    np.testing.assert_array_equal(runs[f"{loop}_{run}_{name}"], runs[f"{loop}_serial_{name}"],
                                                  err_msg=f"{loop} {run} {name}")
            assert int(runs[f"{loop}_serial_contacts"]) > 100  # a dense scene: the threads split many contacts
        np.testing.assert_array_equal(runs["compiled_parallel2_position"], runs["python_parallel2_position"])
