"""Per-contact history arrays aligned with the candidate list, carried across rebuilds by pair key."""

from __future__ import annotations

import numpy as np


class PairHistory:
    """Float values, one per field and candidate pair, in one (n_fields, n_candidates) array.

    ``values[i]`` is field ``fields[i]``; :attr:`data` gives the same rows by name.  A candidate
    that is not in contact holds zeros.  When the neighbour list is rebuilt, :meth:`remap` moves
    each surviving pair's values to its new row (matching int64 keys with a sorted search, no
    Python loop over pairs); new pairs start at zero.
    """

    def __init__(self, fields: tuple[str, ...], compiled: bool = False) -> None:
        self.fields = tuple(fields)
        self.compiled = bool(compiled)  # carry over by a compiled merge of the sorted keys (same values)
        self._index = {f: i for i, f in enumerate(self.fields)}
        self.keys = np.zeros(0, dtype=np.int64)
        self.values = np.zeros((len(self.fields), 0))

    def __len__(self) -> int:
        return int(self.keys.shape[0])

    @property
    def data(self) -> dict[str, np.ndarray]:
        """Every field by name (views into :attr:`values`)."""
        return {f: self.values[i] for i, f in enumerate(self.fields)}

    def set(self, field: str, values: np.ndarray) -> None:
        """Overwrite one field for every candidate."""
        self.values[self._index[field]] = values

    def remap(self, new_keys: np.ndarray) -> None:
        """Move each surviving candidate's values to its row in ``new_keys``; new candidates start at 0."""
        new_keys = np.asarray(new_keys, dtype=np.int64)
        if self.compiled and is_ascending(self.keys) and is_ascending(new_keys):
            from pydem_edu.contacts.cell_list import carry_history

            self.values = carry_history(self.keys, np.ascontiguousarray(self.values), new_keys)
            self.keys = new_keys
            return
        if is_ascending(self.keys):  # the engine keeps its candidates sorted by key: no sort needed
            order = np.arange(len(self.keys))
            sorted_keys = self.keys
        else:
            order = np.argsort(self.keys)
            sorted_keys = self.keys[order]
        slot = np.searchsorted(sorted_keys, new_keys)
        slot_clipped = np.minimum(slot, max(len(sorted_keys) - 1, 0))
        values = np.zeros((len(self.fields), len(new_keys)))
        if len(sorted_keys):
            found = (slot < len(sorted_keys)) & (sorted_keys[slot_clipped] == new_keys)
            values[:, found] = self.values[:, order[slot_clipped[found]]]
        self.values = values
        self.keys = np.asarray(new_keys, dtype=np.int64)

    def gather(self, rows: np.ndarray) -> dict[str, np.ndarray]:
        """Values of every field at ``rows``."""
        block = self.values[:, rows]
        return {f: block[i] for i, f in enumerate(self.fields)}

    def scatter(self, rows: np.ndarray, values: dict[str, np.ndarray]) -> None:
        """Set every field to ``values`` at ``rows`` and to zero elsewhere (opened contacts)."""
        full = np.zeros((len(self.fields), len(self.keys)))
        for i, f in enumerate(self.fields):
            full[i, rows] = values[f]
        self.values = full


def is_ascending(keys: np.ndarray) -> bool:
    return bool(keys.shape[0] < 2 or np.all(keys[1:] > keys[:-1]))
