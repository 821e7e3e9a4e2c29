"""``Simulation.run`` refuses a number of steps, a check interval or a duration it cannot honour.

Each refusal is an InputError naming the parameter and the value: before, ``steps=-5`` ran 0
steps, ``steps=2.7`` ran 2, ``check_every=-3`` looped forever (the chunk to the next check was
negative), ``check_every=0`` divided by zero and ``steps='ten'`` failed in a bare int().
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from pydem_edu import Disc, Material, Simulation
from pydem_edu.errors import InputError

ROCK = Material(density=2650.0, kn=1e8, ks=1e8, friction_deg=20.0)


def _falling_disc() -> Simulation:
    return Simulation([Disc(0.3, ROCK, position=(0.0, 10.0))])


@pytest.mark.parametrize("steps", [-5, 2.7, "ten", True, [5]])
def test_steps_must_be_a_whole_number_of_at_least_zero(steps):
    sim = _falling_disc()
    with pytest.raises(InputError, match=re.escape(f"steps = {steps!r} must be an integer >= 0")):
        sim.run(steps=steps)
    assert sim.step_count == 0, "nothing ran"


@pytest.mark.parametrize("check_every", [-3, 0, 2.5, "10"])
def test_check_every_must_be_a_whole_number_of_at_least_one(check_every):
    """``until`` stops the old code at its first check, so a refusal that is missing fails here
    instead of looping forever."""
    sim = _falling_disc()
    with pytest.raises(InputError, match=re.escape(f"check_every = {check_every!r} must be an integer >= 1")):
        sim.run(steps=5, check_every=check_every, until=lambda s: True)
    assert sim.step_count == 0


@pytest.mark.parametrize("name", ["duration", "max_duration"])
@pytest.mark.parametrize("value", [-1.0, 0.0, math.nan, math.inf, "0.5", True])
def test_durations_must_be_positive_finite_numbers(name, value):
    sim = _falling_disc()
    with pytest.raises(InputError, match=re.escape(f"{name} = {value!r}")):
        sim.run(**{name: value}, until=lambda s: True)


def test_until_must_be_callable():
    with pytest.raises(InputError, match=r"until = 3 must be a callable"):
        _falling_disc().run(steps=5, until=3)


def test_numpy_integers_are_whole_numbers_and_zero_steps_run_none():
    """A count from a NumPy computation is an integer too; ``steps=0`` (a loop that has no step left)
    is a run of no step, not an error."""
    sim = _falling_disc()
    sim.run(steps=np.int64(7), check_every=np.int32(3))
    assert sim.step_count == 7
    sim.run(steps=0)
    assert sim.step_count == 7
