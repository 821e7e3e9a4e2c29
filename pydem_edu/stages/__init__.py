"""The stages of a time step, each owning its state (docs/concepts.md, one time step).

A :class:`~pydem_edu.simulation.Simulation` step runs, in order:

1. disc positions from the bodies (``Simulation._disc_coordinates_and_arms``);
2. the neighbour search: the Verlet list, rebuilt when a disc has moved half the skin
   (:class:`~pydem_edu.contacts.neighbours.NeighbourList`);
3. one contact stage per kind of pair (:mod:`pydem_edu.stages.contacts`):
   :class:`DiscPairContacts` and :class:`DiscWallContacts` hold their candidates, the
   candidates' pair properties (eqs 1-3) and history, run the narrow phase and the laws, and
   add the forces to the bodies;
4. the bonds of clusters (:class:`~pydem_edu.stages.bonds.BondStage`);
5. gravity and damping (``Simulation._compute_forces``, :mod:`pydem_edu.damping`);
6. the integrator (:mod:`pydem_edu.integrators`);
7. the checks (:mod:`pydem_edu.timestep`) and the energy ledger (:mod:`pydem_edu.energy`).

The NumPy methods of the stages are the reference text; their compiled twins
(:mod:`pydem_edu.contacts.compiled`, and :mod:`pydem_edu.compiled_steps` for many steps in one
call) do the same arithmetic.
"""

from pydem_edu.stages.bonds import BondStage
from pydem_edu.stages.contacts import ContactStage, DiscPairContacts, DiscWallContacts

__all__ = ["BondStage", "ContactStage", "DiscPairContacts", "DiscWallContacts"]
