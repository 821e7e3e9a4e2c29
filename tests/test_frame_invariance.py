"""A rotated and translated scene gives the rotated and translated result."""

import math

import numpy as np
import pytest

from pydem_edu import Arc, Segment, Simulation
from tests.helpers import BED, frictional_model, mixed_bodies


def _scene(turn: float, offset: np.ndarray) -> Simulation:
    c, s = math.cos(turn), math.sin(turn)
    rot = np.array([[c, -s], [s, c]])

    def move(p):
        return rot @ np.asarray(p, dtype=float) + offset

    bodies = mixed_bodies(np.random.default_rng(7), n_side=3, spacing=1.0, speed=3.0,
                          offset=move((0.0, 0.4)), turn=turn)
    walls = [Segment(move((-3.0, -0.4)), move((6.0, -0.4)), BED),
             Arc(move((1.3, 2.0)), 4.0, math.degrees(turn) + 200.0, math.degrees(turn) + 340.0, BED)]
    return Simulation(bodies, walls, frictional_model(0.4), gravity=rot @ np.array([0.0, -9.81]), dt=1e-4)


@pytest.mark.parametrize("turn, offset", [(0.7, (10.0, -3.0)), (math.pi / 2, (0.0, 0.0)), (-2.0, (-50.0, 20.0))])
def test_rotated_translated_scene(turn, offset):
    reference = _scene(0.0, np.zeros(2))
    moved = _scene(turn, np.asarray(offset))
    touching = 0
    for _ in range(60):
        reference.run(steps=100)
        moved.run(steps=100)
        touching += len(reference.contacts)
    assert touching > 30, "bodies must collide with each other and the walls"
    c, s = math.cos(turn), math.sin(turn)
    rot = np.array([[c, -s], [s, c]])
    assert np.allclose(moved.bodies.position, reference.bodies.position @ rot.T + offset, atol=1e-7)
    assert np.allclose(moved.bodies.velocity, reference.bodies.velocity @ rot.T, atol=1e-6)
    assert np.allclose(moved.bodies.angular_velocity, reference.bodies.angular_velocity, atol=1e-6)
    assert np.allclose(moved.bodies.angle - reference.bodies.angle, turn, atol=1e-7)
