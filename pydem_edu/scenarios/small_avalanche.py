"""A small debris avalanche: a few hundred discs released on a slope -> arc -> flat profile.

The README's first command runs it.  It is the paper's set-up (Figure 2) shrunk about
twenty-fold: a 45 deg plane, a tangent arc, a horizontal run-out, particles of the paper's size
and density (R = 0.3 m, 30 % dispersity, rho = 3283 kg/m^3, k = 1.5e8 N/m), the hysteretic
restitution laws (CRd between particles, CRs with the bed) and Coulomb friction, no damping.
"""

from __future__ import annotations

import math

import numpy as np

from contact_laws import ContactModel, Coulomb, HystereticCR
from pydem_edu.bodies import Clump, Disc
from pydem_edu.errors import InputError
from pydem_edu.materials import Material
from pydem_edu.simulation import Simulation
from pydem_edu.walls import Segment, slope_arc_flat


def small_avalanche(
    n_rows: int = 6,
    n_columns: int = 20,
    slope_deg: float = 45.0,
    release_height: float = 12.0,
    arc_radius: float = 6.0,
    flat_length: float = 60.0,
    mean_radius: float = 0.3,
    dispersity: float = 0.3,
    particle_friction_deg: float = 25.0,
    bed_friction_deg: float = 25.0,
    CRd: float = 0.5,
    CRs: float = 0.3,
    particle_type: str = "B",
    seed: int = 1,
    particle_model: ContactModel | None = None,
    wall_model: ContactModel | None = None,
    **simulation_options: object,
) -> Simulation:
    """Particles in layers resting on the slope, the lowest at ``release_height`` [m] above the flat.

    ``n_rows`` layers parallel to the slope of ``n_columns`` particles each; sizes scaled by a
    factor uniform in [1 - dispersity/2, 1 + dispersity/2].  ``particle_type``: ``"A"`` discs of
    radius R = mean_radius, ``"B"`` clumps of two R discs 1.2 R apart, ``"C"`` rigid pairs of an R
    disc and a 0.75 R disc in contact (the paper's types).  ``particle_model`` and ``wall_model``
    replace the default ``HystereticCR(CRd) + Coulomb`` and ``HystereticCR(CRs) + Coulomb`` (to try
    another law).
    """
    if particle_type not in ("A", "B", "C"):
        raise InputError(f"particle_type = {particle_type!r}; allowed: 'A' (discs), 'B' (clumps), 'C' (pairs)")
    rng = np.random.default_rng(seed)
    alpha = math.radians(slope_deg)
    r_max = mean_radius * (1.0 + 0.5 * dispersity)
    length = 2.0 * r_max * {"A": 1.0, "B": 1.6, "C": 1.75}[particle_type]  # extent along the slope
    spacing = length * 1.01
    layer = 2.0 * r_max * 1.01
    rock = Material(density=3283.0, kn=1.5e8, ks=1.5e8, friction_deg=particle_friction_deg)
    bed = Material(kn=1.5e8, ks=1.5e8, friction_deg=bed_friction_deg)
    walls = slope_arc_flat(slope_deg, release_height + 2.0 * n_columns * spacing * math.sin(alpha),
                           arc_radius, flat_length, bed, back_length=5.0)
    # stops at both ends, higher than any bounce: a grain thrown over the top or off the far end
    # stays in the domain (behind a one-sided ledge there is only ground)
    back, far = walls[0].start, walls[-1].end  # the ledge's back end, the run-out's far end
    height = float(back[1]) + 20.0
    walls.append(Segment((float(back[0]), height), (float(back[0]), float(back[1])), bed, side="left"))
    walls.append(Segment((float(far[0]), height), (float(far[0]), 0.0), bed, side="right"))
    # the slope line through its top end, with unit vectors along it (down-slope) and normal to it
    top = walls[1].start  # (walls: ledge, slope, arc, flat, back stop, far stop)
    down = np.array([math.cos(alpha), -math.sin(alpha)])
    up_normal = np.array([math.sin(alpha), math.cos(alpha)])
    # distance down the slope from the top to where the slope is at release_height
    s0 = (top[1] - release_height) / math.sin(alpha) - n_columns * spacing
    bodies = []
    for row in range(n_rows):
        for col in range(n_columns):
            s = s0 + (col + 0.5 * (row % 2)) * spacing
            h = r_max * 1.01 + row * layer
            scale = 1.0 + dispersity * (rng.random() - 0.5)
            center = top + s * down + h * up_normal
            if particle_type == "A":
                bodies.append(Disc(mean_radius * scale, rock, position=center))
            elif particle_type == "C":
                r1, r2 = mean_radius * scale, 0.75 * mean_radius * scale
                bodies.append(Clump([(-0.5 * (r1 + r2), 0.0, r1), (0.5 * (r1 + r2), 0.0, r2)], rock,
                                    position=center, angle=-alpha))
            else:
                half = 0.6 * mean_radius * scale
                bodies.append(Clump([(-half, 0.0, mean_radius * scale), (half, 0.0, mean_radius * scale)], rock,
                                    position=center, angle=-alpha))
    return Simulation(
        bodies, walls,
        particle_model=particle_model or ContactModel(HystereticCR(CR=CRd), Coulomb()),
        wall_model=wall_model or ContactModel(HystereticCR(CR=CRs), Coulomb()),
        **simulation_options,
    )


