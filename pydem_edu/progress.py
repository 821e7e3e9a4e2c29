"""A one-line progress report for long runs (simulated time, wall time, ETA)."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from pydem_edu.simulation import Simulation


#: no ETA before this fraction of the steps and this many seconds (the first redraws' rate is noise:
#: one said "ETA 699841000.0 s")
ETA_AFTER_FRACTION, ETA_AFTER_S = 0.01, 2.0


class ProgressBar:
    """A one-line text progress bar on stderr: steps, simulated time, wall time and ETA.

    ``limit``: ``total_steps`` is only an upper bound (a run that stops itself, at rest, before its
    ``max_duration``): the line then says how far the run is towards that bound ("t = 12.3 s of at
    most 150 s") and its ETA is a bound ("at most"), not a promise.
    """

    def __init__(self, sim: Simulation, total_steps: int | None, limit: bool = False) -> None:
        self.sim, self.total, self.last_print, self.limit = sim, total_steps, -1.0, limit
        self.interactive = sys.stderr.isatty()

    def update(self, done: int, elapsed: float) -> None:
        # a terminal gets a bar redrawn twice a second; a log file a line every 15 s
        if elapsed - self.last_print < (0.5 if self.interactive else 15.0):
            return
        self.last_print = elapsed
        if self.total:
            fraction = done / self.total
            known = fraction >= ETA_AFTER_FRACTION and elapsed >= ETA_AFTER_S
            eta = elapsed * (1.0 - fraction) / max(fraction, 1e-12)
            if self.limit:  # the run ends at rest, or at the bound: a bound on the wait, no bar to fill
                end = self.sim.time + (self.total - done) * self.sim.dt
                text = (f"t = {self.sim.time:.4g} s of at most {end:.4g} s (it stops earlier once at rest)"
                        + (f"  at most {eta:.0f} s to go" if known else ""))
            else:
                bar = "#" * int(30 * fraction)
                text = (f"[{bar:<30s}] {100 * fraction:5.1f}%  t = {self.sim.time:.4g} s"
                        + (f"  ETA {eta:6.1f} s" if known else "  ETA ..."))
        else:
            text = f"step {self.sim.step_count}  t = {self.sim.time:.4g} s  elapsed {elapsed:6.1f} s"
        sys.stderr.write(("\r" + text) if self.interactive else (text + "\n"))
        sys.stderr.flush()

    def abort(self) -> None:
        """End the bar's line (a run stopped by an error), so that what follows starts a line of its own."""
        if self.interactive and self.last_print >= 0.0:
            sys.stderr.write("\n")
            sys.stderr.flush()

    def finish(self, steps: int, elapsed: float) -> None:
        rate = steps / elapsed if elapsed > 0 else float("inf")
        text = f"{steps} steps to t = {self.sim.time:.4g} s in {elapsed:.1f} s ({rate:.0f} steps/s)"
        sys.stderr.write(("\r" + text + " " * 20) if self.interactive else text)
        sys.stderr.write("\n")
