"""Per-contact history arrays aligned with the candidate list, carried across rebuilds by pair key."""

from __future__ import annotations

import numpy as np


class PairHistory:
    """Float arrays, one value per candidate pair, named by field.

    A candidate that is not in contact holds zeros.  When the neighbour list is rebuilt,
    :meth:`remap` moves each surviving pair's values to its new row (matching int64 keys with a
    sorted search, no Python loop over pairs); new pairs start at zero.
    """

    def __init__(self, fields: tuple[str, ...]) -> None:
        self.fields = tuple(fields)
        self.keys = np.zeros(0, dtype=np.int64)
        self.data: dict[str, np.ndarray] = {f: np.zeros(0) for f in self.fields}

    def __len__(self) -> int:
        return int(self.keys.shape[0])

    def remap(self, new_keys: np.ndarray) -> None:
        order = np.argsort(self.keys)
        sorted_keys = self.keys[order]
        slot = np.searchsorted(sorted_keys, new_keys)
        slot_clipped = np.minimum(slot, max(len(sorted_keys) - 1, 0))
        if len(sorted_keys):
            found = (slot < len(sorted_keys)) & (sorted_keys[slot_clipped] == new_keys)
        else:
            found = np.zeros(len(new_keys), dtype=bool)
        source = order[slot_clipped[found]]
        for f in self.fields:
            values = np.zeros(len(new_keys))
            if len(sorted_keys):
                values[found] = self.data[f][source]
            self.data[f] = values
        self.keys = np.asarray(new_keys, dtype=np.int64)

    def gather(self, rows: np.ndarray) -> dict[str, np.ndarray]:
        """Values of every field at ``rows``."""
        return {f: v[rows] for f, v in self.data.items()}

    def scatter(self, rows: np.ndarray, values: dict[str, np.ndarray]) -> None:
        """Set every field to ``values`` at ``rows`` and to zero elsewhere (opened contacts)."""
        n = len(self.keys)
        for f in self.fields:
            full = np.zeros(n)
            full[rows] = values[f]
            self.data[f] = full
