"""Wall time of one 12-run sweep of quick runs: 1 local worker, 2 local workers, a local Dask cluster.

    python -m pydem_edu.benchmarks.sweep_scaling            # exp87 quick, delta x seed = 4 x 3 runs
    python -m pydem_edu.benchmarks.sweep_scaling --workers 2

Each configuration runs the same sweep file into a fresh directory (nothing reused); the figures
printed are the coordinator's wall time from start to the last run recorded, and the speed-up
against one worker.  The Dask cluster is ``distributed.LocalCluster`` on loopback with as many
single-threaded worker processes as ``--workers``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

SWEEP = """[sweep]
base = "exp87"
quick = true
[grid]
delta = [17.0, 19.0, 21.0, 23.0]
seed = [0, 1, 2]
"""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--workers", type=int, default=2, help="workers of the parallel runs (default 2)")
    args = parser.parse_args(argv)
    from distributed import LocalCluster

    from pydem_edu.sweeps import run_sweep

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "sweep.toml"
        path.write_text(SWEEP)
        times = {}
        for label, workers in (("local, 1 worker", 1), (f"local, {args.workers} workers", args.workers)):
            start = time.perf_counter()
            counts = run_sweep(path, out=Path(folder) / label.replace(" ", "_").replace(",", ""), workers=workers,
                               progress=False)
            times[label] = time.perf_counter() - start
            print(f"{label:28s} {times[label]:7.1f} s  {counts}", flush=True)
        with LocalCluster(n_workers=args.workers, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                          processes=True) as cluster:
            label = f"Dask LocalCluster, {args.workers} workers"
            start = time.perf_counter()
            counts = run_sweep(path, out=Path(folder) / "dask", scheduler=cluster.scheduler_address, progress=False)
            times[label] = time.perf_counter() - start
            print(f"{label:28s} {times[label]:7.1f} s  {counts}", flush=True)
    one = times["local, 1 worker"]
    for label, seconds in times.items():
        print(f"speed-up {label:28s} {one / seconds:5.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
