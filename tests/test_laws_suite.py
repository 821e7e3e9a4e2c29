"""check_contact_law on every built-in law over its parameter range, and the registry with a third-party entry point.

Normal laws run at e (LinearDashpot) and CR (HystereticCR, WaltonBraun) across (0, 1], the range
their docstrings allow, from strongly dissipative to elastic; tangential laws at friction angles
across the materials' [0, 90) deg.  The suite's restitution bound is ``tolerance`` plus the
first-order discretization allowance it derives from dt (contact_laws.testing.restitution_allowance).
"""

import math
import sys
import textwrap

import numpy as np
import pytest

import contact_laws
from contact_laws import Coulomb, HystereticCR, LinearDashpot, LinearElastic, WaltonBraun, registry
from contact_laws.base import ContactBatch, NormalLaw
from contact_laws.testing import REFINEMENT, check_contact_law, restitution_allowance
from pydem_edu.measure.impacts import normal_impact

from .helpers import registered_normal_laws, registered_tangential_laws

RESTITUTIONS = (0.1, 0.2, 0.5, 0.9, 1.0)  # e or CR in (0, 1]: 0.1 strongly dissipative ... 1 elastic
FRICTION_DEG = (None, 0.0, 10.0, 25.0, 45.0, 80.0)  # phi_m [deg]; None: the suite's random [0, 45]
#: every registered normal law (the registry, not a list: tests/helpers.py) at CR = (V_f/V_i)^2 across
#: RESTITUTIONS (NormalLaw.from_rebound), or with its defaults where it has no rebound; and the
#: dashpot down to e = 0.1 (CR = 0.01), its most dissipative case
NORMAL_LAWS = [*registered_normal_laws(RESTITUTIONS), LinearDashpot(0.1), LinearDashpot(0.2)]
# omega dt = sqrt(K_n/m_eff) dt of the suite's disc-disc impacts at the automatic step: dt = 0.1 x
# 2/omega_max with omega_max = sqrt(3) omega (pydem_edu.timestep: a disc's w = 3/m); disc-wall
# impacts have 0.2/sqrt(6), less.  Checked against the engine in the test that uses it.
SUITE_OMEGA_DT = 0.2 / math.sqrt(3.0)


@pytest.mark.parametrize("law", NORMAL_LAWS, ids=repr)
def test_normal_laws_pass_the_suite(law):
    check_contact_law(law)


@pytest.mark.parametrize("cr", RESTITUTIONS)
def test_plain_eqs_8_9_pass_the_suite_within_their_turning_point_error(cr):
    """Without the turning-point resolution eqs 8-9 overshoot (V_f/V_i)^2 by up to
    (1 - CR) (omega dt)^2 / CR (derived in HystereticCR's docstring; 12 % at CR = 0.1 at the
    suite's step), an error of the time step that the suite's allowance does not model: it is
    added to the tolerance here, with the suite's 3 % for the rest."""
    law = HystereticCR(cr, resolve_turning_point=False)
    impact = normal_impact(law, against_wall=False)
    assert math.sqrt(impact.contact_stiffness / impact.effective_mass) * impact.dt == pytest.approx(SUITE_OMEGA_DT)
    turning_point_error = (1.0 - cr) * SUITE_OMEGA_DT**2 / cr
    check_contact_law(law, tolerance=0.03 + turning_point_error)


@pytest.mark.parametrize("friction_deg", FRICTION_DEG, ids=lambda deg: "random" if deg is None else f"{deg:g}deg")
@pytest.mark.parametrize("law", [*registered_tangential_laws(), Coulomb(Rs=500.0)], ids=repr)
def test_tangential_laws_pass_the_suite(law, friction_deg):
    check_contact_law(law, friction_deg=friction_deg)


