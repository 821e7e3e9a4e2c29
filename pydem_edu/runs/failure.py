"""What a run keeps when a :class:`~pydem_edu.errors.SimulationError` stops it (section 3 and 4 runners alike).

``keep_partial_record`` writes into the run's directory ``timeseries.csv`` (the samples up to the
failure), ``vtk/`` (the frames so far, when the run writes VTK) and ``failure.json`` (the error,
its step and simulated time, the body, the phase, the scenario), and adds a note to the error
naming the directory and the files (the command line prints it on the error's line).  It writes
no ``metrics.json``, and removes an earlier run's: that file marks a finished run (sweeps and
``table2 --reuse`` take it as one).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from pydem_edu.errors import SimulationError
from pydem_edu.io.files import write_csv, write_json

FAILURE_FILE = "failure.json"


def keep_partial_record(out: Path, error: SimulationError, scenario: Mapping[str, object], *, phase: str,
                        series: Mapping[str, Sequence[float]] | None = None, frames: Mapping[str, list] | None = None,
                        release_time: float | None = None, radius: np.ndarray | None = None,
                        particle: np.ndarray | None = None, vtk: bool = False) -> list[str]:
    """Write the partial record of a failed run into ``out``; returns the names written (also noted on ``error``)."""
    out = Path(out)
    (out / "metrics.json").unlink(missing_ok=True)  # an earlier run's, in a directory reused with --overwrite
    written = []
    if series and series.get("time_s"):
        write_csv(out / "timeseries.csv", series)
        written.append("timeseries.csv")
    if vtk and frames and frames["time"]:
        from pydem_edu.io.vtk import write_vtk_series

        write_vtk_series(out / "vtk", frames["time"], frames["centres"], radius, frames["velocities"], particle)
        written.append("vtk/")
    write_json(out / FAILURE_FILE, {
        "error": str(error), "message": error.message, "step": error.step, "time_s": error.time, "body": error.body,
        "phase": phase, "time_after_release_s": None if release_time is None else error.time - release_time,
        "samples": len(series["time_s"]) if series and series.get("time_s") else 0, "scenario": dict(scenario),
    })
    written.append(FAILURE_FILE)
    error.add_note(f"the run's records up to the failure are in {out}/: {', '.join(written)}")
    return written
