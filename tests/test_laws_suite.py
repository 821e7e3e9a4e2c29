"""check_contact_law on every built-in law, and the registry with a third-party entry point."""

import sys
import textwrap

import numpy as np
import pytest

import contact_laws
from contact_laws import Coulomb, Frictionless, HystereticCR, LinearDashpot, LinearElastic, WaltonBraun, registry
from contact_laws.base import ContactBatch, NormalLaw
from contact_laws.testing import check_contact_law


@pytest.mark.parametrize("law", [LinearElastic(), HystereticCR(0.1), HystereticCR(0.7), WaltonBraun(0.2),
                                 LinearDashpot(0.9), Coulomb(), Coulomb(Rs=500.0), Frictionless()], ids=repr)
def test_builtin_laws_pass_the_suite(law):
    check_contact_law(law)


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
