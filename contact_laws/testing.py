"""``check_contact_law(law)``: the property suite any contact law must pass.

Like scikit-learn's ``check_estimator``, it lets the author of a new law (in this package or a
third-party one) check it against the physics the engine relies on:

Every law
  * its compiled twin (if :meth:`scalar_twin` gives one of the law's own class) computes what the
    array methods compute, on random batches: force, history and stored energy to 1e-9;
Normal laws
  * shapes: one finite force per contact, history arrays of the declared names and length;
  * batch independence: a batch gives the same forces as its contacts one at a time;
  * passivity: one isolated impact (disc on wall and disc on disc, at several speeds and
    stiffnesses, simulated by the engine) returns (V_f/V_i)^2 <= 1 + 0.5 %;
  * restitution: if the law declares ``expected_energy_ratio()``, the measured ratio at the
    engine's automatic time step matches it within ``tolerance`` (default 3 %) plus the
    first-order discretization error of the law at that step, :func:`restitution_allowance`
    (zero for a law whose force vanishes at first touch and does not depend on the rate:
    LinearElastic, HystereticCR, WaltonBraun); where that allowance is not small, the impact is
    run again at dt / ``REFINEMENT``, where the allowance is 8 times smaller, so that an error
    of the law (which does not shrink with dt) cannot hide inside it.
Tangential laws
  * shapes and batch independence as above;
  * the bound: |F_s| <= ``shear_limit`` (eq 6) after every step of random loading paths;
  * passivity: over random paths the work done on the contact minus the energy left stored
    in it is never negative (the law never creates energy).
  The contacts' friction angles are random in [0, 45] deg, or all ``friction_deg``.

It raises ``AssertionError`` listing every failed check, and returns a dict of what it measured.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from contact_laws.base import (
    ContactBatch,
    NormalLaw,
    TangentialLaw,
    own_scalar_twin,
    require_in_range,
    stale_twin_reason,
)

if TYPE_CHECKING:
    from pydem_edu.measure.impacts import ImpactResult

#: the impacts of the restitution check: (approach speed [m/s], material stiffness kn [N/m])
IMPACTS = ((0.5, 1e7), (2.0, 1.5e8), (10.0, 1e9))
#: a law whose restitution_allowance is not small at the automatic dt is checked again at dt / 8
REFINEMENT = 8
#: (V_f/V_i)^2 may exceed 1 by this much before the law is said to create energy: the engine's
#: second-order error, measured <= 0.2 % at the automatic dt for every built-in law (LinearElastic
#: 0.19 %, disc-disc), with margin
PASSIVITY_MARGIN = 0.005


def _batch(rng: np.random.Generator, n: int, dt: float = 1e-4, friction_deg: float | None = None) -> ContactBatch:
    """Random contacts; ``friction_deg`` None: friction angles random in [0, 45] deg, else all that angle."""
    overlap = rng.uniform(1e-6, 1e-3, n)
    batch = ContactBatch(
        overlap=overlap,
        overlap_increment=rng.uniform(-1e-4, 1e-4, n),
        normal_rate=rng.uniform(-2.0, 2.0, n),
        shear_increment=rng.uniform(-1e-4, 1e-4, n),
        kn=rng.uniform(1e6, 1e9, n),
        ks=rng.uniform(1e6, 1e9, n),
        tan_friction=np.tan(np.radians(rng.uniform(0.0, 45.0, n))),
        effective_mass=rng.uniform(1.0, 1e3, n),
        dt=dt,
    )
    if friction_deg is not None:  # drawn above all the same, so the random stream does not change
        batch.tan_friction = np.full(n, math.tan(math.radians(friction_deg)))
    return batch


def _subset(batch: ContactBatch, k: int) -> ContactBatch:
    fields = {f: getattr(batch, f)[k:k + 1] for f in batch.__dataclass_fields__ if f != "dt"}
    return ContactBatch(dt=batch.dt, **fields)


def _check_shapes_and_independence(law, rng, failures, call, friction_deg: float | None = None) -> None:
    n = 16
    batch = _batch(rng, n, friction_deg=friction_deg)
    history = law.new_history(n)
    for name in history:
        history[name] = np.abs(rng.normal(0.0, 1.0, n)) * (1e3 if "force" in name else 1e-4)
    if set(history) != set(law.history_fields):
        failures.append(f"new_history() keys {sorted(history)} differ from history_fields {law.history_fields}")
    force, new_history = call(batch, {k: v.copy() for k, v in history.items()})
    if np.shape(force) != (n,) or not np.all(np.isfinite(force)):
        failures.append(f"force must be {n} finite values for a batch of {n}, got shape {np.shape(force)}")
        return
    if set(new_history) != set(law.history_fields):
        failures.append(f"returned history keys {sorted(new_history)} differ from history_fields {law.history_fields}")
    for k in range(n):
        single, _ = call(_subset(batch, k), {f: v[k:k + 1].copy() for f, v in history.items()})
        if not np.allclose(single, force[k:k + 1], rtol=1e-12, atol=0.0):
            failures.append(f"contact {k} alone gives {single[0]!r}, in the batch {force[k]!r}: contacts interact")
            break


def _random_history(law, rng: np.random.Generator, batch: ContactBatch) -> dict[str, np.ndarray]:
    """History values of the right kind for random contacts: forces [N], rates [m/s], overlaps [m]."""
    n = len(batch)
    history = {}
    for name in law.history_fields:
        if "force" in name:
            history[name] = np.abs(rng.normal(0.0, 1.0, n)) * batch.kn * 1e-4
        elif "rate" in name:
            history[name] = batch.normal_rate + rng.normal(0.0, 1.0, n)
        else:  # an overlap-like length, e.g. U_max >= U_n
            history[name] = np.maximum(batch.overlap, 0.0) + np.abs(rng.normal(0.0, 1e-4, n))
    return history


def _check_twin(law, rng: np.random.Generator, failures: list[str], measured: dict,
                friction_deg: float | None = None) -> None:
    """The law's own compiled twin against its array methods, contact by contact."""
    stale = stale_twin_reason(law)
    if stale:
        measured["compiled_twin"] = f"not used: {stale}; the engine runs the law through NumPy"
        return
    twin = own_scalar_twin(law)
    if twin is None:
        measured["compiled_twin"] = None
        return
    function, params = twin
    batch = _batch(rng, 64, friction_deg=friction_deg)
    history = _random_history(law, rng, batch)
    fields = law.history_fields
    worst = 0.0
    for k in range(len(batch)):
        old = [float(history[f][k]) for f in fields]
        if isinstance(law, NormalLaw):
            force, new = law.normal_force(_subset(batch, k), {f: history[f][k:k + 1].copy() for f in fields})
            stored = law.stored_energy(_subset(batch, k), force, new)
            result = function(*params, batch.overlap[k], batch.overlap_increment[k], batch.normal_rate[k],
                              batch.kn[k], batch.effective_mass[k], batch.dt, *old)
        else:
            normal_force = np.full(1, 1e3)
            force, new = law.shear_force(_subset(batch, k), normal_force, {f: history[f][k:k + 1].copy() for f in fields})
            stored = law.stored_energy(_subset(batch, k), force, new)
            result = function(*params, batch.shear_increment[k], batch.ks[k], batch.tan_friction[k], 1e3, *old)
        if len(result) != len(fields) + 2:
            failures.append(f"compiled twin {function.__name__} returns {len(result)} values; it must return the force, "
                            f"the {len(fields)} new history value(s) ({', '.join(fields) or 'none'}) and the stored energy")
            return
        twin_force, twin_history, twin_stored = result[0], result[1:1 + len(fields)], result[-1]
        pairs = [(twin_force, float(force[0])), (twin_stored, float(stored[0]))]
        pairs += [(t, float(new[f][0])) for t, f in zip(twin_history, fields, strict=True)]
        for got, want in pairs:
            error = abs(got - want) / max(abs(want), 1e-12)
            worst = max(worst, error)
            if error > 1e-9:
                failures.append(f"compiled twin {function.__name__} disagrees with the array methods at contact {k}: "
                                f"{got!r} against {want!r}")
                measured["twin_worst_relative_error"] = error
                return
    measured["twin_worst_relative_error"] = worst


