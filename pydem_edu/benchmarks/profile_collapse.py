"""Where the time of a step goes: cProfile of the benchmark's column collapse, one kernel, one thread.

    python -m pydem_edu.benchmarks.profile_collapse compiled      # or numpy; N = 3600
    python -m pydem_edu.benchmarks.profile_collapse numpy --side 30 --warm 1000 --steps 2000

The collapse (:func:`pydem_edu.scenarios.column_collapse`, side^2 discs) runs ``warm`` steps
unprofiled (past the first impacts, so the contacts are those of the flow), then ``steps``
steps under :mod:`cProfile`; the report sorts by the time spent in each function itself
(``tottime``).  Under the profiler the NumPy kernel runs slower than without it (many short
calls); the compiled kernel hardly does (few long ones).  docs/performance.md quotes these
reports for the targets it misses.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import time


def profile_collapse(kernel: str = "compiled", side: int = 60, warm: int = 3000, steps: int = 3000,
                     rows: int = 25) -> str:
    """The cProfile report (a string) of ``steps`` steps of the collapse after ``warm`` unprofiled ones."""
    from pydem_edu.scenarios.column_collapse import column_collapse

    column_collapse(2, 2, kernel=kernel).run(steps=2)  # compile (or load Numba's cache) outside the profile
    sim = column_collapse(side, side, kernel=kernel)
    sim.run(steps=warm)
    profiler = cProfile.Profile()
    start = time.perf_counter()
    profiler.enable()
    sim.run(steps=steps)
    profiler.disable()
    wall = time.perf_counter() - start
    report = io.StringIO()
    pstats.Stats(profiler, stream=report).sort_stats("tottime").print_stats(rows)
    head = (f"kernel {sim.kernel}, N = {len(sim.bodies)}: steps {warm}-{warm + steps} in {wall:.2f} s under cProfile "
            f"({wall / steps * 1e3:.3f} ms a step), {len(sim.contacts)} contacts at the end, "
            f"{sim._neighbours.rebuilds} rebuilds since the start\n")
    return head + report.getvalue()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("kernel", choices=("compiled", "numpy"))
    parser.add_argument("--side", type=int, default=60, help="column side (N = side^2), default 60")
    parser.add_argument("--warm", type=int, default=3000, help="unprofiled steps first, default 3000")
    parser.add_argument("--steps", type=int, default=3000, help="profiled steps, default 3000")
    args = parser.parse_args(argv)
    for name, value in (("side", args.side), ("steps", args.steps)):
        if value < 1:
            parser.error(f"--{name} = {value} must be at least 1")
    if args.warm < 0:
        parser.error(f"--warm = {args.warm} must be at least 0")
    print(profile_collapse(args.kernel, args.side, args.warm, args.steps))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
