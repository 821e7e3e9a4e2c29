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

Stable is not accurate.  A contact loaded and unloaded along the law's stiffest branch f K_n lasts
T = pi sqrt(m_eff / (f K_n)) (the contact period; :func:`contact_duration` gives the law's actual
duration, whose loading and unloading halves differ), and T / dt, the steps per contact, decides how
well one impact is integrated: (V_f/V_i)^2 of the rate-independent laws is within 0.3 % of the law's
value at the automatic 27 steps, 2.4 % at 10, 18 % at 6, and off by up to 82 % at 5 (measured over
the positions of the touch inside a step: ``python -m pydem_edu.benchmarks.impact_accuracy``,
docs/concepts.md, time step).  :func:`check_accuracy` refuses fewer than ``MIN_STEPS_PER_CONTACT``
and warns below ``ACCURATE_STEPS_PER_CONTACT``.  For a disc, T / dt = pi sqrt(3) / (2 dt_safety):
dt_safety above 0.45 is refused, above 0.27 warned.  T / dt_crit does not depend on the size of the
grains, so a scenario refuses such a dt_safety before it packs anything (:func:`require_dt_safety`).

The pre-flight check also reports the
self-weight overlap m g / (f_rest K_n) of the heaviest body on the softest contact, relative to
its radius, with f_rest the law's :meth:`~contact_laws.base.NormalLaw.rest_stiffness_fraction`
(CR for eqs 8-9: a grain resting on the secant sinks 1/CR times deeper).  A stiffness so low that
a body sinks into its support by a sizeable fraction of its radius (the printed Table 1 values:
tens of radii; docs/paper-notes.md, stiffness) makes the rigid-grain model meaningless;
:func:`minimum_stiffness` gives the smallest workable one.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from contact_laws.base import series_stiffness
from pydem_edu.errors import AccuracyWarning, InputError, PreflightError, SimulationError
from pydem_edu.state import BodyArrays

#: fewer steps per contact period than this are refused (``Simulation(min_steps_per_contact=...)``):
#: one impact's (V_f/V_i)^2 is then off by up to 18 % at 6 steps, 82 % at 5, and the integration
#: creates up to 10 % of the impact's energy (docs/concepts.md, time step)
MIN_STEPS_PER_CONTACT = 6.0
#: fewer than this are warned (AccuracyWarning): one impact within 2.4 % at 10 steps, 1.2 % at 14
ACCURATE_STEPS_PER_CONTACT = 10.0


