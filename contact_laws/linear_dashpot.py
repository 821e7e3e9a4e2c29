"""Linear spring with a viscous normal dashpot set from a target restitution e."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from contact_laws.base import ContactBatch, History, NormalLaw, require_in_range


class LinearDashpot(NormalLaw):
    r"""Linear spring-dashpot ("hooke" in LAMMPS, the peers' default normal law).

    .. math::
        F_n = K_n U_n + c_n \dot U_n, \qquad
        c_n = 2 \zeta \sqrt{m_{eff} K_n}, \qquad
        \zeta = \frac{-\ln e}{\sqrt{\pi^2 + \ln^2 e}}

    **e is the restitution of the velocity, e^2 that of the energy.**  An isolated normal impact
    of two bodies of effective mass m_eff [kg] at approach speed V_i [m/s] follows
    U_n(t) = (V_i / omega_d) exp(-zeta omega t) sin(omega_d t), with omega = sqrt(K_n/m_eff)
    [rad/s] and omega_d = omega sqrt(1 - zeta^2); the overlap returns to zero at
    t = pi / omega_d (the contact duration) with dU_n/dt = -V_i exp(-zeta omega pi / omega_d)
    = -e V_i.  So V_f/V_i = e, and the paper's energy ratio (eq 10) is (V_f/V_i)^2 = CR = e^2:
    to match HystereticCR(CR) take e = sqrt(CR), as the avalanche scenario does.  Not in the
    paper (PFC2D's "viscous damping" is the same idea); it is here because LAMMPS, LIGGGHTS and
    YADE use it by default.

    Parameters
    ----------
    e : coefficient of restitution of the normal velocity, in (0, 1] (e = 1: no dashpot).

    Notes
    -----
    *Not clipped at zero (a decision).*  As in LAMMPS's ``gran/hooke``, F_n may be negative: near
    the end of a contact the dashpot pulls (F_n = -c_n e V_i at separation).  That is what
    makes the restitution exactly e: the closed form above is the unclipped oscillator.  Clipping
    at F_n >= 0 would end the push early, where K_n U_n = -c_n dU_n/dt, and return more: an
    exact integration gives (V_f/V_i)^2 = 0.303 for e = 0.5 (+21 %), 0.106 for e = 0.2 and
    0.064 for e = 0.1 (6.4 e^2); the formula for zeta would no longer give e.

    *The time step.*  The force jumps to c_n V_i at the touch and from -c_n e V_i to 0 at
    separation, and the leapfrog gives the dashpot the rate of the half step before; both cost
    an error of first order in dt (derivations in :func:`contact_laws.testing.restitution_allowance`):
    a bias (V_f/V_i)^2 / e^2 - 1 = -pi zeta^2 omega dt / (1 - zeta^2)^(3/2) (too few rebounds),
    and a scatter of up to +-4 zeta omega dt from where in a step the touch falls.  At the
    automatic time step (dt_safety = 0.1: omega dt = 0.115 for two discs, 0.082 for a disc on a
    wall), over 16 positions of the touch in a step, two discs measure (mean, range):

    ====== ============ =================
    e      mean         range
    ====== ============ =================
    0.1    -23 %        -40 % to -19 %
    0.2    -10 %        -12 % to +10 %
    0.5    -1.5 %       -6.8 % to +3.8 %
    0.9    0.0 %        -1.4 % to +0.4 %
    ====== ============ =================

    and halving dt halves both (the law is exact as dt -> 0).  Every impact lies within
    (pi zeta^2 / (1 - zeta^2)^(3/2) + 4 zeta) omega dt of e^2: for 3 % take omega dt below
    0.03 over that factor (dt_safety <= 0.025 at e = 0.5, 0.006 at e = 0.1).  Stability: the
    automatic dt comes from the spring alone (pydem_edu.timestep); the damped leapfrog is
    stable for omega dt < 2 (sqrt(1 + zeta^2) - zeta) (1.14 at e = 0.1, 0.83 as e -> 0), at least
    seven times the automatic omega dt; only a step near the spring's limit exceeds it (dt_safety = 1
    gives two discs omega dt = 1.155: unstable for e < 0.1).

    History per contact: none.  Contact duration: pi / sqrt(K_n/m_eff * (1 - zeta^2)).
    """

    rebound_parameter = "e"  # set from CRd, CRs as e = sqrt(CR): from_rebound

    def __init__(self, e: float = 0.5) -> None:
        self.e = require_in_range("e", e, 0.0, 1.0, low_inclusive=False)
        log_e = math.log(self.e)
        self.damping_ratio = -log_e / math.sqrt(math.pi**2 + log_e**2)

    def get_params(self) -> dict[str, object]:
        return {"e": self.e}

    @classmethod
    def from_rebound(cls, CR: float, **parameters: object) -> LinearDashpot:
        """The dashpot whose impact returns (V_f/V_i)^2 = CR: e = sqrt(CR)."""
        return cls(e=math.sqrt(require_in_range("CR", CR, 0.0, 1.0, low_inclusive=False)), **parameters)

    def normal_force(self, batch: ContactBatch, history: History) -> tuple[np.ndarray, History]:
        c_n = 2.0 * self.damping_ratio * np.sqrt(batch.effective_mass * batch.kn)
        return batch.kn * batch.overlap + c_n * batch.normal_rate, history

    def stored_energy(self, batch: ContactBatch, normal_force: np.ndarray, history: History) -> np.ndarray:
        # only the spring stores energy: K_n U^2 / 2
        return 0.5 * batch.kn * batch.overlap * batch.overlap

    def expected_energy_ratio(self) -> float:
        return self.e**2

    def scalar_twin(self) -> tuple[Callable[..., tuple[float, float]], tuple[float]]:
        return linear_dashpot_contact, (self.damping_ratio,)


def linear_dashpot_contact(damping_ratio: float, overlap: float, overlap_increment: float, normal_rate: float,
                           kn: float, effective_mass: float, dt: float) -> tuple[float, float]:
    """One contact of :meth:`LinearDashpot.normal_force`, for the compiled engine (same equation).

    No history.  Returns (F_n [N], stored energy [J]).
    """
    c_n = 2.0 * damping_ratio * math.sqrt(effective_mass * kn)
    return kn * overlap + c_n * normal_rate, 0.5 * kn * overlap * overlap
