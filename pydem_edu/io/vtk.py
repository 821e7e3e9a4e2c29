"""VTK output for ParaView: one ``.vtu`` point cloud per frame (written by meshio) and a
``.vtu.series`` index (ParaView's JSON time-series format) giving each file its time.

Each point is a disc centre with point data ``radius`` [m], ``velocity`` [m/s] (3-vector, z = 0),
``speed`` [m/s] and ``particle`` (the particle a disc belongs to).  In ParaView: open
``frames.vtu.series``, apply *Glyph* (sphere, scale by ``radius``, factor 2) and colour by
``speed``.

Beside the series, two files of the run's end: ``walls.vtu``, the walls (the bed, a profile, the end
stop) as polylines with cell data ``wall`` (the wall's row); and ``contacts_final.vtu``, the contact
network of the last step, the *force chains*: one line per contact, from disc a's centre to disc b's
(or, for a wall contact, to the contact point), with cell data ``normal_force`` and
``shear_force`` [N per m of thickness], ``force`` (their norm) and ``wall_contact`` (1 for a disc
and a wall).  In ParaView: open both beside the series; colour the contacts by ``force``, and
*Tube* (radius by ``force``) draws the chains as thick as they carry.

Points and fields are stored in float64, as given: the section 3 and 4 runs pass frames they kept
in float32 (their ``_frame``), so their centres carry float32's rounding (a relative 2^-24) and
their velocities are each disc centre's v + omega x (centre - body centre) from the simulation's
body state (with Leapfrog, the velocities of the last half step: dt/2 before the positions' time).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from itertools import pairwise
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


def write_vtk_walls(path: str | Path, walls: Sequence) -> None:
    """The walls as VTK polylines (each :meth:`~pydem_edu.walls.Wall.sample` of its points), cell data ``wall``."""
    samples = [np.asarray(wall.sample(), dtype=float) for wall in walls]
    starts = np.cumsum([0, *(len(sample) for sample in samples)])
    lines = [np.column_stack([np.arange(a, b - 1), np.arange(a + 1, b)]) for a, b in pairwise(starts)]
    xy = np.vstack(samples) if samples else np.zeros((0, 2))
    mesh = meshio.Mesh(np.column_stack([xy, np.zeros(len(xy))]),
                       [("line", np.vstack(lines).astype(np.int64) if lines else np.zeros((0, 2), dtype=np.int64))],
                       cell_data={"wall": [np.repeat(np.arange(len(lines)), [len(line) for line in lines])]})
    with atomic_output(path) as temporary:
        meshio.write(str(temporary), mesh, file_format="vtu")


def write_vtk_contacts(path: str | Path, contacts, disc_centres: np.ndarray) -> None:
    """The contacts in force (a :class:`~pydem_edu.stages.contacts_in_force.ContactArrays`) as VTK lines:
    disc a's centre to disc b's, or to the contact point for a wall; cell data as in the module docstring."""
    centres = np.asarray(disc_centres, dtype=float)
    n = len(contacts)
    wall = np.asarray(contacts.wall) >= 0
    far = np.where(wall[:, None], np.asarray(contacts.point, dtype=float), centres[np.maximum(contacts.disc_b, 0)])
    xy = np.vstack([centres[contacts.disc_a], far]) if n else np.zeros((0, 2))
    normal = np.asarray(contacts.normal_force, dtype=float)
    shear = np.asarray(contacts.shear_force, dtype=float)
    mesh = meshio.Mesh(np.column_stack([xy, np.zeros(len(xy))]),
                       [("line", np.column_stack([np.arange(n), n + np.arange(n)]).astype(np.int64))],
                       cell_data={"normal_force": [normal], "shear_force": [shear], "force": [np.hypot(normal, shear)],
                                  "wall_contact": [wall.astype(np.int64)]})
    with atomic_output(path) as temporary:
        meshio.write(str(temporary), mesh, file_format="vtu")
