"""What a user reads of the contacts: the contacts in force at the last step, both kinds in one table.

``Simulation.contacts`` gathers, from the two contact stages, the rows of the contacts that
were in force at the last force evaluation (particle pairs first, then wall contacts), with
their bodies, discs, overlap, forces, normal and point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pydem_edu.stages.contacts import DiscPairContacts, DiscWallContacts
from pydem_edu.state import DiscArrays


@dataclass
class ContactArrays:
    """The contacts in force at the last step (one row per contact).

    body_a, body_b : body rows (body_b = -1 for a wall contact); wall : wall row or -1;
    disc_a, disc_b : disc rows (disc_b = -1 for a wall); overlap [m]; normal_force,
    shear_force [N]; normal (n, 2) unit vector from b (or the wall) to a; point (n, 2) [m].
    """

    body_a: np.ndarray
    body_b: np.ndarray
    wall: np.ndarray
    disc_a: np.ndarray
    disc_b: np.ndarray
    overlap: np.ndarray
    normal_force: np.ndarray
    shear_force: np.ndarray
    normal: np.ndarray
    point: np.ndarray

    def __len__(self) -> int:
        return int(self.overlap.shape[0])

    @property
    def pairs(self) -> np.ndarray:
        """(n, 2) body rows of each contact (-1 for a wall)."""
        return np.column_stack([self.body_a, self.body_b])

    @property
    def is_wall(self) -> np.ndarray:
        return self.wall >= 0


def contacts_in_force(pairs: DiscPairContacts, wall_contacts: DiscWallContacts, discs: DiscArrays,
                      n_surfaces: int) -> ContactArrays:
    """The contacts in force at the last evaluation of both stages (particle pairs, then wall contacts)."""
    parts = []
    for contact_set, is_wall in ((pairs, False), (wall_contacts, True)):
        last = contact_set.last
        if not last:
            continue
        disc_a, second = contact_set.contact_discs(len(discs), n_surfaces)
        parts.append(
            dict(
                body_a=discs.body[disc_a],
                body_b=np.full(len(disc_a), -1) if is_wall else discs.body[second],
                wall=last["wall"] if is_wall else np.full(len(disc_a), -1),
                disc_a=disc_a,
                disc_b=np.full(len(disc_a), -1) if is_wall else second,
                overlap=last["overlap"],
                normal_force=last["normal_force"],
                shear_force=last["shear_force"],
                normal=np.column_stack([last["normal_x"], last["normal_y"]]),
                point=np.column_stack([last["point_x"], last["point_y"]]),
            )
        )
    if not parts:
        empty = np.zeros(0)
        ints = np.zeros(0, dtype=np.int64)
        return ContactArrays(ints, ints, ints, ints, ints, empty, empty, empty, np.zeros((0, 2)), np.zeros((0, 2)))
    return ContactArrays(**{k: np.concatenate([p[k] for p in parts]) for k in parts[0]})
