"""The compiled time loop (``leapfrog_steps`` of pydem_edu/compiled/step_template.py) takes the same steps as the Python step.

Each scene is run twice with the compiled contact kernel: once through the compiled loop (the
default for Leapfrog, no or Cundall damping, no bonds) and once one Python step at a time.  Both
do the same floating-point operations in the same order, so the trajectories, the contacts and
the energy ledger agree bit for bit, rebuilds, recorders and stops included.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from contact_laws import ContactModel, Coulomb, HystereticCR, LinearElastic, WaltonBraun
from pydem_edu import Arc, Clump, CundallLocalDamping, Disc, Material, Recorder, Segment, Simulation, VelocityVerlet
from pydem_edu.errors import SimulationError
from pydem_edu.scenarios.column_collapse import column_collapse

from .helpers import BED, ROCK

LEDGER = ("kinetic_translation", "kinetic_rotation", "gravitational", "strain_normal", "strain_shear",
          "dissipated_normal", "dissipated_friction", "dissipated_damping")


def _python_steps(sim: Simulation) -> Simulation:
    sim._compiled_loop_applies = lambda: False  # the reference: one Python step at a time
    return sim


def _clumps_in_a_bowl(damping: CundallLocalDamping) -> Simulation:
    """Discs and C-type clumps (0.3 m + 0.225 m discs) dropped into a bowl: a one-sided floor, an arc, a wall."""
    rng = np.random.default_rng(11)
    bodies = []
    for k in range(49):
        position = (0.2 + k % 7 * 1.0, 0.5 + k // 7 * 1.08)
        velocity, spin, angle = rng.uniform(-0.5, 0.5, 2), rng.uniform(-2.0, 2.0), rng.uniform(0.0, np.pi)
        if k % 2:
            bodies.append(Disc(rng.uniform(0.25, 0.35), ROCK, position=position, velocity=velocity,
                               angular_velocity=spin))
        else:
            bodies.append(Clump([(-0.2625, 0.0, 0.3), (0.2625, 0.0, 0.225)], ROCK, position=position, angle=angle,
                                velocity=velocity, angular_velocity=spin))
    walls = [Segment((-2.0, -0.6), (9.0, -0.6), BED, side="left"), Arc((3.2, 4.0), 5.5, 200.0, 340.0, BED,
                                                                         side="inside"),
             Segment((-0.8, -2.0), (-0.8, 9.0), BED)]
    return Simulation(bodies, walls, particle_model=ContactModel(HystereticCR(CR=0.3), Coulomb(),
                                                                 slip_limit_force="elastic"),
                      wall_model=ContactModel(WaltonBraun(CR=0.6), Coulomb(Rs=50.0)), damping=damping,
                      gravity=(0.0, -40.0), kernel="compiled", track_energy=True)


SCENES = {
    "column, dashpot + Coulomb, ledger": lambda: column_collapse(12, 12, track_energy=True, kernel="compiled"),
    "clumps in a bowl, hysteretic CR (elastic slip limit), Cundall damping, ledger": lambda: _clumps_in_a_bowl(
        CundallLocalDamping(0.1)),
}


@pytest.mark.parametrize("scene", SCENES)
def test_compiled_loop_takes_the_python_steps_bit_for_bit(scene):
    fast, reference = SCENES[scene](), _python_steps(SCENES[scene]())
    assert fast._compiled_loop_applies() and not reference._compiled_loop_applies()
    for sim in (fast, reference):
        sim.recorders = [Recorder(every=97, kinetic=lambda s: s.energy.kinetic_translation,
                                  contacts=lambda s: len(s.contacts), x=lambda s: s.bodies.position[:, 0])]
    for steps in (1, 500, 2500):  # a first step alone (it fixes the ledger's reference), then chunks
        fast.run(steps=steps - fast.step_count)
        reference.run(steps=steps - reference.step_count)
        np.testing.assert_array_equal(fast.bodies.position, reference.bodies.position)
        np.testing.assert_array_equal(fast.bodies.velocity, reference.bodies.velocity)
        np.testing.assert_array_equal(fast.bodies.angle, reference.bodies.angle)
        np.testing.assert_array_equal(fast.bodies.angular_velocity, reference.bodies.angular_velocity)
    assert fast.time == reference.time and fast.step_count == reference.step_count == 2500
    assert fast._neighbours.rebuilds == reference._neighbours.rebuilds > 2
    assert fast.integrator.force_evaluations == reference.integrator.force_evaluations == 2500
    a, b = fast.contacts, reference.contacts
    assert len(a) > 10
    for field in ("body_a", "body_b", "wall", "overlap", "normal_force", "shear_force", "normal", "point"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    if fast.track_energy:
        for name in LEDGER:  # sums in another order: equal to rounding
            assert getattr(fast.energy, name) == pytest.approx(getattr(reference.energy, name), rel=1e-12, abs=1e-6)
    record, expected = fast.recorders[0].as_arrays(), reference.recorders[0].as_arrays()
    assert list(record["step"]) == list(expected["step"]) == list(range(97, 2501, 97))
    for name in ("time", "kinetic", "contacts", "x"):
        np.testing.assert_array_equal(record[name], expected[name])


def test_run_until_stops_at_the_same_check_in_both_paths():
    sims = [column_collapse(8, 8, kernel="compiled"), _python_steps(column_collapse(8, 8, kernel="compiled"))]
    for sim in sims:
        sim.run(until=lambda s: s.bodies.position[:, 1].min() < 0.35, check_every=37, max_duration=5.0)
    assert sims[0].step_count == sims[1].step_count and sims[0].step_count % 37 == 0
    np.testing.assert_array_equal(sims[0].bodies.position, sims[1].bodies.position)


def test_other_configurations_take_the_python_step():
    assert not column_collapse(4, 4, kernel="numpy")._compiled_loop_applies()
    assert not column_collapse(4, 4, kernel="compiled", integrator=VelocityVerlet())._compiled_loop_applies()


def _too_soft(kernel_path: str) -> Simulation:
    """A disc thrown at a soft floor: its overlap passes max_overlap_fraction."""
    soft = Material(density=1000.0, kn=1.0e4, ks=1.0e4, friction_deg=20.0)
    sim = Simulation([Disc(0.5, soft, position=(0.0, 0.6), velocity=(0.0, -5.0))],
                     [Segment((-5.0, 0.0), (5.0, 0.0), soft, side="left")],
                     particle_model=ContactModel(LinearElastic(), Coulomb()), kernel="compiled",
                     max_self_weight_overlap=10.0)
    return _python_steps(sim) if kernel_path == "python" else sim


def test_an_overlap_past_the_limit_stops_both_paths_at_the_same_step_with_the_same_message():
    messages = []
    for path in ("compiled", "python"):
        sim = _too_soft(path)
        with pytest.raises(SimulationError, match="exceeds max_overlap_fraction") as error:
            sim.run(steps=100000)
        messages.append((str(error.value), sim.step_count))
    assert messages[0] == messages[1]


def test_a_non_finite_velocity_stops_the_compiled_loop_naming_the_body():
    sim = column_collapse(4, 4, kernel="compiled")
    sim.run(steps=3)
    sim.bodies.velocity[5, 1] = np.nan
    with pytest.raises(SimulationError, match="body 5 has a non-finite position or velocity"):
        sim.run(steps=10)
    assert sim.step_count == 4


@pytest.mark.parametrize("loop", ["compiled loop", "python steps"])
def test_two_threads_take_the_same_steps_as_one(loop):
    """The kernels cut their loops into fixed pieces (pydem_edu.compiled.chunks): the thread count
    changes no bit of the trajectory or the ledger."""
    import numba

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one thread only on this machine")
    sims = [column_collapse(14, 14, track_energy=True, kernel="compiled", threads=t) for t in (1, 2)]
    if loop == "python steps":
        sims = [_python_steps(sim) for sim in sims]
    for sim in sims:
        sim.run(steps=1500)
    np.testing.assert_array_equal(sims[0].bodies.position, sims[1].bodies.position)
    np.testing.assert_array_equal(sims[0].bodies.angular_velocity, sims[1].bodies.angular_velocity)
    assert [getattr(sims[0].energy, k) for k in LEDGER] == [getattr(sims[1].energy, k) for k in LEDGER]
    assert len(sims[0].contacts) > 100


@pytest.mark.parametrize("threads, message", [(0, "threads = 0 must be an integer from 1"),
                                              (2.0, "threads = 2.0 must be an integer"),
                                              (10**6, "threads = 1000000 must be an integer from 1 to")])
def test_a_bad_thread_count_is_refused(threads, message):
    with pytest.raises(ValueError, match=message):
        column_collapse(3, 3, threads=threads)


def test_omp_num_threads_below_the_threads_asked_is_warned(monkeypatch):
    """Numba's OpenMP layer obeys OMP_NUM_THREADS: threads = 2 under OMP_NUM_THREADS=1 would run on one
    thread without a word (measured: no faster), so the Simulation says so, naming the variable."""
    import numba

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one thread only on this machine")
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    with pytest.warns(UserWarning, match="OMP_NUM_THREADS=1 holds Numba's OpenMP threading layer to 1"):
        column_collapse(3, 3, kernel="compiled", threads=2)
    monkeypatch.setenv("OMP_NUM_THREADS", "2")
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        column_collapse(3, 3, kernel="compiled", threads=2)


def test_threads_need_the_compiled_kernel():
    with pytest.raises(ValueError, match="threads = 2 needs the compiled kernel"):
        column_collapse(3, 3, kernel="numpy", threads=2)


def _small_run(steps: int) -> list[float]:
    sim = column_collapse(5, 5, kernel="compiled")
    sim.run(steps=steps)
    return sim.bodies.position[:, 1].tolist()


def test_a_process_forked_after_a_parallel_run_still_runs():
    """Sweeps fork their workers after the parent ran a simulation: the threading layer must survive it."""
    from concurrent.futures import ProcessPoolExecutor

    column_collapse(5, 5, kernel="compiled", threads=2).run(steps=50)
    with ProcessPoolExecutor(max_workers=1) as pool:
        assert pool.submit(_small_run, 200).result() == _small_run(200)
