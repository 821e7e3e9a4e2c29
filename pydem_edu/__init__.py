"""pydem-edu: an educational 2-D discrete element method, after Banton et al. (2009).

The engine: bodies (:class:`Disc`, :class:`Clump`, :class:`Cluster`), walls (:class:`Segment`,
:class:`Arc`), integrators, damping and the :class:`Simulation` that composes them with the
contact models of the separate :mod:`contact_laws` package.
"""

from pydem_edu.bodies import Body, Clump, Cluster, Disc
from pydem_edu.damping import CundallLocalDamping, Damping, NoDamping
from pydem_edu.energy import EnergyLedger
from pydem_edu.errors import PreflightError, PydemError, SimulationError
from pydem_edu.integrators import Integrator, Leapfrog, VelocityVerlet
from pydem_edu.materials import Material
from pydem_edu.recorders import EnergyRecorder, Recorder
from pydem_edu.simulation import ContactArrays, Simulation
from pydem_edu.walls import Arc, Segment, Wall, slope_arc_flat

__version__ = "0.1.0"

__all__ = [
    "Arc",
    "Body",
    "Clump",
    "Cluster",
    "ContactArrays",
    "CundallLocalDamping",
    "Damping",
    "Disc",
    "EnergyLedger",
    "EnergyRecorder",
    "Integrator",
    "Leapfrog",
    "Material",
    "NoDamping",
    "PreflightError",
    "PydemError",
    "Recorder",
    "Segment",
    "Simulation",
    "SimulationError",
    "VelocityVerlet",
    "Wall",
    "slope_arc_flat",
]
