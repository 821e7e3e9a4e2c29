"""A value the user got wrong is an InputError; a ValueError that is not one is a bug.

:class:`~pydem_edu.errors.InputError` is a ValueError (callers that catch ValueError keep working)
and a PydemError (the command line prints it as one line).  These tests pin down that the checks
of the user's input raise it, not a bare ValueError: the command line no longer catches those
(tests/test_cli_errors.py, "a bug is not an input error").
"""

from __future__ import annotations

import math
import typing
from dataclasses import fields, replace

import pytest
from hypothesis import given
from hypothesis import strategies as st

import contact_laws.base
from contact_laws import ContactModel, Coulomb, HystereticCR, LinearDashpot, WaltonBraun
from pydem_edu import validation
from pydem_edu.errors import InputError, InputFileError, PreflightError, PydemError, UnknownNameError
from pydem_edu.scenarios.avalanche import AvalancheScenario
from pydem_edu.scenarios.chute import ChuteScenario
from pydem_edu.scenarios.profile import ProfileScenario
from pydem_edu.scenarios.repose import ReposeScenario


# ---------------------------------------------------------------- the hierarchy
@pytest.mark.parametrize("error", [InputError, InputFileError, PreflightError])
def test_input_errors_are_value_errors_and_pydem_errors(error):
    assert issubclass(error, InputError) and issubclass(error, ValueError) and issubclass(error, PydemError)


def test_an_unknown_name_is_a_pydem_error_and_a_key_error_not_an_input_error():
    assert issubclass(UnknownNameError, PydemError) and issubclass(UnknownNameError, KeyError)
    assert not issubclass(UnknownNameError, InputError)


# ---------------------------------------------------------------- the require_* helpers
@pytest.mark.parametrize("check, words", [
    (lambda: validation.require_in_range("phi_m", 95.0, 0.0, 90.0, high_inclusive=False, unit="deg"),
     ["phi_m = 95.0 deg", "[0, 90) deg"]),
    (lambda: validation.require_in_range("CR", 0.0, 0.0, 1.0, low_inclusive=False), ["CR = 0.0", "(0, 1]"]),
    (lambda: validation.require_in_range("chi", math.nan, 0.0, 1.0), ["chi = nan", "[0, 1]"]),
    (lambda: contact_laws.base.require_in_range("e", 1.5, 0.0, 1.0), ["e = 1.5", "[0, 1]"]),
    (lambda: validation.require_positive("kn", -1.0, "N/m"), ["kn = -1.0 N/m", "(0, inf) N/m"]),
    (lambda: validation.require_positive("dt", math.inf, "s"), ["dt = inf s", "(0, inf) s"]),
    (lambda: validation.require_count("workers", 0), ["workers = 0", "integer >= 1"]),
    (lambda: validation.require_count("seeds", 2.0, minimum=1), ["seeds = 2.0", "integer >= 1"]),
    (lambda: validation.require_count("workers", True), ["workers = True", "integer >= 1"]),
    (lambda: validation.require_count("steps", 3, minimum=5), ["steps = 3", "integer >= 5"]),
    (lambda: validation.require_vector("gravity", (0.0,)), ["gravity", "2 finite numbers", "(0.0,)"]),
    (lambda: validation.require_vector("gravity", (0.0, math.nan)), ["gravity", "2 finite numbers", "nan"]),
    (lambda: validation.require_vector("gravity", ("down", 9.81)), ["gravity", "2 finite numbers", "'down'"]),
])
def test_the_require_helpers_raise_input_error_naming_parameter_value_and_range(check, words):
    with pytest.raises(InputError) as error:
        check()
    for word in words:
        assert word in str(error.value)


def test_the_require_helpers_return_the_value_when_it_is_allowed():
    assert validation.require_in_range("phi_m", 25, 0.0, 90.0) == 25.0
    assert validation.require_positive("kn", 1.5e8) == 1.5e8
    assert validation.require_count("workers", 2) == 2
    assert list(validation.require_vector("gravity", (0, -9.81))) == [0.0, -9.81]


@pytest.mark.parametrize("make", [
    lambda: HystereticCR(CR=1.2),
    lambda: WaltonBraun(CR=0.0),
    lambda: LinearDashpot(e=-0.5),
    lambda: Coulomb(Rs=-1.0),
    lambda: ContactModel(HystereticCR(0.5), slip_limit_force="plastic"),
])
def test_a_contact_law_parameter_out_of_range_is_an_input_error(make):
    with pytest.raises(InputError):
        make()


# ---------------------------------------------------------------- every scenario field
SCENARIOS = (AvalancheScenario, ChuteScenario, ReposeScenario, ProfileScenario)