def _force_at_touch(law: NormalLaw, overlap: float, overlap_increment: float, normal_rate: float,
                    contact_stiffness: float, effective_mass: float, dt: float) -> float:
    """F_n [N] of one fresh contact (history as the engine creates it) with the given U_n, dU_n, dU_n/dt."""
    batch = ContactBatch(
        overlap=np.array([overlap]), overlap_increment=np.array([overlap_increment]),
        normal_rate=np.array([normal_rate]), shear_increment=np.zeros(1),
        kn=np.array([contact_stiffness]), ks=np.array([contact_stiffness]), tan_friction=np.zeros(1),
        effective_mass=np.array([effective_mass]), dt=dt,
    )
    force, _ = law.normal_force(batch, law.new_history(1))
    return float(force[0])


def restitution_allowance(law: NormalLaw, speed: float, expected_ratio: float, effective_mass: float,
                          contact_stiffness: float, dt: float) -> float:
    r"""First-order error of (V_f/V_i)^2 / expected - 1 in one impact run by the engine, a fraction.

    The engine's leapfrog (:class:`~pydem_edu.integrators.Leapfrog`) applies the force of step n,
    computed at the positions x^n with the rate of the half step before, as the impulse F dt
    over [t_n - dt/2, t_n + dt/2].  A spring force that grows from zero is integrated to second
    order (measured <= 0.2 % at the automatic dt: that is inside ``tolerance``), but two features
    of a law cost a first-order error, both read off the law's own force at the touch (probed
    here on one fresh contact with U_n -> 0+):

    1. **A force jump at touch or separation** (a dashpot: F_n = c dU_n/dt != 0 at U_n = 0).
       With F_on = F_n(U_n -> 0+, dU_n/dt = +V_i) and F_off = F_n(U_n -> 0+, dU_n/dt = -V_f),
       V_f = sqrt(expected) V_i, the engine switches the jump on (off) up to dt/2 early or late:
       an impulse error <= |F| dt / 2.  At the touch it acts as a changed approach speed, which a
       law with a speed-independent restitution returns in proportion (relative error of V_f
       <= |F_on| dt / (2 m V_i)); at separation it changes V_f by <= |F_off| dt / (2 m).  Twice
       the relative error of V_f is that of the ratio:

       .. math:: \delta_{jump} = \frac{\Delta t}{m_{eff}}\left(\frac{|F_{on}|}{V_i}
                 + \frac{|F_{off}|}{V_f}\right) \qquad (= 4 \zeta \omega \Delta t
                 \text{ for } F_n = K_n U_n + c \dot U_n)

       Where a touch falls inside a step decides the sign: it scatters from impact to impact.
    2. **The half-step lag of the rate** the law sees, dU_n/dt - (dt/2) d^2U_n/dt^2.  For
       F_n = K_n U_n + c dU_n/dt with m_eff d^2U_n/dt^2 = -F_n this is the same law with K_n and
       c both multiplied by (1 + zeta omega dt): the damping ratio zeta = c / (2 sqrt(m_eff K_n))
       becomes zeta (1 + zeta omega dt / 2), and since ln(e^2) = -2 pi zeta / sqrt(1 - zeta^2),

       .. math:: \delta_{lag} = \frac{\pi \zeta^2 \omega \Delta t}{(1 - \zeta^2)^{3/2}}

       always too few rebounds (a bias, not a scatter), with c = (F_on - F_off) / (V_i + V_f)
       the law's viscous coefficient at the touch and omega = sqrt(K_n / m_eff) [rad/s] (for a
       law that is not linear, the allowance of its linearization at the touch).

    Both shrink like dt: an error of the law itself does not.  Parameters: ``speed`` V_i [m/s],
    ``expected_ratio`` the law's (V_f/V_i)^2, ``effective_mass`` m_eff [kg],
    ``contact_stiffness`` K_n [N/m], ``dt`` [s].  Returns delta_jump + delta_lag; 0 for a law
    whose force vanishes at U_n = 0 and ignores the rate; ``math.inf`` if zeta >= 1 (an
    overdamped touch: no rebound, the formula does not apply); ``math.nan`` if the law's force at
    the touch is not finite.  For LinearDashpot, impacts swept over where the touch falls in a
    step (docs in :class:`~contact_laws.LinearDashpot`) have a mean deviation within 20 % of
    -delta_lag and every one within delta_jump + delta_lag.
    """
    omega = math.sqrt(contact_stiffness / effective_mass)
    rebound = math.sqrt(max(expected_ratio, 0.0)) * speed  # V_f [m/s]
    touch = 1e-9 * speed / omega  # U_n -> 0+: a billionth of the peak overlap V_i / omega
    force_on = _force_at_touch(law, touch, touch, speed, contact_stiffness, effective_mass, dt)
    force_off = _force_at_touch(law, touch, -touch, -rebound, contact_stiffness, effective_mass, dt)
    if not (math.isfinite(force_on) and math.isfinite(force_off)):
        return math.nan
    jump = dt / effective_mass * (abs(force_on) / speed + (abs(force_off) / rebound if rebound > 0.0 else 0.0))
    viscous = (force_on - force_off) / (speed + rebound)  # c [N s/m]
    zeta = abs(viscous) / (2.0 * math.sqrt(effective_mass * contact_stiffness))
    if zeta >= 1.0:
        return math.inf
    lag = math.pi * zeta**2 * omega * dt / (1.0 - zeta**2) ** 1.5
    return jump + lag


