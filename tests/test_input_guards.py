"""Input that used to pass silently, or fail only once a run had started, is refused when it is given.

Each test builds a scenario, a file or a body and checks the refusal: nothing is packed or run.
The refusals name the parameter, its value and what is allowed (tests/test_bad_input.py has the
older ones).
"""

from __future__ import annotations

import numpy as np
import pytest

from pydem_edu import Clump, Cluster, Disc
from pydem_edu.bodies.shapes import ParticleShape
from pydem_edu.errors import InputError
from tests.helpers import ROCK


# ---------------------------------------------------------------------- bodies
@pytest.mark.parametrize("make", [
    lambda fixed: Disc(0.3, ROCK, fixed=fixed),
    lambda fixed: Clump([(0.0, 0.0, 0.3), (0.3, 0.0, 0.2)], ROCK, fixed=fixed),
    lambda fixed: Cluster([(0.0, 0.0, 0.3), (0.5, 0.0, 0.2)], ROCK, fixed=fixed),
    lambda fixed: ParticleShape.disc(0.3).make(ROCK, fixed=fixed),
], ids=["Disc", "Clump", "Cluster", "ParticleShape.make"])
@pytest.mark.parametrize("value", ["no", "False", 0, 1, None, 0.0])
def test_a_flag_that_is_not_true_or_false_is_refused(make, value):
    """``Disc(fixed='no')`` made a fixed disc (bool('no') is True)."""
    with pytest.raises(InputError, match=f"fixed = {value!r} must be True or False"):
        make(value)


def test_numpy_booleans_are_flags_too():
    assert Disc(0.3, ROCK, fixed=np.bool_(True)).fixed is True
    assert Disc(0.3, ROCK, fixed=False).fixed is False


@pytest.mark.parametrize("tolerance", [100.0, 0.02, -1e-9, float("nan")])
def test_a_touch_tolerance_beyond_a_fraction_of_the_smaller_radius_is_refused(tolerance):
    """touch_tolerance = 100 m bonded discs metres apart: the gap still counted as touching is at most
    MAX_TOUCH_FRACTION of the cluster's smallest radius (here 0.05 x 0.2 m = 0.01 m)."""
    with pytest.raises(InputError) as error:
        Cluster([(0.0, 0.0, 0.3), (4.9, 0.0, 0.2)], ROCK, touch_tolerance=tolerance)
    message = str(error.value)
    assert f"touch_tolerance = {tolerance!r}" in message and "[0, 0.01] m" in message
    assert "5 % of the smallest disc radius, 0.2 m" in message


def test_a_gap_within_the_touch_tolerance_is_bonded():
    cluster = Cluster([(0.0, 0.0, 0.3), (0.509, 0.0, 0.2)], ROCK, touch_tolerance=0.01)  # gap 0.009 m
    assert cluster.bond_pairs == [(0, 1)]
