"""One normal impact: the energy ratio CR = (V_f/V_i)^2 (eq 10) and the contact duration.

Tolerances: at the automatic time step (about 30 steps per loading half-period) the hysteretic
laws' turning point is resolved inside the step, leaving a second-order error (< 1 % measured);
we allow 3 %.  The linear dashpot's force jumps at the first touch, an O(dt) error
in the impulse, so its check uses dt_safety = 0.01 (about 300 steps per contact).
"""

import math

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from contact_laws import HystereticCR, LinearDashpot, LinearElastic, WaltonBraun
from pydem_edu.errors import AccuracyWarning, PreflightError
from pydem_edu.measure import normal_impact

CR = st.floats(0.1, 1.0)
stiffness = st.floats(1e6, 1e9)
radius = st.floats(0.05, 1.0)
density = st.floats(500.0, 5000.0)
speed = st.floats(0.1, 20.0)


def small_overlap(kn: float, r: float, rho: float, v: float) -> bool:
    """Peak overlap v sqrt(m / K) below 10 % of the radius: the regime of rigid grains."""
    return v * math.sqrt(rho * math.pi * r * r / (0.5 * kn)) < 0.1 * r


@pytest.mark.parametrize("law_class", [HystereticCR, WaltonBraun])
@pytest.mark.parametrize("against_wall", [True, False], ids=["disc-wall", "disc-disc"])
@given(cr=CR, kn=stiffness, r=radius, rho=density, v=speed)
def test_energy_ratio_equals_cr(law_class, against_wall, cr, kn, r, rho, v):
    assume(small_overlap(kn, r, rho, v))
    result = normal_impact(law_class(CR=cr), speed=v, radius=r, density=rho, kn=kn, against_wall=against_wall)
    assert result.energy_ratio == pytest.approx(cr, rel=0.03)


@pytest.mark.parametrize("against_wall", [True, False], ids=["disc-wall", "disc-disc"])
@given(kn=stiffness, r=radius, v=speed)
def test_linear_elastic_returns_all_energy(against_wall, kn, r, v):
    assume(small_overlap(kn, r, 3283.0, v))
    result = normal_impact(LinearElastic(), speed=v, radius=r, kn=kn, against_wall=against_wall)
    assert result.energy_ratio == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize("against_wall", [True, False], ids=["disc-wall", "disc-disc"])
@given(e=st.floats(0.2, 1.0), kn=stiffness, v=speed)
def test_linear_dashpot_gives_e_squared(against_wall, e, kn, v):
    assume(small_overlap(kn, 0.3, 3283.0, v))
    result = normal_impact(LinearDashpot(e=e), speed=v, kn=kn, against_wall=against_wall, dt_safety=0.01)
    assert result.energy_ratio == pytest.approx(e * e, rel=0.03)


def test_without_the_turning_point_correction_eq_9_misses_cr():
    """Without the turning-point correction eq 9 misses CR = 0.1 by more than 3 % at the automatic dt;
    with it, by less than 1 %.  The plain law's error is bounded by (1 - CR)(omega dt)^2 / CR, second
    order (contact_laws/testing.py), but where the turn falls inside a step decides how much of the
    bound it takes: measured +8.8 %, +0.1 %, +0.6 % at dt_safety 0.1, 0.05, 0.025."""
    plain = normal_impact(HystereticCR(CR=0.1, resolve_turning_point=False), against_wall=False)
    resolved = normal_impact(HystereticCR(CR=0.1), against_wall=False)
    assert abs(plain.energy_ratio / 0.1 - 1.0) > 0.03
    assert abs(resolved.energy_ratio / 0.1 - 1.0) < 0.01


@pytest.mark.parametrize("against_wall", [True, False], ids=["disc-wall", "disc-disc"])
@given(kn=stiffness, r=radius, v=speed)
def test_linear_contact_duration(against_wall, kn, r, v):
    assume(small_overlap(kn, r, 3283.0, v))
    result = normal_impact(LinearElastic(), speed=v, radius=r, kn=kn, against_wall=against_wall)
    expected = math.pi * math.sqrt(result.effective_mass / result.contact_stiffness)
    # start and end interpolated inside a step: error well below one step (T/30)
    assert result.duration == pytest.approx(expected, rel=0.01)


@pytest.mark.parametrize("against_wall", [True, False], ids=["disc-wall", "disc-disc"])
@given(cr=CR, kn=stiffness, v=speed)
def test_hysteretic_contact_duration(against_wall, cr, kn, v):
    assume(small_overlap(kn, 0.3, 3283.0, v))
    result = normal_impact(HystereticCR(CR=cr), speed=v, kn=kn, against_wall=against_wall)
    quarter = 0.5 * math.pi * math.sqrt(result.effective_mass / result.contact_stiffness)
    assert result.duration == pytest.approx(quarter * (1.0 + cr**-0.5), rel=0.02)


@pytest.mark.parametrize("against_wall", [True, False], ids=["disc-wall", "disc-disc"])
def test_a_coarse_impact_is_refused_unless_the_study_turns_the_refusal_off(against_wall):
    """dt_safety = 0.7 is pi sqrt(3) / (2 x 0.7) = 3.89 steps per contact, on a wall and head-on alike:
    the pre-flight refuses it (fewer than 6).  A study of the error at coarse steps (tutorial 3) passes
    min_steps_per_contact=0 through normal_impact to its Simulation and is still warned; the result
    carries the pre-flight's count."""
    with pytest.raises(PreflightError, match=r"3\.89 steps per contact"):
        normal_impact(LinearElastic(), against_wall=against_wall, dt_safety=0.7)
    with pytest.warns(AccuracyWarning, match=r"3\.89 steps per contact"):
        coarse = normal_impact(LinearElastic(), against_wall=against_wall, dt_safety=0.7, min_steps_per_contact=0.0)
    assert coarse.steps_per_contact == pytest.approx(math.pi * math.sqrt(3.0) / (2.0 * 0.7), rel=1e-9)
    assert coarse.steps_in_contact in (3, 4)
