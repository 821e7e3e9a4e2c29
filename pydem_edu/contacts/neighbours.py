"""Broad phase: a Verlet list of candidate disc pairs and disc-wall pairs.

Candidates are the pairs whose surfaces are closer than the ``skin`` [m].  The list stays valid
until some disc has moved more than skin/2 since it was built (two discs closing on each other
then close at most a skin), so it is rebuilt only then.  Two searches give the same candidates in
the same order: ``search="kdtree"`` (the reference text: SciPy's ``cKDTree.query_pairs``, a k-d
tree, O(N log N), then whole-array filters) and ``search="cells"`` (compiled loops over a sorted
cell list, :mod:`pydem_edu.contacts.cell_list`; the compiled kernel's default).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from pydem_edu.contacts import cell_list
from pydem_edu.walls import WallArrays

#: the pair searches of the broad phase (module docstring)
SEARCHES = ("kdtree", "cells")


@dataclass
class Candidates:
    """Candidate pairs found by the broad phase.

    disc_a, disc_b : (n,) disc rows of the particle pairs (disc_a < disc_b).
    wall_disc, wall : (m,) disc rows and wall rows of the disc-wall pairs.
    """

    disc_a: np.ndarray
    disc_b: np.ndarray
    wall_disc: np.ndarray
    wall: np.ndarray


def pair_keys(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """A unique int64 key per unordered pair (a, b) of rows < n."""
    low, high = np.minimum(a, b), np.maximum(a, b)
    return low.astype(np.int64) * n + high.astype(np.int64)


class NeighbourList:
    """Verlet list with skin [m]; ``search`` one of SEARCHES; ``rebuilds`` counts how often it was rebuilt."""

    def __init__(self, skin: float, search: str = "kdtree", parallel: bool = False) -> None:
        if search not in SEARCHES:
            raise ValueError(f"search = {search!r} is not one of {', '.join(map(repr, SEARCHES))}")
        self.skin = float(skin)
        self.search = search
        self.parallel = bool(parallel)  # the cell search on Numba's threads (the same candidates)
        self.rebuilds = 0
        self._reference: np.ndarray | None = None

    @property
    def reference(self) -> np.ndarray | None:
        """The disc positions (n, 2) [m] of the last build, or None (none yet, or invalidated)."""
        return self._reference

    def is_built_for(self, n_discs: int) -> bool:
        """True if the list was built, and not invalidated since, for ``n_discs`` discs."""
        return self._reference is not None and self._reference.shape[0] == n_discs

    def needs_rebuild(self, x: np.ndarray, y: np.ndarray) -> bool:
        """True if a disc (centres x, y [m]) moved more than skin/2 since the last build (or none was built)."""
        if not self.is_built_for(x.shape[0]):
            return True
        if self.search == "cells":
            return bool(cell_list.moved_more_than(x, y, self._reference, 0.5 * self.skin))
        dx = x - self._reference[:, 0]
        dy = y - self._reference[:, 1]
        return bool(np.max(dx * dx + dy * dy, initial=0.0) > 0.25 * self.skin**2)

    def invalidate(self) -> None:
        """Force a rebuild at the next check (e.g. after a bond broke or walls changed)."""
        self._reference = None

    def build(
        self,
        disc_positions: np.ndarray,
        radius: np.ndarray,
        disc_body: np.ndarray,
        disc_fixed: np.ndarray,
        excluded_keys: np.ndarray,
        walls: WallArrays,
    ) -> Candidates:
        """Candidate pairs for the current positions; records the positions as the reference."""
        self._reference = disc_positions.copy()
        self.rebuilds += 1
        n = len(radius)
        if self.search == "cells":
            search = cell_list.candidate_pairs_parallel if getattr(self, "parallel", False) else cell_list.candidate_pairs
            a, b = search(disc_positions[:, 0].copy(), disc_positions[:, 1].copy(), radius, disc_body, disc_fixed,
                          np.sort(excluded_keys), self.skin)
            return Candidates(a, b, *self._wall_candidates(disc_positions, radius, disc_fixed, walls))
        if n > 1:
            tree = cKDTree(disc_positions, balanced_tree=False, compact_nodes=False)  # faster to build
            pairs = tree.query_pairs(2.0 * float(radius.max()) + self.skin, output_type="ndarray")
        else:
            pairs = np.zeros((0, 2), dtype=np.int64)
        a, b = pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64)
        gap = np.hypot(*(disc_positions[a] - disc_positions[b]).T) - radius[a] - radius[b]
        keep = (gap < self.skin) & (disc_body[a] != disc_body[b]) & ~(disc_fixed[a] & disc_fixed[b])
        if excluded_keys.size:
            keep &= ~np.isin(pair_keys(a, b, n), excluded_keys)
        a, b = a[keep], b[keep]
        return Candidates(a, b, *self._wall_candidates(disc_positions, radius, disc_fixed, walls))

    def _wall_candidates(self, disc_positions: np.ndarray, radius: np.ndarray, disc_fixed: np.ndarray,
                         walls: WallArrays) -> tuple[np.ndarray, np.ndarray]:
        """(disc rows, wall rows) of the mobile discs closer than the skin to a wall (its ends capped)."""
        n = len(radius)
        if len(walls) and n and self.search == "cells":
            w = walls
            return cell_list.wall_candidates(
                np.ascontiguousarray(disc_positions[:, 0]), np.ascontiguousarray(disc_positions[:, 1]), radius,
                disc_fixed, self.skin, w.kind, w.p0, w.p1, w.angle0, w.span, w.caps, w.side, w.neighbour,
                w.neighbour_end, w.corner)
        if len(walls) and n:
            wall_disc = np.repeat(np.arange(n), len(walls))
            wall = np.tile(np.arange(len(walls)), n)
            distance, _ = walls.distance(disc_positions[wall_disc], wall, open_ends=False)
            near = (distance - radius[wall_disc] < self.skin) & ~disc_fixed[wall_disc]
            return wall_disc[near], wall[near]
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
