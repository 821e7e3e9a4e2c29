"""What one launch of a parallel loop costs, for each of Numba's threading layers on this machine.

A parallel kernel (``Simulation(threads > 1)``, :mod:`pydem_edu.compiled.step_template`) launches
five parallel loops every step; at N = 3600 a step takes about 180 us on two threads, so the
launch cost decides whether the second core pays.  For each layer this script starts a
fresh interpreter (a process picks its layer once), compiles a function that runs ``steps``
parallel loops of ``n`` trivial iterations, and prints the median over ``repeats`` of the time per
launch [us] on one thread and on two, and a serial loop of the same work for comparison.

    python -m pydem_edu.benchmarks.threading_layers            # omp and workqueue, n = 2, 3600, 20000
    python -m pydem_edu.benchmarks.threading_layers --layers omp --sizes 3600

Run it with nothing else heavy on the machine.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

_SCRIPT = """
import json, statistics, sys, time
import numba
import numpy as np
from numba import njit, prange

@njit(parallel=True)
def launches(steps, a):
    for _ in range(steps):
        for i in prange(a.shape[0]):
            a[i] += 1.0

@njit
def serial(steps, a):
    for _ in range(steps):
        for i in range(a.shape[0]):
            a[i] += 1.0

steps, repeats = int(sys.argv[1]), int(sys.argv[2])
rows = []
for n in map(int, sys.argv[3].split(",")):
    a = np.zeros(n)
    launches(2, a)
    serial(2, a)
    row = {"n": n}
    for threads in (1, 2):
        if threads > numba.config.NUMBA_NUM_THREADS:
            continue
        numba.set_num_threads(threads)
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            launches(steps, a)
            times.append((time.perf_counter() - start) / steps * 1e6)
        row[f"threads_{threads}_us"] = statistics.median(times)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        serial(steps, a)
        times.append((time.perf_counter() - start) / steps * 1e6)
    row["serial_us"] = statistics.median(times)
    row["layer"] = numba.threading_layer()
    rows.append(row)
print(json.dumps(rows))
"""


def measure(layer: str, sizes: str, steps: int, repeats: int) -> list[dict]:
    """Per-launch times [us] of ``layer`` (a fresh interpreter), one dict per loop size."""
    env = {**os.environ, "NUMBA_THREADING_LAYER": layer}
    env.pop("NUMBA_THREADING_LAYER_PRIORITY", None)
    out = subprocess.run([sys.executable, "-c", _SCRIPT, str(steps), str(repeats), sizes], env=env,
                         capture_output=True, text=True)
    if out.returncode != 0:
        return [{"layer": layer, "error": out.stderr.strip().splitlines()[-1] if out.stderr.strip() else "failed"}]
    return json.loads(out.stdout)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--layers", default="omp,workqueue", help="comma-separated layers (omp, tbb, workqueue)")
    parser.add_argument("--sizes", default="2,3600,20000", help="iterations of each parallel loop")
    parser.add_argument("--steps", type=int, default=20000, help="launches per measurement")
    parser.add_argument("--repeats", type=int, default=5, help="measurements (the median is printed)")
    args = parser.parse_args(argv)
    print(f"{'layer':>10} {'n':>7} {'1 thread [us]':>14} {'2 threads [us]':>15} {'serial loop [us]':>17}")
    for layer in args.layers.split(","):
        for row in measure(layer, args.sizes, args.steps, args.repeats):
            if "error" in row:
                print(f"{layer:>10}  not available: {row['error']}")
                continue
            print(f"{row['layer']:>10} {row['n']:>7} {row.get('threads_1_us', float('nan')):>14.2f} "
                  f"{row.get('threads_2_us', float('nan')):>15.2f} {row['serial_us']:>17.3f}")


if __name__ == "__main__":
    main()
