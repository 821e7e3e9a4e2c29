"""The compiled engine (Numba): the same arithmetic as the NumPy stages, in loops over the contacts.

* :mod:`~pydem_edu.compiled.geometry`: the narrow phase, disc-disc and disc-wall, for one contact
  at a time (law-independent, compiled once);
* :mod:`~pydem_edu.compiled.step_template`: the contact loop and the time loop, written once
  against four law functions;
* :mod:`~pydem_edu.compiled.kernel_cache`: for a simulation's laws, the module that defines those
  four from the laws' one-contact functions and holds the template's loops, generated, imported and
  cached so that every law, a user's too, runs in the same compiled loop.

docs/concepts.md, "Two kernels", says how the two paths are kept in agreement.
"""

import os

import numba

# Numba's own work queue for the parallel loop (unless the user chose a layer): the OpenMP layer
# kills a process forked after the parent loaded a parallel function, and the sweeps and Table 2
# fork their worker processes after the parent has packed or run a simulation
if "NUMBA_THREADING_LAYER" not in os.environ:
    numba.config.THREADING_LAYER = "workqueue"
