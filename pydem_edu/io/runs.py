"""Read back what ``run_avalanche`` wrote, for figures that compare several runs (tutorials 4-6).

A run directory holds ``metrics.json``, ``timeseries.csv``, ``profile.csv`` and
``final_state.npz`` (see ``pydem_edu.runs.avalanche``).  ``load_avalanche_run(directory)`` returns
them as one ``AvalancheRun``: plain dictionaries of NumPy arrays, SI units, the column names of
the files (``time_s``, ``X_front_m``, ``friction_power_W``, ...).
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pydem_edu.errors import InputFileError

RUN_FILES = ("metrics.json", "timeseries.csv", "profile.csv", "final_state.npz")


def read_csv(path: str | Path) -> dict[str, np.ndarray]:
    """A CSV with a header row (as ``write_csv`` writes it) as one float array per column; empty cells are NaN."""
    path = Path(path)
    with path.open(newline="") as handle:
        rows = list(csv.reader(handle))
    if not rows:
        raise InputFileError(f"{path}: empty file, expected a header row")
    header, body = rows[0], rows[1:]
    for number, row in enumerate(body, start=2):
        if len(row) != len(header):
            raise InputFileError(f"{path}, line {number}: {len(row)} cells, the header has {len(header)}")
    return {name: np.array([float(row[k]) if row[k] != "" else np.nan for row in body], dtype=float)
            for k, name in enumerate(header)}


@dataclass(frozen=True)
class AvalancheRun:
    """One finished section 3 run, as written to its directory.

    ``metrics``: metrics.json (``metrics["ours"]["L"]``, ``metrics["paper"]``, ...);
    ``series``: timeseries.csv, one array per column (``time_s`` [s], ``X_front_m`` [m],
    ``friction_power_W`` [W per m of thickness], energies [J per m], ...);
    ``profile``: profile.csv, the velocity profile in the 20 m window at t_s (``height_above_bed_m``,
    ``mean_downslope_velocity_mps``, ``particles``);
    ``final``: final_state.npz (``centres`` [m], ``radii`` [m], ``velocities`` [m/s], ``particle``).
    """

    name: str
    directory: Path
    metrics: dict
    series: dict[str, np.ndarray]
    profile: dict[str, np.ndarray]
    final: dict[str, np.ndarray]


def load_avalanche_run(directory: str | Path) -> AvalancheRun:
    """Load a ``run_avalanche`` output directory; the error names the missing file and how to make it."""
    directory = Path(directory)
    missing = [name for name in RUN_FILES if not (directory / name).exists()]
    if missing:
        raise FileNotFoundError(f"{directory} is not a finished avalanche run: {', '.join(missing)} missing "
                                f"(make it with `pydem-edu run MODEL --out {directory}`)")
    with np.load(directory / "final_state.npz") as final:
        state = {key: final[key] for key in final.files}
    return AvalancheRun(name=directory.name, directory=directory,
                        metrics=json.loads((directory / "metrics.json").read_text()),
                        series=read_csv(directory / "timeseries.csv"), profile=read_csv(directory / "profile.csv"),
                        final=state)
