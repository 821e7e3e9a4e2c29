"""The stages of a time step, each in a file of its own and owning its state (docs/concepts.md, one time step).

A :class:`~pydem_edu.simulation.Simulation` step runs, in order:

1. disc positions from the bodies (:class:`~pydem_edu.stages.positions.DiscPositions`);
2. the neighbour search: the Verlet list, rebuilt when a disc has moved half the skin
   (:class:`~pydem_edu.contacts.neighbours.NeighbourList`; ``Simulation._rebuild`` hands the new
   candidates to the contact stages);
3. one contact stage per kind of pair (:mod:`pydem_edu.stages.contacts`):
   :class:`DiscPairContacts` and :class:`DiscWallContacts` hold their candidates, the
   candidates' pair properties (eqs 1-3) and history, run the narrow phase and the laws, and
   add the forces to the bodies; :mod:`~pydem_edu.stages.contacts_in_force` is what a user
   reads of them (``Simulation.contacts``);
4. the bonds of clusters (:class:`~pydem_edu.stages.bonds.BondStage`);
5. gravity (:class:`~pydem_edu.stages.gravity.Gravity`) and damping (:mod:`pydem_edu.damping`);
6. the integrator (:mod:`pydem_edu.integrators`);
7. the checks (:mod:`pydem_edu.timestep`, with the pre-flight) and the energy ledger
   (:mod:`pydem_edu.energy`).

The NumPy methods of the stages are the reference text; their compiled twins
(:mod:`pydem_edu.compiled`: one kernel per combination of laws, the contact loop and many steps in
one call, driven by :mod:`~pydem_edu.stages.compiled_loop`) do the same arithmetic.  What changes
the system between steps (REDF's growth, friction, walls removed) is in
:mod:`pydem_edu.preparation`; which kernel runs is chosen in :mod:`pydem_edu.kernels`.
"""

from pydem_edu.stages import compiled_loop
from pydem_edu.stages.bonds import BondStage
from pydem_edu.stages.contacts import ContactStage, DiscPairContacts, DiscWallContacts
from pydem_edu.stages.gravity import Gravity
from pydem_edu.stages.positions import DiscPositions

__all__ = ["BondStage", "ContactStage", "DiscPairContacts", "DiscPositions", "DiscWallContacts", "Gravity",
           "compiled_loop"]