def _check_impact(law: NormalLaw, result: ImpactResult, speed: float, expected: float | None, tolerance: float,
                  where: str, failures: list[str]) -> float:
    """Passivity and restitution of one measured impact; returns the allowance used (0 if none)."""
    ratio = result.energy_ratio
    if ratio > 1.0 + PASSIVITY_MARGIN:
        failures.append(f"{where}: (Vf/Vi)^2 = {ratio:.4f} > 1, the law creates energy")
    if expected is None:
        return 0.0
    allowance = restitution_allowance(law, speed, expected, result.effective_mass, result.contact_stiffness,
                                      result.dt)
    bound = tolerance + allowance  # the law's tolerance + the engine's first-order error at this dt
    if math.isfinite(allowance) and abs(ratio - expected) > bound * max(expected, 1e-12):
        failures.append(f"{where}: (Vf/Vi)^2 = {ratio:.4f}, expected {expected:.4f} within "
                        f"{100 * tolerance:g} % + {100 * allowance:.3g} % (first-order discretization "
                        f"allowance at dt = {result.dt:.3g} s, restitution_allowance)")
    return allowance


def check_contact_law(law: NormalLaw | TangentialLaw, tolerance: float = 0.03, seed: int = 0,
                      friction_deg: float | None = None) -> dict[str, object]:
    """Run the property suite (module docstring) on ``law``; AssertionError lists the failures.

    ``tolerance``: the fraction by which a normal law's (V_f/V_i)^2 may miss its
    ``expected_energy_ratio()`` beyond :func:`restitution_allowance`.  The default 3 % covers
    the engine's second-order error, <= 0.2 % measured at the automatic dt for every built-in law
    (eqs 8-9 with their turning point resolved inside the step included), and leaves room for a
    new law's own approximations; it is the 3 % of tests/test_impacts.py.  ``friction_deg`` [deg] in [0, 90): the
    friction angle phi_m of every contact in the tangential checks (None: random in [0, 45]).
    """
    if friction_deg is not None:
        friction_deg = require_in_range("friction_deg", friction_deg, 0.0, 90.0, high_inclusive=False, unit="deg")
    rng = np.random.default_rng(seed)
    failures: list[str] = []
    measured: dict[str, object] = {"law": repr(law)}
    if isinstance(law, NormalLaw | TangentialLaw):
        _check_twin(law, rng, failures, measured, friction_deg)
    if isinstance(law, NormalLaw):
        _check_shapes_and_independence(law, rng, failures, law.normal_force)
        from pydem_edu.measure.impacts import normal_impact  # the engine, as a user would run it

        expected = law.expected_energy_ratio()
        ratios, allowances, refined = [], [], []
        for against_wall in (True, False):
            for speed, kn in IMPACTS:
                result = normal_impact(law, speed=speed, kn=kn, against_wall=against_wall)
                ratios.append(result.energy_ratio)
                where = f"{'disc-wall' if against_wall else 'disc-disc'} impact at {speed} m/s, kn = {kn:g} N/m"
                allowance = _check_impact(law, result, speed, expected, tolerance, where, failures)
                allowances.append(allowance)
                if math.isnan(allowance):
                    failures.append(f"{where}: F_n at the touch (U_n -> 0+) is not finite")
                elif math.isinf(allowance):
                    measured["restitution_not_checked"] = "overdamped at the touch (zeta >= 1)"
                elif allowance > 0.1 * tolerance:  # a material part of the bound: check where it is 8x smaller
                    fine = normal_impact(law, speed=speed, kn=kn, against_wall=against_wall,
                                         dt=result.dt / REFINEMENT)
                    refined.append(fine.energy_ratio)
                    _check_impact(law, fine, speed, expected, tolerance, f"{where}, at dt/{REFINEMENT}", failures)
        measured["energy_ratios"] = ratios
        measured["expected_energy_ratio"] = expected
        measured["restitution_allowances"] = allowances
        measured[f"energy_ratios_at_dt/{REFINEMENT}"] = refined
    elif isinstance(law, TangentialLaw):
        def call(batch: ContactBatch, history: dict) -> tuple:
            return law.shear_force(batch, np.full(len(batch), 1e3), history)

        _check_shapes_and_independence(law, rng, failures, call, friction_deg)
        worst_excess, least_dissipation = 0.0, np.inf
        for _ in range(20):
            n, steps = 8, 200
            batch = _batch(rng, n, friction_deg=friction_deg)
            history = law.new_history(n)
            force_previous = np.zeros(n)
            work = np.zeros(n)
            normal_force = rng.uniform(0.0, 1e4, n)
            for _ in range(steps):
                batch.shear_increment = rng.normal(0.0, 2e-5, n) + 1e-5 * rng.choice([-1.0, 1.0], n)
                normal_force = np.maximum(normal_force + rng.normal(0.0, 200.0, n), 0.0)
                force, history = law.shear_force(batch, normal_force, history)
                work -= 0.5 * (force_previous + force) * batch.shear_increment
                force_previous = force
                limit = law.shear_limit(batch, normal_force)
                if limit is not None:
                    worst_excess = max(worst_excess, float(np.max(np.abs(force) - limit)))
            stored = law.stored_energy(batch, force, history)
            least_dissipation = min(least_dissipation, float(np.min(work - stored)))
        scale = 1e-9 * 1e4
        if worst_excess > scale:
            failures.append(f"|F_s| exceeded the shear limit by {worst_excess:.3g} N")
        # a trapezoid-rule work estimate: allow round-off relative to the largest stored energy
        if least_dissipation < -1e-6:
            failures.append(f"the law created {-least_dissipation:.3g} J over a loading path (work - stored < 0)")
        measured["largest_excess_over_limit_N"] = worst_excess
        measured["least_dissipation_J"] = least_dissipation
    else:
        failures.append(f"{law!r} is neither a NormalLaw nor a TangentialLaw")
    if failures:
        raise AssertionError(f"{law!r} failed {len(failures)} check(s):\n  - " + "\n  - ".join(failures))
    return measured