def _default(cls: type):
    """A valid scenario of the class: its defaults (a profile has none: the shipped valley example)."""
    return ProfileScenario.from_preset("profile-valley") if cls is ProfileScenario else cls()

def _value_type(cls: type, name: str) -> type:
    hint = typing.get_type_hints(cls)[name]
    if typing.get_origin(hint) is tuple:  # a list of numbers or rows: itself
        return hint
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    return args[0] if args else hint


def _bad_values(cls: type, name: str) -> list[object]:
    """Values no field of this type accepts: every float field of a scenario is a positive quantity,
    an angle in [0, 90) or a fraction, so negative, NaN and infinite values are all out of range."""
    kind = _value_type(cls, name)
    if kind is float:
        return [-1.0, math.nan, math.inf]
    if kind is int:
        return [0.5]  # a count or a seed: an integer
    return ["no-such-choice"]  # a choice among names (a material, a law, a particle type)


def _cases():
    for cls in SCENARIOS:
        for f in fields(cls):
            if f.name == "name":  # any string
                continue
            for value in _bad_values(cls, f.name):
                yield pytest.param(cls, f.name, value, id=f"{cls.__name__}.{f.name}={value!r}")


@pytest.mark.parametrize("cls, name, value", list(_cases()))
def test_every_scenario_field_out_of_range_is_an_input_error_naming_it(cls, name, value):
    with pytest.raises(InputError) as error:
        replace(_default(cls), **{name: value})
    assert name in str(error.value)


def _float_fields(cls: type) -> list[str]:
    return [f.name for f in fields(cls) if _value_type(cls, f.name) is float]


@pytest.mark.parametrize("cls", SCENARIOS, ids=lambda cls: cls.__name__)
@given(data=st.data())
def test_a_scenario_accepts_a_number_or_refuses_it_with_an_input_error(cls, data):
    """Any float in any float field (NaN, infinities, huge, tiny, negative): the scenario is built,
    or refused with an InputError (or PreflightError, one); never a bare ValueError, nor anything else."""
    name = data.draw(st.sampled_from(_float_fields(cls)), label="field")
    value = data.draw(st.floats(allow_nan=True, allow_infinity=True), label="value")
    try:
        scenario = replace(_default(cls), **{name: value})
    except InputError:
        return
    assert getattr(scenario, name) == value


def test_a_stiffness_whose_square_underflows_is_refused_not_divided_by():
    """Hypothesis found it (ChuteScenario, kn = 8.17e-199 N/m): K_n in series, k^2 / 2k, underflowed to 0
    and the pre-flight divided by it (ZeroDivisionError); it is now a PreflightError naming K_n."""
    from pydem_edu.errors import PreflightError
    from pydem_edu.scenarios.chute import ChuteScenario

    with pytest.raises(PreflightError, match=r"contact stiffness in series K_n = 0.0 N/m"):
        replace(_default(ChuteScenario), kn=8.169806381398927e-199)


@pytest.mark.parametrize("cls", SCENARIOS, ids=lambda cls: cls.__name__)
def test_a_huge_particle_scale_is_refused_by_name_not_by_an_overflow(cls):
    """The example hypothesis found: particle_scale = 1e154 overflowed the largest grain's mass
    (an OverflowError); a scale is refused above 1000 with the parameter's name."""
    if "particle_scale" not in _float_fields(cls):
        pytest.skip("no particle_scale")
    with pytest.raises(InputError, match="particle_scale"):
        replace(_default(cls), particle_scale=1.031369840764815e154)


@pytest.mark.parametrize("cls", [AvalancheScenario, ProfileScenario], ids=lambda cls: cls.__name__)
@pytest.mark.parametrize("name", ["kn", "kn_bed"])
@pytest.mark.parametrize("value", [2.2250738585072014e-308, 5e-324])
def test_a_stiffness_near_zero_is_refused_by_the_preflight_not_by_a_division(cls, name, value):
    """The example hypothesis found: kn = 2.2250738585072014e-308 made eq 1's k_i k_j / (k_i + k_j)
    underflow to 0 in the scenario's self-weight check (a ZeroDivisionError); it is too soft, and is
    refused as such, with the stiffness named."""
    with pytest.raises(PreflightError, match=f"{name} = .*too soft") as error:
        replace(_default(cls), **{name: value})
    assert "nan" not in str(error.value)


@pytest.mark.parametrize("value", [1e308, 1.7976931348623157e308])
def test_a_huge_stiffness_passes_the_self_weight_check(value):
    """k_i k_j overflows for such a k; the self-weight check must still see a stiff grain."""
    assert replace(_default(AvalancheScenario), kn=value, kn_bed=value).kn == value
