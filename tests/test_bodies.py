"""Bodies: mass properties of clumps, a clump's impact as a rigid body, cluster bonds and their breaking."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from contact_laws import Bond, ContactModel, Frictionless, LinearElastic
from pydem_edu import Clump, Cluster, Disc, Material, Segment, Simulation
from pydem_edu.bodies.mass_properties import sum_of_discs, union_of_discs
from tests.helpers import ROCK, pulled_pair


def lens_area(r: float, d: float) -> float:
    """Area of the intersection of two discs of radius r whose centres are d apart."""
    return 2 * r * r * math.acos(d / (2 * r)) - 0.5 * d * math.sqrt(4 * r * r - d * d)


def test_union_area_and_inertia_of_b_type_clump():
    r, d = 0.3, 0.36
    props = union_of_discs(np.array([[-d / 2, 0.0], [d / 2, 0.0]]), np.array([r, r]))
    assert props.area == pytest.approx(2 * math.pi * r * r - lens_area(r, d), rel=1e-12)
    assert np.allclose(props.centroid, 0.0, atol=1e-12)
    # polar moment by brute-force quadrature on a fine grid
    h = 1e-3
    x, y = np.meshgrid(np.arange(-0.5, 0.5, h) + h / 2, np.arange(-0.31, 0.31, h) + h / 2)
    inside = (np.hypot(x + d / 2, y) < r) | (np.hypot(x - d / 2, y) < r)
    assert props.polar_moment == pytest.approx(np.sum((x * x + y * y)[inside]) * h * h, rel=1e-3)


def test_sum_convention_counts_overlap_twice():
    r, d = 0.3, 0.36
    union = union_of_discs(np.array([[-d / 2, 0.0], [d / 2, 0.0]]), np.array([r, r]))
    total = sum_of_discs(np.array([[-d / 2, 0.0], [d / 2, 0.0]]), np.array([r, r]))
    assert total.area - union.area == pytest.approx(lens_area(r, d), rel=1e-12)
    assert total.polar_moment == pytest.approx(2 * (0.5 * math.pi * r**4 + math.pi * r * r * (d / 2) ** 2))


def test_clump_mass_and_centre_of_mass_offset():
    discs = [(0.0, 0.0, 0.3), (0.5, 0.0, 0.2)]  # not touching: union = sum
    clump = Clump(discs, ROCK, position=(1.0, 2.0), angle=math.pi / 2)
    sim = Simulation([clump], gravity=(0.0, 0.0))
    m1, m2 = 3283.0 * math.pi * 0.09, 3283.0 * math.pi * 0.04
    assert sim.bodies.mass[0] == pytest.approx(m1 + m2)
    # rotated by 90 deg: the second disc is above the first
    assert sim.bodies.position[0] == pytest.approx([1.0, 2.0 + 0.5 * m2 / (m1 + m2)])


THREE_DISCS = [(-0.3, 0.0, 0.3), (0.2, 0.05, 0.25), (0.45, -0.1, 0.2)]  # overlapping, no symmetry


def test_clump_mass_properties_match_a_monte_carlo_estimate():
    """The Clump body's mass, centre of mass and moment of inertia (``mass_properties="union"``)
    against a Monte Carlo estimate over the union of its discs, turned and moved with the body."""
    angle, position = 0.7, np.array([1.0, -2.0])
    clump = Clump(THREE_DISCS, ROCK, position=position, angle=angle)
    sim = Simulation([clump], gravity=(0.0, 0.0))
    rng = np.random.default_rng(2009)
    n = 400_000
    centres, radii = sim.disc_positions, sim.discs.radius
    low, high = (centres - radii[:, None]).min(axis=0), (centres + radii[:, None]).max(axis=0)
    points = rng.uniform(low, high, size=(n, 2))
    inside = np.zeros(n, dtype=bool)
    for centre, radius in zip(centres, radii, strict=True):
        inside |= np.hypot(*(points - centre).T) < radius
    box_area = float(np.prod(high - low))
    fraction = inside.mean()
    area = box_area * fraction
    area_error = box_area * np.sqrt(fraction * (1 - fraction) / n)  # one standard error
    assert sim.bodies.mass[0] == pytest.approx(ROCK.density * area, abs=4 * ROCK.density * area_error)
    hits = points[inside]
    centre_error = hits.std(axis=0) / np.sqrt(len(hits))
    assert np.all(np.abs(sim.bodies.position[0] - hits.mean(axis=0)) < 4 * centre_error)
    squared = np.sum((hits - hits.mean(axis=0)) ** 2, axis=1)
    polar = area * squared.mean()  # the polar moment of area about the centre of mass
    polar_error = polar * np.hypot(squared.std() / squared.mean() / np.sqrt(len(hits)), area_error / area)
    assert sim.bodies.inertia[0] == pytest.approx(ROCK.density * polar, abs=4 * ROCK.density * polar_error)
    # the test can tell the conventions apart: PFC's "sum" is off by 6 to 8 %
    summed = Simulation([Clump(THREE_DISCS, ROCK, position=position, angle=angle, mass_properties="sum")],
                        gravity=(0.0, 0.0))
    assert abs(summed.bodies.inertia[0] - ROCK.density * polar) > 10 * ROCK.density * polar_error


def test_a_clump_bounces_off_a_frictionless_floor_as_a_rigid_body():
    """An elastic frictionless impact of a tilted, spinning clump against rigid-body theory.

    The floor pushes along +y at the contact point, an arm r_x from the centre of mass, with the
    impulse J = -2 v_n / (1/m + r_x^2 / I), v_n = v_y + omega r_x, so v_y gains J/m, omega gains
    r_x J / I and v_x is unchanged.  The theory holds r_x fixed, but the clump turns during the
    contact: the velocities after it must lie between the theory's values for the
    smallest and the largest arm seen during the contact (a bracket 0.9 % of v_y wide).
    """
    stiffness = 6e9  # stiff, so that the arm changes little during the contact
    material = Material(density=3283.0, kn=stiffness, ks=stiffness)
    clump = Clump(THREE_DISCS, material, position=(0.0, 1.0), angle=0.5, velocity=(1.0, -3.0), angular_velocity=0.5)
    floor = Segment((-10.0, 0.0), (10.0, 0.0), Material(kn=stiffness, ks=stiffness))
    # dt_safety 0.05 (about 55 steps per contact): at the default 0.1 the scheme's own error, 2e-4
    # of v_y, reaches the edge of the bracket
    sim = Simulation([clump], [floor], ContactModel(LinearElastic(), Frictionless()), gravity=(0.0, 0.0),
                     dt_safety=0.05)
    mass, inertia = float(sim.bodies.mass[0]), float(sim.bodies.inertia[0])
    while np.min(sim.disc_positions[:, 1] - sim.discs.radius) > 4.0 * sim.dt:  # step to just before touching
        sim.step()
    lowest = int(np.argmin(sim.disc_positions[:, 1] - sim.discs.radius))
    velocity, omega = sim.bodies.velocity[0].copy(), float(sim.bodies.angular_velocity[0])
    arms = []  # r_x of the contact point (below the lowest disc's centre) at each step of the contact
    while sim.bodies.velocity[0, 1] < 0.0 or sim.disc_positions[lowest, 1] < sim.discs.radius[lowest]:
        sim.step()
        arms.append(sim.disc_positions[lowest, 0] - sim.bodies.position[0, 0])
        assert len(arms) < 1000, "the contact should last about 55 steps"

    def after(arm_x: float) -> np.ndarray:
        impulse = -2.0 * (velocity[1] + omega * arm_x) / (1.0 / mass + arm_x * arm_x / inertia)
        return np.array([velocity[1] + impulse / mass, omega + arm_x * impulse / inertia])

    low, high = np.sort([after(min(arms)), after(max(arms))], axis=0)
    measured = np.array([sim.bodies.velocity[0, 1], sim.bodies.angular_velocity[0]])
    assert np.all((low <= measured) & (measured <= high)), (low, measured, high)
    assert np.all(high - low < 0.02 * np.abs(measured))  # the bracket is narrow enough to mean something
    assert sim.bodies.velocity[0, 0] == pytest.approx(velocity[0], abs=1e-12)
    assert sim.bodies.angular_velocity[0] < -7.0  # the impact did set it spinning the other way


def test_cluster_bond_breaks_when_tension_passes_rt():
    rt = 2.0e4
    sim = pulled_pair(0.5, Bond(Rt=rt))
    m = sim.bodies.mass
    peak_tension = 0.5 * (1 + m[0] / m[1]) * math.sqrt(m[0] * m[1] / (m[0] + m[1]) * sim.bonds.kn[0])
    assert peak_tension > rt  # an unbreakable bond would feel more than Rt
    tensions = []
    while len(sim.bonds):
        stretch = float(sim.discs.radius.sum() - np.hypot(*(sim.disc_positions[0] - sim.disc_positions[1])))
        tensions.append(-sim.bonds.kn[0] * stretch)  # the tension this step's force evaluation sees
        sim.step()
        assert sim.time < 1.0
    assert sim.broken_bonds == 1
    # intact at every step whose tension was at most Rt, broken at the first one above it
    assert max(tensions[:-1]) <= rt < tensions[-1]
    sim.run(duration=0.2)
    assert np.hypot(*(sim.disc_positions[0] - sim.disc_positions[1])) > 0.525 + 0.05, "the halves fly apart"


def test_cluster_bond_below_rt_holds():
    sim = pulled_pair(0.02, Bond(Rt=2.0e4))  # peak tension about 9e3 N
    sim.run(duration=0.3)
    assert sim.broken_bonds == 0 and len(sim.bonds) == 1
    assert np.hypot(*(sim.disc_positions[0] - sim.disc_positions[1])) == pytest.approx(0.525, abs=2e-3)


def test_cluster_resists_rolling_of_its_discs_round_each_other():
    """The bending spring keeps the pair's shape when one disc is spun against the other.

    Spun at Delta omega = 5 rad/s relative to its partner, the pair's relative angle oscillates
    with an amplitude of at most Delta omega sqrt(I_eff / k_r) (the bending spring k_r alone,
    I_eff = I_a I_b / (I_a + I_b); the shear spring only stiffens it): 0.0141 rad here, 0.0122
    measured.  Without the bending spring the discs would roll round each other.
    """
    cluster = Cluster([(-0.3, 0.0, 0.3), (0.225, 0.0, 0.225)], ROCK)
    sim = Simulation([cluster], gravity=(0.0, 0.0))
    sim.bodies.angular_velocity[1] = 5.0
    bond = sim.bonds
    bending_stiffness = float(bond.kn[0] * bond.radius[0] ** 2 / 3.0)
    inertia_a, inertia_b = sim.bodies.inertia
    amplitude = 5.0 * math.sqrt(inertia_a * inertia_b / (inertia_a + inertia_b) / bending_stiffness)
    relative, line = [], []
    while sim.time < 0.5:
        sim.step()
        p = sim.disc_positions
        angles = sim.bodies.angle
        relative.append(abs(angles[0] - angles[1]))
        line.append(abs(math.atan2(*(p[1] - p[0])[::-1]) - angles[0]))
    assert angles[0] > 0.1, "the pair turns as one"
    assert max(relative) < amplitude, "both discs turn together"
    assert max(line) < amplitude, "the line of centres turns with the discs"


def test_disc_mass_and_inertia():
    sim = Simulation([Disc(0.3, ROCK)], gravity=(0.0, 0.0))
    m = 3283.0 * math.pi * 0.09
    assert sim.bodies.mass[0] == pytest.approx(m)
    assert sim.bodies.inertia[0] == pytest.approx(0.5 * m * 0.09)


# ---------------------------------------------------------------------- frame invariance of mass properties
coordinate = st.floats(-5.0, 5.0, allow_nan=False)


@st.composite
def asymmetric_clumps(draw) -> tuple[np.ndarray, np.ndarray]:
    """Two to four discs of radii 0.1-0.5 m, each overlapping the one before it (centres 0.3-0.9 of
    their radii's sum apart, in any direction), the first anywhere within 5 m of the origin: clumps
    whose centroid is far from their frame origin and from any symmetry line."""
    count = draw(st.integers(2, 4))
    radii = [draw(st.floats(0.1, 0.5))]
    centres = [(draw(coordinate), draw(coordinate))]
    for _ in range(count - 1):
        radius = draw(st.floats(0.1, 0.5))
        distance = draw(st.floats(0.3, 0.9)) * (radius + radii[-1])
        direction = draw(st.floats(0.0, 2.0 * math.pi))
        x, y = centres[-1]
        centres.append((x + distance * math.cos(direction), y + distance * math.sin(direction)))
        radii.append(radius)
    return np.array(centres), np.array(radii)


def _turn(points: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return points @ np.array([[c, -s], [s, c]]).T


@given(clump=asymmetric_clumps(), shift=st.tuples(coordinate, coordinate), angle=st.floats(0.0, 2.0 * math.pi))
@settings(max_examples=200, deadline=None)
def test_union_mass_properties_move_with_the_discs(clump, shift, angle):
    """Moving every disc by ``shift`` moves the centroid by ``shift``; turning them about the origin
    turns it; the area and the polar moment about the centroid change with neither (the polar
    moment is measured about the centroid: without the parallel-axis shift -A |c|^2 it is measured
    about the frame origin, and a clump's moment of inertia would depend on where its frame is)."""
    centres, radii = clump
    here = union_of_discs(centres, radii)
    for moved, expected_centroid in ((centres + shift, here.centroid + shift),
                                     (_turn(centres, angle), _turn(here.centroid, angle))):
        there = union_of_discs(moved, radii)
        assert there.area == pytest.approx(here.area, rel=1e-12)
        np.testing.assert_allclose(there.centroid, expected_centroid, rtol=0, atol=1e-12)
        assert there.polar_moment == pytest.approx(here.polar_moment, rel=1e-9)


@given(clump=asymmetric_clumps(), origin=st.tuples(coordinate, coordinate), angle=st.floats(0.0, 2.0 * math.pi))
@settings(max_examples=50, deadline=None)
@pytest.mark.parametrize("convention", ["union", "sum"])
def test_a_clumps_frame_origin_does_not_change_the_body(convention, clump, origin, angle):
    """The same discs given relative to another frame origin, the clump placed so that they land on
    the same places: the same mass, centre of mass and moment of inertia [kg m^2]."""
    centres, radii = clump
    discs = np.column_stack([centres, radii])
    reference = Clump(discs, ROCK, position=(0.0, 0.0), angle=angle, mass_properties=convention).rigid_parts()[0]
    moved_discs = np.column_stack([centres - origin, radii])
    placed = Clump(moved_discs, ROCK, position=_turn(np.asarray(origin), angle), angle=angle,
                   mass_properties=convention).rigid_parts()[0]
    assert placed.mass == pytest.approx(reference.mass, rel=1e-12)
    np.testing.assert_allclose(placed.position, reference.position, rtol=0, atol=1e-11)
    assert placed.inertia == pytest.approx(reference.inertia, rel=1e-9)
