"""The contact-law interface and the pair combination rules (paper eqs 1-3).

A contact law is a pure function over a *batch* of contacts: it receives arrays (one entry per
contact) describing the geometry and kinematics of each contact, plus the law's own per-contact
history arrays, and returns the force arrays and the updated history.  It never sees bodies,
walls or the simulation; the engine builds the batch and carries the history across time steps
and neighbour-list rebuilds (history of a contact that opens is reset to zero).

Sign conventions (used by every law in this package)
-----------------------------------------------------
* ``overlap`` U_n [m] is positive when the two surfaces interpenetrate.
* ``overlap_increment`` dU_n [m] is U_n(t) - U_n(t - dt): positive while the bodies approach
  (contraction), negative while they separate (expansion), as in the paper's eqs 8-9.
* ``normal_rate`` dU_n/dt [m/s] is the rate of overlap, from the relative velocity at the
  contact point at the time the forces are computed.
* ``shear_increment`` dU_s [m] is the relative tangential displacement of this step, along the
  contact tangent t; the shear force F_s is the force on the first body along t, and the
  Coulomb laws oppose the relative sliding (F_s decreases when dU_s > 0).
* Forces are in newtons for unit thickness (the paper's 2-D PFC convention: a disc of radius R
  has mass rho * pi * R**2 per metre of thickness).

Pair combination rules (functions below)
-----------------------------------------
Eqs 1-2, stiffness in series:   K_n = k_ni k_nj / (k_ni + k_nj),  K_s = k_si k_sj / (k_si + k_sj)
Eq 3, friction:                 phi_m = min(phi_mi, phi_mj)
Particle-wall contacts use the wall's k_ns, k_ss in place of k_nj, k_sj and the wall's delta
in place of phi_mj (paper, end of section 2).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

History = dict[str, np.ndarray]


@dataclass
class ContactBatch:
    """Geometry, kinematics and pair properties of a batch of contacts (structure of arrays).

    Every array has one entry per contact.  Units: m, m/s, N/m, kg, s.

    Attributes
    ----------
    overlap : U_n [m], > 0 for contacts in the batch (bonded pairs may be < 0: tension).
    overlap_increment : dU_n = U_n(t) - U_n(t - dt) [m].
    normal_rate : dU_n/dt [m/s] at the time of the force evaluation.
    shear_increment : dU_s [m], relative tangential displacement during this step.
    kn, ks : contact stiffnesses K_n, K_s [N/m] (already combined in series, eqs 1-2).
    tan_friction : tan(phi_m) (eq 3), or tan(delta) for particle-wall contacts.
    effective_mass : m_i m_j / (m_i + m_j) [kg] (m_i for a wall contact).
    dt : time step [s].
    """

    overlap: np.ndarray
    overlap_increment: np.ndarray
    normal_rate: np.ndarray
    shear_increment: np.ndarray
    kn: np.ndarray
    ks: np.ndarray
    tan_friction: np.ndarray
    effective_mass: np.ndarray
    dt: float

    def __len__(self) -> int:
        return int(self.overlap.shape[0])


def series_stiffness(k_i: np.ndarray | float, k_j: np.ndarray | float) -> np.ndarray:
    """Contact stiffness of two springs in series, eqs 1-2: K = k_i k_j / (k_i + k_j) [N/m]."""
    k_i = np.asarray(k_i, dtype=float)
    k_j = np.asarray(k_j, dtype=float)
    return k_i * k_j / (k_i + k_j)


def combined_friction(tan_phi_i: np.ndarray | float, tan_phi_j: np.ndarray | float) -> np.ndarray:
    """Contact friction coefficient, eq 3: tan(phi_m) with phi_m = min(phi_mi, phi_mj)."""
    return np.minimum(np.asarray(tan_phi_i, dtype=float), np.asarray(tan_phi_j, dtype=float))


class ContactLaw(ABC):
    """Base of every law: a named set of per-contact history arrays and parameter checks.

    Subclasses declare ``history_fields`` (names of the float arrays they keep per contact;
    the engine creates them filled with zeros for a new contact) and validate their parameters
    in ``__init__`` with :func:`require_in_range`.
    """

    #: names of the per-contact history arrays this law keeps (all start at 0.0)
    history_fields: tuple[str, ...] = ()

    def new_history(self, n: int) -> History:
        """History arrays for ``n`` fresh contacts (all zeros)."""
        return {name: np.zeros(n) for name in self.history_fields}

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({params})"

    def get_params(self) -> dict[str, object]:
        """The constructor parameters (scikit-learn style), used for ``repr`` and scenario files."""
        return {}


class NormalLaw(ContactLaw):
    """A law for the normal force F_n(U_n, history) of a contact.

    Subclasses implement :meth:`normal_force` and :meth:`stored_energy`; they may override
    :meth:`stiffness_factor` (largest tangent stiffness divided by K_n, used for the stable time
    step) and :meth:`expected_energy_ratio` ((V_f/V_i)**2 of one isolated normal impact, used by
    :func:`contact_laws.testing.check_contact_law`).
    """

    @abstractmethod
    def normal_force(self, batch: ContactBatch, history: History) -> tuple[np.ndarray, History]:
        """Return (F_n [N] per contact, updated history).  F_n > 0 pushes the bodies apart."""

    @abstractmethod
    def stored_energy(self, batch: ContactBatch, normal_force: np.ndarray, history: History) -> np.ndarray:
        """Elastic energy [J] each contact would give back if unloaded now (for the ledger)."""

    def stiffness_factor(self) -> float:
        """Largest tangent stiffness of the law as a multiple of K_n (1 for a linear spring)."""
        return 1.0

    def expected_energy_ratio(self) -> float | None:
        """(V_f/V_i)**2 of one isolated normal impact, or None if the law has no closed form."""
        return None

    #: the constructor parameter that a scenario's coefficient of rebound (CRd, CRs: (V_f/V_i)^2 of
    #: one impact, eq 10) sets, or None for a law without one (it then accepts only CR = 1)
    rebound_parameter: str | None = None

    @classmethod
    def from_rebound(cls, CR: float, **parameters: object) -> NormalLaw:
        """The law whose impact returns (V_f/V_i)^2 = ``CR``, with its other ``parameters``.

        What the scenarios call with their CRd and CRs.  The default passes CR as the constructor's
        :attr:`rebound_parameter`; a law whose parameter is another quantity (LinearDashpot's
        e = sqrt(CR)) overrides this.  A law without one accepts only CR = 1 (its impacts are what
        they are) and raises InputError otherwise.
        """
        if cls.rebound_parameter is not None:
            return cls(**{cls.rebound_parameter: CR}, **parameters)
        if CR != 1.0:
            from pydem_edu.errors import InputError  # here, not at the top: see require_in_range

            raise InputError(f"{cls.__name__} has no coefficient of rebound (no rebound_parameter): CR = {CR!r} "
                             "cannot be set; give CR = 1, or choose a law that takes one")
        return cls(**parameters)

    def rest_stiffness_fraction(self) -> float:
        """Smallest F_n / (K_n U_n) at which the law can hold a contact at rest, in (0, 1].

        1 for a linear spring; CR for eqs 8-9, whose unloading branch is the secant CR K_n U_n, so
        that a grain resting after an impact sinks up to m g / (CR K_n).  The pre-flight check
        bounds the self-weight overlap with it.
        """
        return 1.0

    def scalar_twin(self) -> tuple[Callable[..., tuple[float, ...]], tuple[float, ...]] | None:
        """The law for one contact, in plain Python on floats, for the compiled engine; or None.

        Returns ``(function, parameters)``, ``parameters`` a tuple of any number of floats (the
        law's constants: CR, a damping ratio, ...; booleans as 0.0 or 1.0).  The engine compiles
        ``function`` with Numba into its contact loop (:mod:`pydem_edu.compiled.kernel_cache`) and
        calls, for every contact,

        ``function(*parameters, U_n, dU_n, dU_n/dt, K_n, m_eff, dt, *history)``

        where ``history`` are the law's values of the previous step, one per entry of
        ``history_fields`` and in that order.  It returns ``(applied F_n [N], *new history,
        stored energy [J])``: exactly what :meth:`normal_force` and :meth:`stored_energy` compute,
        which :func:`contact_laws.testing.check_contact_law` checks on random batches.  The function
        must be a plain function at the top level of a module (a law's file, a user's file, a
        notebook) that Numba can compile (floats, ``math``, ``max``/``min``, ``if``).

        The engine uses a twin only if the class that defines it also defines (or inherits below
        it) the array methods, so a subclass that overrides :meth:`normal_force` alone runs through
        NumPy.  A law without a twin (the default) runs through NumPy.
        """
        return None


class TangentialLaw(ContactLaw):
    """A law for the shear force F_s of a contact, given its normal force."""

    @abstractmethod
    def shear_force(
        self, batch: ContactBatch, normal_force: np.ndarray, history: History
    ) -> tuple[np.ndarray, History]:
        """Return (F_s [N] per contact along the tangent, updated history)."""

    @abstractmethod
    def stored_energy(self, batch: ContactBatch, shear_force: np.ndarray, history: History) -> np.ndarray:
        """Elastic energy [J] stored in the shear spring of each contact."""

    def shear_limit(self, batch: ContactBatch, normal_force: np.ndarray) -> np.ndarray | None:
        """Largest |F_s| [N] the law allows per contact, or None if it has no bound."""
        return None

    def scalar_twin(self) -> tuple[Callable[..., tuple[float, ...]], tuple[float, ...]] | None:
        """The law for one contact, in plain Python on floats, for the compiled engine; or None.

        Returns ``(function, parameters)``; the engine calls

        ``function(*parameters, dU_s, K_s, tan(phi_m), F_n, *history)``

        with ``history`` the law's values of the previous step (one per ``history_fields``), and it
        returns ``(F_s [N], *new history, stored energy [J])``, exactly what :meth:`shear_force` and
        :meth:`stored_energy` compute (see :meth:`NormalLaw.scalar_twin`).  None (the default): the
        law runs through NumPy.
        """
        return None


def _defining_class(law_class: type, method: str) -> type:
    return next(klass for klass in law_class.__mro__ if method in vars(klass))


def own_scalar_twin(law: NormalLaw | TangentialLaw) -> tuple[Callable[..., tuple], tuple] | None:
    """``law.scalar_twin()``, or None if it is out of date: if the class that defines the twin is
    not at least as derived as every class defining the law's array methods (a subclass that
    overrides ``normal_force`` but inherits its parent's twin would run the parent's equation in
    the compiled engine).  The engine uses only the twins this returns."""
    array_methods = ("normal_force", "stored_energy") if isinstance(law, NormalLaw) else (
        "shear_force", "stored_energy", "shear_limit")
    klass = type(law)
    twin_owner = _defining_class(klass, "scalar_twin")
    if any(not issubclass(twin_owner, _defining_class(klass, method)) for method in array_methods):
        return None
    return law.scalar_twin()


def stale_twin_reason(law: NormalLaw | TangentialLaw) -> str | None:
    """Why ``law``'s inherited twin is not used (for messages), or None if it is its own or absent."""
    if law.scalar_twin() is None or own_scalar_twin(law) is not None:
        return None
    owner = _defining_class(type(law), "scalar_twin").__name__
    return (f"{type(law).__name__} overrides its array methods but inherits scalar_twin() from {owner}, "
            f"which computes {owner}'s equation")


