"""The compiled engine (Numba): the same arithmetic as the NumPy stages, in loops over the contacts.

* :mod:`~pydem_edu.compiled.geometry`: the narrow phase, disc-disc and disc-wall, for one contact
  at a time (law-independent, compiled once);
* :mod:`~pydem_edu.compiled.step_template`: the contact loop and the time loop, written once
  against four law functions, serial or on Numba's threads;
* :mod:`~pydem_edu.compiled.chunks`: the fixed pieces the loops are cut into, so that the thread
  count changes no result;
* :mod:`~pydem_edu.compiled.kernel_cache`: for a simulation's laws, the module that defines those
  four from the laws' one-contact functions and holds the template's loops, generated, imported and
  cached so that every law, a user's too, runs in the same compiled loop.

docs/concepts.md, "Two kernels", says how the two paths are kept in agreement.
"""

import os

import numba

# The threading layer of the parallel kernels (``Simulation(threads > 1)``), unless the user chose one
# (NUMBA_THREADING_LAYER): OpenMP first.  A parallel time loop launches five parallel loops a step,
# and a launch costs about 2 us with OpenMP against 35 us with Numba's own work queue (measured on
# the 2-core VM, 2026-12-22: python -m pydem_edu.benchmarks.threading_layers), which is a fifth of a
# step at N = 3600.  GNU OpenMP is not fork-safe: a process forked after its parent ran a parallel
# loop must not run one itself.  The sweeps', Table 2's and section 4's workers run one thread each
# (one process per core), so they never do (tests/test_compiled_kernel.py forks after a parallel run).
if "NUMBA_THREADING_LAYER" not in os.environ and "NUMBA_THREADING_LAYER_PRIORITY" not in os.environ:
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]
