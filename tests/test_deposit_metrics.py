"""Deposit measurements (paper section 3.1) on synthetic deposits with known answers."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pydem_edu import Segment
from pydem_edu.measure import (
    deposit_metrics,
    front_position,
    gap_rule_extent,
    rear_position,
    solid_thickness_profile,
    spread,
    thickness,
    travel_angle,
)
from tests.helpers import BED

D = 0.6  # mean diameter [m]


def test_front_rule_stops_at_the_first_40_diameter_gap():
    body = np.linspace(0.0, 100.0, 201)  # a deposit 0-100 m, 0.5 m spacing
    stragglers = np.array([100.0 + 30 * D, 100.0 + 30 * D + 39 * D, 100.0 + 30 * D + 39 * D + 41 * D])
    x = np.concatenate([body, stragglers])
    # gaps of 30 and 39 diameters are bridged, the 41-diameter one ends the deposit
    assert front_position(x, D) == pytest.approx(100.0 + 69 * D)


def test_rear_rule_uses_7_5_diameters():
    body = np.linspace(50.0, 100.0, 101)
    x = np.concatenate([[50.0 - 7.0 * D, 50.0 - 7.0 * D - 8.0 * D], body])
    assert rear_position(x, D) == pytest.approx(50.0 - 7.0 * D)


def test_gap_rule_on_a_single_cluster_is_its_extent():
    x = np.random.default_rng(0).uniform(3.0, 9.0, 500)
    assert gap_rule_extent(x, 10 * D) == pytest.approx((x.min(), x.max()))


def test_travel_angle_and_spread():
    assert travel_angle(np.array([0.0, 364.6]), np.array([364.6, 0.0])) == pytest.approx(45.0)
    ring = np.column_stack([np.cos(np.linspace(0, 2 * np.pi, 400, endpoint=False)),
                            np.sin(np.linspace(0, 2 * np.pi, 400, endpoint=False))]) * 7.0 + (3.0, 4.0)
    assert spread(ring) == pytest.approx(7.0)
    line = np.column_stack([np.linspace(-1, 1, 100001), np.zeros(100001)]) * 50.0
    assert spread(line) == pytest.approx(100.0 / math.sqrt(12.0), rel=1e-4)  # uniform: L / sqrt(12)


def test_thickness_is_measured_from_the_bed():
    bed = [Segment((-10.0, 0.0), (10.0, 0.0), BED)]
    column = np.column_stack([np.zeros(5), 0.3 + 0.6 * np.arange(5)])
    assert thickness(column, np.full(5, 0.3), bed) == pytest.approx(3.0)


def test_deposit_metrics_of_a_uniform_flat_deposit():
    """A uniform layer 2 discs thick from x = 300 to 700 m, a mass released with its corner at (0, H)."""
    H = 364.6
    x = np.repeat(np.arange(300.0, 700.0 + 1e-9, 0.6), 2)
    y = np.tile([0.3, 0.9], len(x) // 2)
    centres = np.column_stack([x, y])
    initial = np.array([20.0, 350.0])
    m = deposit_metrics(centres, np.full(len(x), 0.3), D, initial, np.array([0.0, H]),
                        [Segment((-10.0, 0.0), (2000.0, 0.0), BED)])
    assert m.X_front == pytest.approx(x.max()) and m.X_rear == pytest.approx(300.0)
    assert m.L == pytest.approx(x.max())
    assert m.F == pytest.approx(math.degrees(math.atan(H / x.max())))
    assert m.Lf == pytest.approx(x.max() - 300.0)
    assert m.Tf == pytest.approx(1.2)
    gf = centres.mean(axis=0)
    assert m.G == pytest.approx(math.degrees(math.atan((350.0 - gf[1]) / (gf[0] - 20.0))))
    assert m.sigma == pytest.approx(math.sqrt(np.var(x) + np.var(y)))


def test_a_grain_in_mid_bounce_is_not_deposit_thickness():
    """Tf over the particles touching something; a grain 40 m up (CR = 1 bounces for ever) is left out."""
    x = np.repeat(np.arange(300.0, 400.0 + 1e-9, 0.6), 2)
    y = np.tile([0.3, 0.9], len(x) // 2)
    centres = np.vstack([np.column_stack([x, y]), [[350.0, 40.0]]])
    touching = np.r_[np.ones(len(x), dtype=bool), False]
    bed = [Segment((-10.0, 0.0), (2000.0, 0.0), BED)]
    args = (centres, np.full(len(centres), 0.3), D, np.array([20.0, 350.0]), np.array([0.0, 364.6]), bed)
    assert deposit_metrics(*args).Tf == pytest.approx(40.3)
    assert deposit_metrics(*args, thickness_mask=touching).Tf == pytest.approx(1.2)
    # masses weight G_f: a grain a million times heavier than the rest puts G_f at itself
    masses = np.ones(len(centres))
    masses[-1] = 1e6
    assert deposit_metrics(*args, masses=masses).G == pytest.approx(math.degrees(math.atan2(350.0 - 40.0, 350.0 - 20.0)),
                                                                    abs=0.01)


@settings(max_examples=50, deadline=None)
@given(st.integers(min_value=1, max_value=60), st.floats(min_value=0.5, max_value=30.0), st.integers(0, 2**31))
def test_solid_thickness_profile_keeps_the_discs_area(count: int, bin_width: float, seed: int) -> None:
    """The solid thickness integrates back to the discs' total area, whatever the column width."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform([-200.0, 0.0], [600.0, 40.0], size=(count, 2))
    radii = rng.uniform(0.5, 2.0, size=count)
    x, thickness = solid_thickness_profile(centres, radii, bin_width)
    assert np.all(np.diff(x) > 0) and np.all(thickness > 0)
    assert np.sum(thickness) * bin_width == pytest.approx(np.sum(np.pi * radii**2), rel=1e-12)
    # every column centre lies within half a column of a disc centre
    assert np.all(np.min(np.abs(x[:, None] - centres[None, :, 0]), axis=1) <= 0.5 * bin_width + 1e-9)
