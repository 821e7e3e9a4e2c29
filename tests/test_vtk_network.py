"""ParaView gets the bed and the force network, not only points: walls.vtu and contacts_final.vtu."""

from __future__ import annotations

import meshio
import numpy as np

from pydem_edu import Arc, Segment
from pydem_edu.io.vtk import write_vtk_contacts, write_vtk_walls
from pydem_edu.scenarios.column_collapse import column_collapse

from .helpers import BED


def test_the_contact_network_is_one_line_per_contact_with_its_forces(tmp_path):
    sim = column_collapse(6, 6)
    sim.run(steps=800)
    contacts = sim.contacts
    assert len(contacts) > 10 and np.any(contacts.is_wall) and np.any(~contacts.is_wall)
    write_vtk_contacts(tmp_path / "contacts.vtu", contacts, sim.disc_positions)
    mesh = meshio.read(tmp_path / "contacts.vtu")
    lines = mesh.cells_dict["line"]
    assert len(lines) == len(contacts)
    points = mesh.points[:, :2]
    np.testing.assert_array_equal(points[lines[:, 0]], sim.disc_positions[contacts.disc_a])
    pairs = ~contacts.is_wall
    np.testing.assert_array_equal(points[lines[pairs, 1]], sim.disc_positions[contacts.disc_b[pairs]])
    np.testing.assert_array_equal(points[lines[~pairs, 1]], contacts.point[~pairs])  # to the wall's contact point
    data = {name: values[0] for name, values in mesh.cell_data.items()}
    np.testing.assert_array_equal(data["normal_force"], contacts.normal_force)
    np.testing.assert_array_equal(data["force"], np.hypot(contacts.normal_force, contacts.shear_force))
    np.testing.assert_array_equal(data["wall_contact"], contacts.is_wall.astype(int))


def test_the_walls_are_polylines_one_cell_run_per_wall(tmp_path):
    walls = [Segment((0.0, 0.0), (4.0, 1.0), BED), Arc((1.0, 2.0), 2.5, 190.0, 350.0, BED)]
    write_vtk_walls(tmp_path / "walls.vtu", walls)
    mesh = meshio.read(tmp_path / "walls.vtu")
    lines, wall = mesh.cells_dict["line"], mesh.cell_data["wall"][0]
    assert list(np.bincount(wall)) == [len(w.sample()) - 1 for w in walls]  # a segment: 1 line; the arc: 63
    np.testing.assert_allclose(mesh.points[lines[wall == 1][:, 0], :2], walls[1].sample()[:-1])
    np.testing.assert_allclose(mesh.points[lines[wall == 0][0], :2], walls[0].sample())