@pytest.mark.parametrize("e", RESTITUTIONS)
def test_dashpot_allowance_is_its_first_order_error(e):
    """For F_n = K_n U_n + c_n dU_n/dt the allowance is 4 zeta omega dt (the force jumps at touch and
    separation) + pi zeta^2 omega dt / (1 - zeta^2)^(3/2) (the half-step lag of the rate)."""
    law = LinearDashpot(e)
    zeta, mass, stiffness, dt = law.damping_ratio, 928.0, 7.5e7, 2e-4
    omega_dt = math.sqrt(stiffness / mass) * dt
    expected = 4.0 * zeta * omega_dt + math.pi * zeta**2 * omega_dt / (1.0 - zeta**2) ** 1.5
    # abs: the probe touches at 1e-9 of the peak overlap, so the spring adds 1e-9 omega dt
    assert restitution_allowance(law, 2.0, e * e, mass, stiffness, dt) == pytest.approx(expected, rel=1e-6, abs=1e-8)


@pytest.mark.parametrize("law", [LinearElastic(), HystereticCR(0.2), WaltonBraun(0.2)], ids=repr)
def test_no_allowance_for_laws_without_a_jump_or_a_rate(law):
    # 1e-8: the spring's share at the probe's touch (1e-9 omega dt), nothing first-order
    assert restitution_allowance(law, 2.0, law.expected_energy_ratio(), 928.0, 7.5e7, 2e-4) < 1e-8


class MiscalibratedDashpot(LinearDashpot):
    """A broken law: its damping ratio is 5 % above the one that gives e (e = 0.5 returns 0.232, not 0.25)."""

    def __init__(self, e: float = 0.5) -> None:
        super().__init__(e)
        self.damping_ratio *= 1.05


def test_suite_catches_a_law_error_inside_the_automatic_steps_allowance():
    """-7 % hides in the first-order allowance at the automatic dt (8-12 %), not at dt/8 (1-1.5 %)."""
    with pytest.raises(AssertionError) as caught:
        check_contact_law(MiscalibratedDashpot())
    failures = [line for line in str(caught.value).splitlines() if line.startswith("  - ")]
    assert failures and all(f"at dt/{REFINEMENT}" in line for line in failures)


class EnergyMaker(NormalLaw):
    """A broken law: it pushes harder on the way out than on the way in."""

    def normal_force(self, batch: ContactBatch, history):
        return batch.kn * batch.overlap * np.where(batch.normal_rate < 0, 1.5, 1.0), history

    def stored_energy(self, batch, normal_force, history):
        return 0.5 * batch.kn * batch.overlap**2


class CrossTalk(NormalLaw):
    """A broken law: each contact's force depends on the others in the batch."""

    def normal_force(self, batch, history):
        return batch.kn * batch.overlap + 1e6 * np.sum(batch.overlap), history

    def stored_energy(self, batch, normal_force, history):
        return 0.5 * batch.kn * batch.overlap**2


def test_suite_catches_a_law_that_creates_energy():
    with pytest.raises(AssertionError, match="creates energy"):
        check_contact_law(EnergyMaker())


def test_suite_catches_contacts_that_interact():
    with pytest.raises(AssertionError, match="contacts interact"):
        check_contact_law(CrossTalk())


def test_builtin_names_and_close_match():
    assert {"hysteretic_cr", "walton_braun", "linear_dashpot", "linear_elastic", "coulomb"} <= set(contact_laws.available())
    assert contact_laws.make("hysteretic_cr", CR=0.3).CR == 0.3
    with pytest.raises(KeyError, match="Did you mean 'walton_braun'"):
        contact_laws.get("walton_brawn")


def test_third_party_law_found_through_entry_point(tmp_path, monkeypatch):
    """A package installed beside pydem-edu declares its law in the entry-point group."""
    (tmp_path / "my_laws.py").write_text(textwrap.dedent('''
        from contact_laws import LinearElastic
        class Stiffer(LinearElastic):
            """F = 2 K_n U."""
            def normal_force(self, batch, history):
                return 2.0 * batch.kn * batch.overlap, history
    '''))
    dist = tmp_path / "my_laws-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: my-laws\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(f"[{registry.ENTRY_POINT_GROUP}]\nstiffer = my_laws:Stiffer\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(registry, "_entry_points_loaded", False)
    monkeypatch.setattr(registry, "_registry", dict(registry._registry))
    assert "stiffer" in contact_laws.available()
    law = contact_laws.make("stiffer")
    check_contact_law(law)
    sys.modules.pop("my_laws", None)
