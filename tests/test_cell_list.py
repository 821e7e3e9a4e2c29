"""The compiled broad phase finds the k-d tree's candidates, in the same order, and carries history the same way."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pydem_edu.contacts.history import PairHistory
from pydem_edu.contacts.neighbours import NeighbourList, pair_keys
from pydem_edu.walls import WallArrays


def _scene(seed: int, n: int, spread: float, outliers: int):
    rng = np.random.default_rng(seed)
    positions = rng.uniform(0.0, spread, (n, 2))
    positions[:outliers] += rng.uniform(-500.0, 500.0, (outliers, 2))  # a few grains far away
    radius = rng.uniform(0.2, 0.4, n)
    body = np.arange(n) // rng.integers(1, 3)  # some bodies of two discs
    fixed = rng.random(n) < 0.1
    a = rng.integers(0, n, max(n // 10, 1))
    b = (a + 1) % n
    excluded = np.unique(pair_keys(a, b, n))
    return positions, radius, body, fixed, excluded


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10**6), n=st.integers(1, 400), spread=st.floats(0.5, 40.0), outliers=st.integers(0, 3),
       skin=st.floats(0.01, 1.0))
def test_cell_list_finds_the_kdtree_candidates_in_the_same_order(seed, n, spread, outliers, skin):
    positions, radius, body, fixed, excluded = _scene(seed, n, spread, min(outliers, n))
    walls = WallArrays.from_walls([])
    reference = NeighbourList(skin, search="kdtree").build(positions, radius, body, fixed, excluded, walls)
    fast = NeighbourList(skin, search="cells").build(positions, radius, body, fixed, excluded, walls)
    keys = pair_keys(reference.disc_a, reference.disc_b, n)
    order = np.argsort(keys)
    np.testing.assert_array_equal(fast.disc_a, reference.disc_a[order])
    np.testing.assert_array_equal(fast.disc_b, reference.disc_b[order])
    assert np.all(fast.disc_a < fast.disc_b)
    gap = np.hypot(*(positions[fast.disc_a] - positions[fast.disc_b]).T) - radius[fast.disc_a] - radius[fast.disc_b]
    assert np.all(gap < skin) and not np.any(np.isin(pair_keys(fast.disc_a, fast.disc_b, n), excluded))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10**6), old=st.integers(0, 60), new=st.integers(0, 60), fields=st.integers(1, 5))
def test_compiled_history_carry_over_moves_the_same_values(seed, old, new, fields):
    rng = np.random.default_rng(seed)
    old_keys = np.unique(rng.integers(0, 100, old))
    new_keys = np.unique(rng.integers(0, 100, new))
    histories = []
    for compiled in (False, True):
        history = PairHistory(tuple(f"f{k}" for k in range(fields)), compiled=compiled)
        history.remap(old_keys)
        history.values = rng.normal(size=(fields, len(old_keys))) if not histories else histories[0][1].copy()
        before = history.values.copy()
        history.remap(new_keys)
        histories.append((history, before))
    (reference, before), (fast, _) = histories
    np.testing.assert_array_equal(fast.values, reference.values)
    np.testing.assert_array_equal(fast.keys, new_keys)
    survivors = np.isin(new_keys, old_keys)
    assert np.all(fast.values[:, ~survivors] == 0.0)
    np.testing.assert_array_equal(fast.values[:, survivors], before[:, np.isin(old_keys, new_keys)])


def test_rebuild_rule_is_the_same_in_both_searches():
    rng = np.random.default_rng(3)
    positions = rng.uniform(0.0, 5.0, (50, 2))
    lists = [NeighbourList(0.2, search=s) for s in ("kdtree", "cells")]
    for neighbours in lists:
        neighbours.build(positions, np.full(50, 0.1), np.arange(50), np.zeros(50, bool), np.zeros(0, np.int64),
                         WallArrays.from_walls([]))
    for step in (0.0999, 0.1001):  # skin / 2 = 0.1
        moved = positions.copy()
        moved[17, 0] += step
        assert [n.needs_rebuild(moved[:, 0], moved[:, 1]) for n in lists] == [step > 0.1] * 2


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6), n=st.integers(1, 300), skin=st.floats(0.01, 2.0))
def test_compiled_wall_candidates_are_the_numpy_ones(seed, n, skin):
    """The section 3 profile (one-sided slope, arc and flat, joined) and a box wall: discs above,
    near the joints and some deep under the bed are candidates (or not) alike in both searches."""
    from pydem_edu import Segment, slope_arc_flat

    from .helpers import BED

    walls = WallArrays.from_walls([*slope_arc_flat(45.0, 30.0, 12.0, 40.0, BED), Segment((-5.0, 40.0), (5.0, 35.0), BED)],
                                  smallest_linked_arc=0.5)
    rng = np.random.default_rng(seed)
    positions = np.column_stack([rng.uniform(-45.0, 45.0, n), rng.uniform(-8.0, 45.0, n)])
    radius = rng.uniform(0.2, 0.5, n)
    fixed = rng.random(n) < 0.05
    args = (positions, radius, np.arange(n), fixed, np.zeros(0, np.int64), walls)
    reference = NeighbourList(skin, search="kdtree").build(*args)
    fast = NeighbourList(skin, search="cells").build(*args)
    np.testing.assert_array_equal(fast.wall_disc, reference.wall_disc)
    np.testing.assert_array_equal(fast.wall, reference.wall)
