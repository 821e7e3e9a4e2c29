"""The preparation stage every kind shares: settle a packed mass under gravity behind its walls.

A REDF packing (:mod:`pydem_edu.packing.redf`) is built without gravity; before release the mass
settles under gravity with Cundall's local damping (eq 7), a preparation step only, until its
root-mean-square speed is below ``speed`` (checked every ``check_interval`` s, not before
``earliest`` s) or ``max_time`` s have passed.  The kinds differ only in these numbers, which
they keep as fields or constants of their own:

=========== ================= ============== ========== ==========================
kind        damping chi       check interval earliest   speed, max time
=========== ================= ============== ========== ==========================
avalanche   ``settle_damping`` 0.05 s        0.5 s      ``settle_speed``, ``max_settle_time``
chute       ``settle_damping`` 0.01 s        0.05 s     ``settle_speed``, ``max_settle_time``
heap        ``settle_damping`` 0.01 s        0.05 s     ``settle_speed``, ``max_settle_time``
=========== ================= ============== ========== ==========================

After settling, the caller sets the damping of the run (none in the paper's runs) and removes
the walls that held the mass (the release).
"""

from __future__ import annotations

from pydem_edu.damping import CundallLocalDamping
from pydem_edu.measure.flow import rms_speed
from pydem_edu.simulation import Simulation


def settle(sim: Simulation, *, damping_chi: float, speed: float, max_time: float, check_interval: float,
           earliest: float, progress: bool = False) -> float:
    """Settle ``sim`` under gravity with Cundall damping ``damping_chi`` (module docstring); returns the
    rms speed [m/s] at the end.  The damping is left in place: the caller sets the run's."""
    sim.damping = CundallLocalDamping(damping_chi)
    check = max(1, round(check_interval / sim.dt))
    sim.run(until=lambda s: s.time > earliest and rms_speed(s) < speed, check_every=check, max_duration=max_time,
            progress=progress)
    return rms_speed(sim)
