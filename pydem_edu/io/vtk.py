"""VTK output for ParaView: one ``.vtu`` point cloud per frame (written by meshio) and a
``.vtu.series`` index (ParaView's JSON time-series format) giving each file its time.

Each point is a disc centre with point data ``radius`` [m], ``velocity`` [m/s] (3-vector, z = 0),
``speed`` [m/s] and ``particle`` (the particle a disc belongs to).  In ParaView: open
``frames.vtu.series``, apply *Glyph* (sphere, scale by ``radius``, factor 2) and colour by
``speed``.

Points and fields are stored in float64, as given: the section 3 and 4 runs pass frames they kept
in float32 (their ``_frame``), so their centres carry float32's rounding (a relative 2^-24) and
their velocities are each disc centre's v + omega x (centre - body centre) from the simulation's
body state (with Leapfrog, the velocities of the last half step: dt/2 before the positions' time).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import meshio
import numpy as np

from pydem_edu.io.files import atomic_output


def write_vtk_frame(path: str | Path, centres: np.ndarray, radii: np.ndarray, velocities: np.ndarray,
                    particle: np.ndarray) -> None:
    """One frame: discs as VTK vertices with their radius, velocity, speed and particle index."""
    n = len(radii)
    points = np.column_stack([np.asarray(centres, dtype=float), np.zeros(n)])
    velocity = np.column_stack([np.asarray(velocities, dtype=float), np.zeros(n)])
    mesh = meshio.Mesh(points, [("vertex", np.arange(n).reshape(-1, 1))],
                       point_data={"radius": np.asarray(radii, dtype=float), "velocity": velocity,
                                   "speed": np.hypot(velocity[:, 0], velocity[:, 1]),
                                   "particle": np.asarray(particle, dtype=np.int64)})
    with atomic_output(path) as temporary:
        meshio.write(str(temporary), mesh, file_format="vtu")


def write_vtk_series(directory: str | Path, times: Sequence[float], centres: Sequence[np.ndarray],
                     radii: np.ndarray, velocities: Sequence[np.ndarray], particle: np.ndarray,
                     stem: str = "frame") -> Path:
    """All frames into ``directory`` and the index ``frames.vtu.series``; returns the index path.

    Frame files ``{stem}_NNNN.vtu`` left in ``directory`` by an earlier, longer run are removed, so
    that the folder holds this run's series only (ParaView would otherwise offer the stale files
    beside the index)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    entries = []
    for k, (t, c, v) in enumerate(zip(times, centres, velocities, strict=True)):
        name = f"{stem}_{k:04d}.vtu"
        write_vtk_frame(directory / name, c, radii, v, particle)
        entries.append({"name": name, "time": float(t)})
    written = {entry["name"] for entry in entries}
    for stale in directory.glob(f"{stem}_[0-9][0-9][0-9][0-9]*.vtu"):
        if stale.name not in written:
            stale.unlink()
    index = directory / "frames.vtu.series"
    with atomic_output(index) as temporary:
        temporary.write_text(json.dumps({"file-series-version": "1.0", "files": entries}, indent=1))
    return index
