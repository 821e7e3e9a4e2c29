"""A run that creates energy says so: a dissipation term of the ledger that decreases is energy made
by the time integration (pydem_edu/energy.py, DissipationWatch; docs/concepts.md, the energy ledger).

The case is the README's elastic disc dropped 1 m: at dt_safety = 0.5 (5.44 steps per contact, let
through with min_steps_per_contact = 0) it bounced to 1.58 m within a minute while the ledger booked
dissipated_normal = -3380 J and its residual stayed -0.012 J, without a word.
"""

from __future__ import annotations

import warnings

import pytest

from contact_laws import ContactModel, Coulomb, HystereticCR, LinearElastic
from pydem_edu import Disc, Material, Segment, Simulation
from pydem_edu.errors import AccuracyWarning, EnergyCreatedWarning, InputError, SimulationError

ROCK = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=25.0)
KERNELS = ["numpy", "compiled"]


def _drop(law=None, dt_safety: float = 0.1, **options) -> Simulation:
    model = ContactModel(law or LinearElastic(), Coulomb())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AccuracyWarning)  # the pre-flight's own warning, tested elsewhere
        return Simulation([Disc(0.3, ROCK, position=(0.0, 1.3))], [Segment((-5.0, 0.0), (5.0, 0.0), ROCK)], model,
                          dt_safety=dt_safety, min_steps_per_contact=0.0, **options)


@pytest.mark.parametrize("kernel", KERNELS)
def test_an_elastic_disc_at_too_few_steps_per_contact_is_warned_once_naming_the_term_and_the_cause(kernel):
    """At 5.44 steps per contact dissipated_normal falls more than 2 % of the 9.1 kJ in play below its
    largest value in the second bounce (measured: at 1.4 s); the warning names the term, the joules,
    the step and time and the steps per contact, once in a run of 3 s (about six bounces)."""
    sim = _drop(dt_safety=0.5, kernel=kernel)
    with pytest.warns(EnergyCreatedWarning) as caught:
        sim.run(duration=3.0)
    created = [w for w in caught if issubclass(w.category, EnergyCreatedWarning)]
    assert len(created) == 1, [str(w.message) for w in created]
    message = str(created[0].message)
    for part in ("dissipated_normal fell", " J below its largest value", "5.44 at dt = 0.002031 s", "by step ", "t = "):
        assert part in message, (part, message)


@pytest.mark.parametrize("kernel", KERNELS)
def test_on_energy_created_raise_stops_the_run(kernel):
    sim = _drop(dt_safety=0.5, kernel=kernel, on_energy_created="raise")
    with pytest.raises(SimulationError, match=r"energy created: dissipated_normal fell .* \(at step \d+, t = "):
        sim.run(duration=3.0)
    assert sim.time < 3.0


def test_on_energy_created_ignore_is_silent_and_a_bad_choice_is_refused():
    sim = _drop(dt_safety=0.5, on_energy_created="ignore")
    with warnings.catch_warnings():
        warnings.simplefilter("error", EnergyCreatedWarning)
        sim.run(duration=3.0)  # the run that warned above
    assert sim.time == pytest.approx(3.0, abs=sim.dt)
    with pytest.raises(InputError, match=r"on_energy_created = 'stop'; allowed: 'warn', 'raise', 'ignore'"):
        _drop(on_energy_created="stop")


@pytest.mark.parametrize("law", [LinearElastic(), HystereticCR(CR=0.2)], ids=["elastic", "eqs_8_9"])
def test_the_default_time_step_is_silent(law):
    """At the default 27 steps per contact an elastic impact's energy is right to 0.3 % either way: over
    10 s (about ten bounces) dissipated_normal wanders 0.5 % of the energy in play below its largest
    value (measured), under the 2 % tolerance.  The hysteretic law dissipates 80 % per impact (its
    largest fall, 2.6e-6 of the energy in play, is inside an impact).  The compiled kernel only: the
    NumPy kernel's trajectory is the same to rounding (tests/test_compiled_kernel.py) and 24600 of its
    steps take 25 s."""
    sim = _drop(law, kernel="compiled")
    with warnings.catch_warnings():
        warnings.simplefilter("error", EnergyCreatedWarning)
        sim.run(duration=10.0)
    assert sim.step_count > 24000


def test_the_watch_sees_runs_shorter_than_check_every():
    """A loop of short runs (``sim.run(steps=10)``, shorter than check_every = 100) is watched too:
    the ledger is read at the end of every run."""
    sim = _drop(dt_safety=0.5)
    with pytest.warns(EnergyCreatedWarning):
        for _ in range(150):
            sim.run(steps=10)
