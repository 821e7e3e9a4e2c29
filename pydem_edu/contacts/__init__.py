"""Contact detection: broad phase (Verlet list), per-contact history, contact arrays."""

from pydem_edu.contacts.history import PairHistory
from pydem_edu.contacts.neighbours import Candidates, NeighbourList, pair_keys

__all__ = ["Candidates", "NeighbourList", "PairHistory", "pair_keys"]
