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
  * restitution: if the law declares ``expected_energy_ratio()``, the measured ratio matches it
    within ``tolerance`` (default 3 %) at the engine's automatic time step.
Tangential laws
  * shapes and batch independence as above;
  * the bound: |F_s| <= ``shear_limit`` (eq 6) after every step of random loading paths;
  * passivity: over random paths the work done on the contact minus the energy left stored
    in it is never negative (the law never creates energy).

It raises ``AssertionError`` listing every failed check, and returns a dict of what it measured.
"""

from __future__ import annotations

import numpy as np

from contact_laws.base import ContactBatch, NormalLaw, TangentialLaw, own_scalar_twin, stale_twin_reason


def _batch(rng: np.random.Generator, n: int, dt: float = 1e-4) -> ContactBatch:
    overlap = rng.uniform(1e-6, 1e-3, n)
    return ContactBatch(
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


def _subset(batch: ContactBatch, k: int) -> ContactBatch:
    fields = {f: getattr(batch, f)[k:k + 1] for f in batch.__dataclass_fields__ if f != "dt"}
    return ContactBatch(dt=batch.dt, **fields)


def _check_shapes_and_independence(law, rng, failures, call) -> None:
    n = 16
    batch = _batch(rng, n)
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


def _check_twin(law, rng: np.random.Generator, failures: list[str], measured: dict) -> None:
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
    batch = _batch(rng, 64)
    history = _random_history(law, rng, batch)
    fields = law.history_fields
    worst = 0.0
    for k in range(len(batch)):
        old = [float(history[f][k]) for f in fields]
        if isinstance(law, NormalLaw):
            force, new = law.normal_force(_subset(batch, k), {f: history[f][k:k + 1].copy() for f in fields})
            stored = law.stored_energy(_subset(batch, k), force, new)
            h = [*old, 0.0, 0.0][:2]
            result = function(*params, batch.overlap[k], batch.overlap_increment[k], batch.normal_rate[k],
                              batch.kn[k], batch.effective_mass[k], batch.dt, h[0], h[1])
            twin_force, twin_history, twin_stored = result[0], result[1:1 + len(fields)], result[-1]
        else:
            normal_force = np.full(1, 1e3)
            force, new = law.shear_force(_subset(batch, k), normal_force, {f: history[f][k:k + 1].copy() for f in fields})
            stored = law.stored_energy(_subset(batch, k), force, new)
            result = function(*params, batch.shear_increment[k], batch.ks[k], batch.tan_friction[k], 1e3,
                              old[0] if fields else 0.0)
            twin_force, twin_history, twin_stored = result[0], result[1:1 + len(fields)], result[2]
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


def check_contact_law(law: NormalLaw | TangentialLaw, tolerance: float = 0.03, seed: int = 0) -> dict[str, object]:
    """Run the property suite (module docstring) on ``law``; AssertionError lists the failures."""
    rng = np.random.default_rng(seed)
    failures: list[str] = []
    measured: dict[str, object] = {"law": repr(law)}
    if isinstance(law, NormalLaw | TangentialLaw):
        _check_twin(law, rng, failures, measured)
    if isinstance(law, NormalLaw):
        _check_shapes_and_independence(law, rng, failures, law.normal_force)
        from pydem_edu.measure.impacts import normal_impact  # the engine, as a user would run it

        expected = law.expected_energy_ratio()
        ratios = []
        for against_wall in (True, False):
            for speed, kn in ((0.5, 1e7), (2.0, 1.5e8), (10.0, 1e9)):
                result = normal_impact(law, speed=speed, kn=kn, against_wall=against_wall)
                ratios.append(result.energy_ratio)
                where = f"{'disc-wall' if against_wall else 'disc-disc'} impact at {speed} m/s, kn = {kn:g} N/m"
                if result.energy_ratio > 1.005:
                    failures.append(f"{where}: (Vf/Vi)^2 = {result.energy_ratio:.4f} > 1, the law creates energy")
                if expected is not None and abs(result.energy_ratio - expected) > tolerance * max(expected, 1e-12):
                    failures.append(f"{where}: (Vf/Vi)^2 = {result.energy_ratio:.4f}, expected {expected:.4f} "
                                    f"within {100 * tolerance:g} %")
        measured["energy_ratios"] = ratios
        measured["expected_energy_ratio"] = expected
    elif isinstance(law, TangentialLaw):
        def call(batch: ContactBatch, history: dict) -> tuple:
            return law.shear_force(batch, np.full(len(batch), 1e3), history)

        _check_shapes_and_independence(law, rng, failures, call)
        worst_excess, least_dissipation = 0.0, np.inf
        for _ in range(20):
            n, steps = 8, 200
            batch = _batch(rng, n)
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
