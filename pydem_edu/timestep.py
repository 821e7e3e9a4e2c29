r"""Time step: the stability limit, the automatic choice, the pre-flight check, and the checks of a run.

For a contact of stiffness K between bodies whose inverse effective masses are
:math:`w_i = 1/m_i + \rho_i^2 / I_i` (rho_i the body's reach: the largest distance from its
centre of mass to a disc edge, so w covers the rotation a tangential or off-centre force
excites; w = 3/m for a disc), the highest contact frequency is
:math:`\omega = \sqrt{f K (w_i + w_j)}`, f the normal law's stiffness factor (1/CR for
Walton-Braun's unloading branch).  The explicit schemes are stable for dt < 2/omega; the
automatic time step is ``safety`` times the smallest of these limits over the kinds of contact
present: particle-particle (bonds included), bounded by w_i + w_j <= 2 w_max, if there are two
bodies or more; particle-wall with w_max, if there are walls.  One disc on a wall
of the same material (K = k/2 in series, eq 1) has dt_crit = 2 / sqrt(K 3/m): the tangential
spring at the contact point moves the disc and turns it, so its effective mass is m/3.

A contact lasts about T = pi sqrt(m_eff / K_n).  The pre-flight check reports dt/T and the
self-weight overlap m g / (f_rest K_n) of the heaviest body on the softest contact, relative to
its radius, with f_rest the law's :meth:`~contact_laws.base.NormalLaw.rest_stiffness_fraction`
(CR for eqs 8-9: a grain resting on the secant sinks 1/CR times deeper).  A stiffness so low that
a body sinks into its support by a sizeable fraction of its radius (the printed Table 1 values:
tens of radii; docs/paper-notes.md, stiffness) makes the rigid-grain model meaningless;
:func:`minimum_stiffness` gives the smallest workable one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from contact_laws.base import series_stiffness
from pydem_edu.errors import InputError, PreflightError, SimulationError
from pydem_edu.state import BodyArrays


@dataclass
class TimeStepReport:
    """Result of :func:`analyse` (all in SI units)."""

    stability_limit: float  # s, 2/omega_max
    contact_period: float  # s, pi sqrt(m_eff/K) of the stiffest, lightest contact
    self_weight_overlap: float  # m
    self_weight_overlap_ratio: float  # overlap / radius of that body
    dt: float | None = None

    def lines(self) -> list[str]:
        out = [
            f"stability limit dt_crit = {self.stability_limit:.4g} s; "
            f"shortest contact period T = {self.contact_period:.4g} s",
            f"self-weight overlap = {self.self_weight_overlap:.4g} m = "
            f"{100 * self.self_weight_overlap_ratio:.3g} % of the radius",
        ]
        if self.dt is not None:
            out.append(
                f"dt = {self.dt:.4g} s = {self.dt / self.stability_limit:.3g} dt_crit = T / {self.contact_period / self.dt:.3g}"
            )
        return out

    def __str__(self) -> str:
        return "\n".join(self.lines())


def analyse(
    mass: np.ndarray,
    inertia: np.ndarray,
    reach: np.ndarray,
    fixed: np.ndarray,
    disc_body: np.ndarray,
    disc_radius: np.ndarray,
    disc_kn: np.ndarray,
    disc_ks: np.ndarray,
    wall_kn: np.ndarray,
    wall_ks: np.ndarray,
    particle_factor: float,
    wall_factor: float,
    gravity: float,
    has_bonds: bool,
    particle_rest_fraction: float = 1.0,
    wall_rest_fraction: float = 1.0,
) -> TimeStepReport:
    """Stability limit, contact period and self-weight overlap for a set-up.

    ``particle_rest_fraction``, ``wall_rest_fraction``: the models' smallest F_n / (K_n U_n) at rest
    (1 for a linear spring, CR for eqs 8-9).
    """
    mobile = ~fixed
    if not np.any(mobile):
        return TimeStepReport(np.inf, np.inf, 0.0, 0.0)
    inverse_mass = 1.0 / mass[mobile]
    w = inverse_mass + reach[mobile] ** 2 / inertia[mobile]
    w_max, m_min = float(w.max()), float(mass[mobile].min())
    k_particle = max(disc_kn.max(), disc_ks.max())
    k_pp = float(series_stiffness(k_particle, k_particle))
    # a particle contact joins two bodies, w_i + w_j <= 2 w_max
    pair_omega = np.sqrt(max(particle_factor, 1.0 if has_bonds else 0.0) * k_pp * 2.0 * w_max)
    pair_period = np.pi * np.sqrt(0.5 * m_min / float(series_stiffness(disc_kn.max(), disc_kn.max())))
    # counted where there are two bodies, or nothing else to touch (one body, no walls: dt on the
    # scale of a contact with its like)
    pairs_count = len(mass) > 1 or not wall_kn.size
    omegas, periods = ([pair_omega], [pair_period]) if pairs_count else ([], [])
    if wall_kn.size:
        k_wall = max(wall_kn.max(), wall_ks.max())
        k_pw = float(series_stiffness(k_particle, k_wall))
        omegas.append(np.sqrt(wall_factor * k_pw * w_max))
        periods.append(np.pi * np.sqrt(m_min / float(series_stiffness(disc_kn.max(), wall_kn.max()))))
    # heaviest body on the softest support it can have
    heaviest = int(np.argmax(np.where(mobile, mass, -np.inf)))
    radius = float(disc_radius[disc_body == heaviest].min())
    soft = [particle_rest_fraction * float(series_stiffness(disc_kn.min(), disc_kn.min()))]
    if wall_kn.size:
        soft.append(wall_rest_fraction * float(series_stiffness(disc_kn.min(), wall_kn.min())))
    overlap = float(mass[heaviest]) * abs(gravity) / min(soft)
    return TimeStepReport(
        stability_limit=2.0 / float(max(omegas)),
        contact_period=float(min(periods)),
        self_weight_overlap=overlap,
        self_weight_overlap_ratio=overlap / radius,
    )


def minimum_stiffness(mass: float, radius: float, gravity: float, max_overlap_ratio: float,
                      rest_fraction: float = 1.0) -> float:
    """Smallest k_n [N/m] of two equal materials in series (K = k_n / 2, eq 1) for which a body of
    ``mass`` [kg] resting on a contact sinks at most ``max_overlap_ratio`` x ``radius`` [m]:
    m g / (f_rest k_n / 2) <= ratio x r."""
    return 2.0 * mass * abs(gravity) / (rest_fraction * max_overlap_ratio * radius)


def check(report: TimeStepReport, dt: float, max_overlap_ratio: float) -> None:
    """Raise PreflightError if dt is above the stability limit or the self-weight overlap is too large."""
    if dt > report.stability_limit:
        raise PreflightError(
            f"dt = {dt:.4g} s is above the stability limit dt_crit = {report.stability_limit:.4g} s "
            f"(2/omega of the stiffest contact on the lightest body); use dt <= {report.stability_limit:.4g} s or dt=None"
        )
    if report.self_weight_overlap_ratio > max_overlap_ratio:
        raise PreflightError(
            "stiffness too low for rigid grains: a body would sink "
            f"{report.self_weight_overlap:.4g} m = {report.self_weight_overlap_ratio:.3g} radii into its support "
            "under its own weight "
            f"(allowed: {max_overlap_ratio:.3g} radii, max_self_weight_overlap).  Raise kn (docs/paper-notes.md, "
            "stiffness: the printed Table 1 particle stiffness 1.5e3 N/m is unusable; the default is 1.5e8 N/m)"
        )


def check_finite(bodies: BodyArrays, step: int, time: float) -> None:
    """Raise SimulationError, naming the first body, if a position or velocity is not finite."""
    b = bodies
    total = float(np.sum(b.position)) + float(np.sum(b.velocity)) + float(np.sum(b.angular_velocity))
    if math.isfinite(total):
        return
    bad = ~(np.all(np.isfinite(b.position), axis=1) & np.all(np.isfinite(b.velocity), axis=1)
            & np.isfinite(b.angular_velocity))
    body = int(np.flatnonzero(bad)[0])
    raise SimulationError(
        f"body {body} has a non-finite position or velocity (position={b.position[body]}, "
        f"velocity={b.velocity[body]}); {int(bad.sum())} bodies affected",
        step=step, time=time, body=body,
    )


def _overlap_ratios(stage, x: np.ndarray, y: np.ndarray, walls):
    """The overlapping candidates of a contact ``stage`` at disc centres ``x``, ``y`` [m]: their
    geometry and each overlap as a fraction of the smaller radius of the pair."""
    g = stage.geometry(x, y, walls)
    return g, g.overlap / stage.smaller_radius[g.rows]


def largest_overlap_fraction(stages, x: np.ndarray, y: np.ndarray, walls) -> float:
    """The largest overlap of the candidates of the contact ``stages`` at disc centres ``x``, ``y``
    [m], as a fraction of the smaller radius of the pair (0 with no contact)."""
    worst = 0.0
    for stage in stages:
        _, ratio = _overlap_ratios(stage, x, y, walls)
        if len(ratio):
            worst = max(worst, float(np.max(ratio)))
    return worst


def check_initial_overlaps(stages, x: np.ndarray, y: np.ndarray, walls, tolerance: float) -> None:
    """Raise InputError, naming the first pair, if bodies start overlapping by more than ``tolerance``
    of the smaller radius (``initial_overlap_tolerance``)."""
    for stage in stages:
        g, ratio = _overlap_ratios(stage, x, y, walls)
        if np.any(ratio > tolerance):
            k = int(np.argmax(ratio))
            row = g.rows[k]
            raise InputError(
                f"bodies start overlapping: body {int(stage.body_first[row])} and {stage.describe_other(row, k, g)} "
                f"overlap by {g.overlap[k]:.4g} m = {ratio[k]:.3g} of the smaller radius (allowed: "
                f"initial_overlap_tolerance = {tolerance:g}); {int(np.sum(ratio > tolerance))} such pair(s)"
            )