def require_in_range(
    name: str,
    value: float,
    low: float,
    high: float,
    *,
    low_inclusive: bool = True,
    high_inclusive: bool = True,
    unit: str = "",
) -> float:
    """Return ``float(value)`` if it lies in the range from ``low`` to ``high`` (in ``unit``), else raise
    :class:`~pydem_edu.errors.InputError` (a ValueError) naming the parameter, the value and the range.

    Not finite (NaN, +-inf) is out of range, except +inf when ``high`` is +inf and inclusive.
    A value that is not a number at all is a TypeError.
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number, got {value!r}") from None
    ok_low = x >= low if low_inclusive else x > low
    ok_high = x <= high if high_inclusive else x < high
    if not (np.isfinite(x) or (x == np.inf and high == np.inf and high_inclusive)) or not (ok_low and ok_high):
        # imported here, not at the top: pydem_edu imports contact_laws, so the other way round at
        # import time would be a circular import (this loads pydem_edu, if needed, only on a refusal)
        from pydem_edu.errors import InputError

        lo = "[" if low_inclusive else "("
        hi = "]" if high_inclusive else ")"
        u = f" {unit}" if unit else ""
        raise InputError(f"{name} = {value!r}{u} is outside the allowed range {lo}{low:g}, {high:g}{hi}{u}")
    return x