@dataclass
class TimeStepReport:
    """Result of :func:`analyse` (all in SI units)."""

    stability_limit: float  # s, 2/omega_max
    contact_period: float  # s, pi sqrt(m_eff/(f K_n)) of the stiffest, lightest contact (f: the law's stiffest branch)
    self_weight_overlap: float  # m
    self_weight_overlap_ratio: float  # overlap / radius of that body
    dt: float | None = None
    contact_duration: float = math.inf  # s, the law's duration of that contact (:func:`contact_duration`)

    @property
    def steps_per_contact(self) -> float:
        """contact_period / dt: the time steps in one impact along the stiffest branch (inf before dt is set)."""
        return math.inf if self.dt is None else self.contact_period / self.dt

    @property
    def steps_at_stability_limit(self) -> float:
        """contact_period / stability_limit: the steps per contact at dt = dt_crit; ``dt_safety`` f gives
        this / f.  Both times scale as sqrt(m/K) (the bodies' inverse effective mass w grows as 1/m for
        one shape at any size), so the ratio depends on the shapes of the bodies, the ratios of their
        stiffnesses and the laws, not on the bodies' size or density: pi sqrt(3) / 2 = 2.72 for discs.
        nan where there is nothing to count (no mobile body, or a stiffness too large for a float)."""
        if not self.stability_limit > 0.0 or not math.isfinite(self.stability_limit):
            return math.nan
        return self.contact_period / self.stability_limit

    def lines(self) -> list[str]:
        out = [
            f"stability limit dt_crit = {self.stability_limit:.4g} s; "
            f"shortest contact period T = {self.contact_period:.4g} s (that contact lasts {self.contact_duration:.4g} s)",
            f"self-weight overlap = {self.self_weight_overlap:.4g} m = "
            f"{100 * self.self_weight_overlap_ratio:.3g} % of the radius",
        ]
        if self.dt is not None:
            out.append(
                f"dt = {self.dt:.4g} s = {self.dt / self.stability_limit:.3g} dt_crit = T / {self.steps_per_contact:.3g}: "
                f"{self.steps_per_contact:.3g} steps per contact"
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
    """Stability limit, contact period and duration, and self-weight overlap for a set-up.

    ``particle_factor``, ``wall_factor``: the normal laws' stiffest branch / K_n (1/CR for
    Walton-Braun); ``particle_rest_fraction``, ``wall_rest_fraction``: the models' smallest
    F_n / (K_n U_n) at rest (1 for a linear spring, CR for eqs 8-9).  The contact period is that of
    the lightest body on the stiffest contact of each kind present, pi sqrt(m_eff / (f K_n)), with
    m_eff = m_min / 2 between two bodies and m_min on a wall (the normal force of a disc passes
    through its centre: no rotation; an off-centre contact of a clump is somewhat shorter).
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
    # each kind of contact: (m_eff, K_n, stiffest branch f, rest fraction)
    pair = (0.5 * m_min, float(series_stiffness(disc_kn.max(), disc_kn.max())), particle_factor, particle_rest_fraction)
    # counted where there are two bodies, or nothing else to touch (one body, no walls: dt on the
    # scale of a contact with its like)
    pairs_count = len(mass) > 1 or not wall_kn.size
    omegas, kinds = ([pair_omega], [pair]) if pairs_count else ([], [])
    if wall_kn.size:
        k_wall = max(wall_kn.max(), wall_ks.max())
        k_pw = float(series_stiffness(k_particle, k_wall))
        omegas.append(np.sqrt(wall_factor * k_pw * w_max))
        kinds.append((m_min, float(series_stiffness(disc_kn.max(), wall_kn.max())), wall_factor, wall_rest_fraction))
    for _, k_n, _, _ in kinds:  # a stiffness too small for a float's square underflows to 0 in series
        if k_n <= 0.0:
            raise PreflightError(
                f"the contact stiffness in series K_n = {k_n!r} N/m (from k_n = {float(disc_kn.max()):.4g} N/m of "
                f"the particles{' and ' + format(float(wall_kn.max()), '.4g') + ' N/m of the walls' if wall_kn.size else ''}) "
                "is not positive: a k_n this small underflows a float's arithmetic (k_i k_j / (k_i + k_j)); give a "
                "stiffness of at least 1e-100 N/m")
    # the loading branch K_n is there in every law: the stiffest branch is at least K_n
    periods = [math.pi * math.sqrt(m_eff / (max(f, 1.0) * k)) for m_eff, k, f, _ in kinds]
    shortest = int(np.argmin(periods))
    m_eff, k, f, rest = kinds[shortest]
    # heaviest body on the softest support it can have
    heaviest = int(np.argmax(np.where(mobile, mass, -np.inf)))
    radius = float(disc_radius[disc_body == heaviest].min())
    soft = [particle_rest_fraction * float(series_stiffness(disc_kn.min(), disc_kn.min()))]
    if wall_kn.size:
        soft.append(wall_rest_fraction * float(series_stiffness(disc_kn.min(), wall_kn.min())))
    overlap = float(mass[heaviest]) * abs(gravity) / min(soft)
    return TimeStepReport(
        stability_limit=2.0 / float(max(omegas)),
        contact_period=periods[shortest],
        self_weight_overlap=overlap,
        self_weight_overlap_ratio=overlap / radius,
        contact_duration=contact_duration(m_eff, k, f, rest),
    )


def contact_duration(effective_mass: float, stiffness: float, stiffness_factor: float = 1.0,
                     rest_fraction: float = 1.0) -> float:
    r"""Duration [s] of one isolated impact of a body of ``effective_mass`` [kg] on a contact of
    stiffness K_n = ``stiffness`` [N/m]: a quarter period of the loading spring plus a quarter
    period of the unloading one (each half starts or ends at rest in the overlap),

    .. math:: t_c = \frac{\pi}{2}\sqrt{\frac{m_{eff}}{K_n}} + \frac{\pi}{2}\sqrt{\frac{m_{eff}}{f_u K_n}},
              \qquad f_u = f_{max} f_{rest}

    pi sqrt(m_eff/K_n) for a linear spring.  The built-in laws load along K_n and unload along their
    stiffest or their softest branch, so the unloading stiffness is f_u K_n with f_u the product of
    the law's ``stiffness_factor`` f_max and ``rest_fraction`` f_rest (one of the two is 1):

    * Walton-Braun unloads along K_n/CR (f_max = 1/CR): its unloading half is sqrt(CR) times the
      loading half, shorter (0.45 x at CR = 0.2), and its force ends at U_n = (1 - CR) U_max: the
      bodies leave the rest of the overlap in free flight, (1 - CR) / (sqrt(CR) omega) more, not
      counted here (no force acts).  Its stiffer branch also sets the stability limit and the
      contact period.
    * eqs 8-9 (HystereticCR) unload along the secant CR K_n (f_rest = CR), from the force dropped to
      CR K_n U_max: the unloading half is 1/sqrt(CR) times the loading half, longer (2.2 x at CR = 0.2).
      The loading half, along K_n, is then the shorter one.
    * a dashpot (LinearDashpot) lasts pi / omega_d, 1 / sqrt(1 - zeta^2) longer than the spring alone
      (3 % at e = 0.5), not counted here.
    """
    unloading = stiffness_factor * rest_fraction
    quarter = 0.5 * math.pi * math.sqrt(effective_mass / stiffness)
    return quarter * (1.0 + 1.0 / math.sqrt(unloading))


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


def check_accuracy(report: TimeStepReport, minimum: float = MIN_STEPS_PER_CONTACT, dt_safety: float | None = None,
                   stacklevel: int = 3) -> None:
    """Raise PreflightError if the time step leaves fewer than ``minimum`` steps per contact period
    (``report.steps_per_contact``), warn (AccuracyWarning) below ``ACCURATE_STEPS_PER_CONTACT``.

    ``dt_safety``: the fraction of the stability limit the dt was chosen as (None for an explicit dt),
    named in the message with the value that would give enough steps.  ``stacklevel``: the warning's,
    counted from here (3: the caller of the function that calls this one, a Simulation's maker).
    """
    steps = report.steps_per_contact
    if steps >= max(minimum, ACCURATE_STEPS_PER_CONTACT):
        return
    chosen = f"dt = {report.dt:.4g} s" + (f" (dt_safety = {dt_safety:g} of the stability limit)" if dt_safety else "")
    what = (f"{chosen} gives {steps:.3g} steps per contact (the shortest contact period T = pi sqrt(m_eff/(f K_n)) "
            f"= {report.contact_period:.4g} s)")

    def fix(target: float) -> str:
        safety = f"dt_safety <= {report.contact_period / (target * report.stability_limit):.3g}"
        largest = f"dt <= {report.contact_period / target:.4g} s"
        default = f"the default dt_safety = 0.1 gives {report.contact_period / (0.1 * report.stability_limit):.3g} steps"
        return f"{safety} ({largest}); {default}" if dt_safety else f"{largest} (or dt=None with {safety}); {default}"

    if steps < minimum:
        raise PreflightError(
            f"{what}; allowed: min_steps_per_contact = {minimum:g}.  With so few steps one impact's (V_f/V_i)^2 "
            "is off by up to 18 % at 6 steps and 82 % at 5, and the time integration creates energy (docs/concepts.md, "
            "time step).  "
            f"Use {fix(minimum)}"
        )
    warnings.warn(
        f"{what}, fewer than {ACCURATE_STEPS_PER_CONTACT:g}: one impact's (V_f/V_i)^2 may be off by up to 2.4 % at 10 "
        "steps and 18 % at 6 "
        f"(docs/concepts.md, time step).  For {ACCURATE_STEPS_PER_CONTACT:g} steps use {fix(ACCURATE_STEPS_PER_CONTACT)}",
        AccuracyWarning, stacklevel=stacklevel,
    )


def require_dt_safety(dt_safety: float, report: TimeStepReport, setting: str,
                      minimum: float = MIN_STEPS_PER_CONTACT) -> float:
    """Refuse (PreflightError), before a set-up is built, a ``dt_safety`` that would leave fewer than
    ``minimum`` steps per contact, what ``Simulation(dt_safety=...)`` would refuse once it is built;
    return the steps per contact it gives.

    ``report``: the pre-flight analysis of bodies of the set-up's shapes and materials, at any size
    (:func:`pydem_edu.simulation.preflight_report`): the steps per contact,
    ``report.steps_at_stability_limit / dt_safety``, do not depend on the bodies' size, so two
    bodies stand for a packing of thousands, before it is packed.  ``setting`` names the bodies and
    the laws in the message.  Only the refusal: the Simulation built later warns (AccuracyWarning)
    below ``ACCURATE_STEPS_PER_CONTACT``.
    """
    steps = report.steps_at_stability_limit / dt_safety
    if steps < minimum:  # nan (nothing to count) passes: the Simulation judges it
        raise PreflightError(
            f"dt_safety = {dt_safety:g} gives {steps:.3g} steps per contact for {setting} (the shortest contact "
            f"period T = pi sqrt(m_eff/(f K_n)) over dt); allowed: at least {minimum:g} (min_steps_per_contact), "
            f"dt_safety <= {report.steps_at_stability_limit / minimum:.3g}.  With fewer, one impact's (V_f/V_i)^2 "
            "is off by up to 18 % at 6 steps and 82 % at 5, and the time integration creates energy "
            f"(docs/concepts.md, time step): the simulation would refuse it once built.  The default "
            f"dt_safety = 0.1 gives {report.steps_at_stability_limit / 0.1:.3g} steps; up to dt_safety = "
            f"{report.steps_at_stability_limit / ACCURATE_STEPS_PER_CONTACT:.3g} ({ACCURATE_STEPS_PER_CONTACT:g} "
            "steps) the simulation does not warn"
        )
    return steps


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
