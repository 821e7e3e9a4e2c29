"""Fixed chunks: how the compiled loops cut their work so that the thread count changes no result.

A kernel's loops (:mod:`pydem_edu.compiled.step_template`) run over pieces of their range whose
bounds depend only on the range's length, never on the number of threads: a parallel kernel
(``Simulation(threads > 1)``) hands the pieces to Numba's threads, a serial one runs them one
after the other, and every sum is taken piece by piece and then over the pieces in order.  The
same additions in the same order: one thread or two give the same bits.

* :data:`CHUNKS` pieces for the loops over bodies and discs (positions, the leapfrog update);
* :data:`PAIR_PARTS` parts of the candidate pairs, each summing its forces onto a force array of
  its own (the parts' arrays are then added body by body), so no two threads add to one body.
"""

from __future__ import annotations

from numba import njit

#: pieces of each loop over bodies or discs
CHUNKS = 64
#: parts of the candidate pairs; each needs a force array (n_bodies x 3 floats), and the parts are
#: what a parallel kernel can spread over threads: two, the cores of the machine it was written on
#: (more parts would let more threads work, and cost every serial step one more array to add)
PAIR_PARTS = 2


@njit(cache=True, inline="always")
def chunk_range(chunk, chunks, n):
    """[start, stop) of piece ``chunk`` of ``chunks`` over n items (sizes differ by at most one)."""
    return (chunk * n) // chunks, ((chunk + 1) * n) // chunks


@njit(cache=True)
def ordered_sum(values):
    """The sum of ``values`` in index order (not NumPy's pairwise sum): a fixed order."""
    total = 0.0
    for v in values:
        total += v
    return total