def at_rest(sim: Simulation, speed: float = 0.05) -> bool:
    """True when no body moves faster than ``speed`` [m/s] (the stopping criterion of the demo)."""
    return bool(np.max(np.hypot(*sim.bodies.velocity.T)) < speed)


def follow_to_rest(sim: Simulation, max_time: float = 30.0, interval: float = 0.1, gap_diameters: float = 10.0,
                   speed: float = 0.1, frame_interval: float | None = None) -> dict[str, np.ndarray]:
    """Run ``sim`` until :func:`at_rest` (after 2 s) or ``max_time`` [s], recording every ``interval`` s.

    Returns arrays ``time`` [s], ``front`` (the last body before a gap wider than ``gap_diameters``
    mean disc diameters, the paper's gap rule scaled to a small avalanche) and ``centre`` (the
    mass-weighted mean x) [m], and ``friction`` (the ledger's frictional work so far) [J].  With
    ``frame_interval`` [s], also frames for an animation (at the sample nearest each frame time):
    ``frame_time`` (k,) [s], ``frame_centres`` (k, n_discs, 2) [m] and ``frame_speeds``
    (k, n_discs) [m/s, each disc's body's speed].
    """
    from pydem_edu.measure.deposit import gap_rule_extent

    diameter = 2.0 * float(np.mean(sim.discs.radius))
    series: dict[str, list] = {"time": [], "front": [], "centre": [], "friction": []}
    frames: dict[str, list] = {"frame_time": [], "frame_centres": [], "frame_speeds": []}
    every = max(1, round(interval / sim.dt))
    next_frame = sim.time

    def take_frame() -> None:
        frames["frame_time"].append(sim.time)
        frames["frame_centres"].append(sim.disc_positions.astype(np.float32))
        frames["frame_speeds"].append(np.hypot(*sim.bodies.velocity[sim.discs.body].T).astype(np.float32))

    if frame_interval is not None:
        take_frame()
        next_frame += frame_interval
    while sim.time < max_time:
        sim.run(steps=every)
        x = sim.bodies.position[:, 0]
        series["time"].append(sim.time)
        series["front"].append(gap_rule_extent(x, gap_diameters * diameter)[1])
        series["centre"].append(float(np.average(x, weights=sim.bodies.mass)))
        series["friction"].append(sim.energy.dissipated_friction)
        if frame_interval is not None and sim.time >= next_frame - 0.5 * every * sim.dt:
            take_frame()
            next_frame += frame_interval
        if sim.time > 2.0 and at_rest(sim, speed=speed):
            break
    if frame_interval is not None:
        series.update(frames)
    return {k: np.array(v) for k, v in series.items()}
