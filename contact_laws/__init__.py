"""Pluggable contact laws for pydem-edu: one law per file, each a function over arrays of contacts.

Normal laws: :class:`LinearElastic` (eq 4), :class:`HystereticCR` (eqs 8-9),
:class:`WaltonBraun`, :class:`LinearDashpot`.  Tangential laws: :class:`Coulomb` (eqs 5-6),
:class:`Frictionless`.  Bonds: :class:`Bond`.  Compose them with :class:`ContactModel`.  A law
of your own: a class and its one-contact function in a file, registered with :func:`register` and
loaded with :func:`load_law_file` (or an entry point); it runs compiled like these.
"""

from contact_laws.base import (
    ContactBatch,
    ContactLaw,
    NormalLaw,
    TangentialLaw,
    combined_friction,
    series_stiffness,
)
from contact_laws.bond import Bond, BondBatch
from contact_laws.coulomb import Coulomb
from contact_laws.frictionless import Frictionless
from contact_laws.hysteretic_cr import HystereticCR
from contact_laws.law_files import load_law_file
from contact_laws.linear_dashpot import LinearDashpot
from contact_laws.linear_elastic import LinearElastic
from contact_laws.model import ContactModel
from contact_laws.registry import available, get, make, register
from contact_laws.walton_braun import WaltonBraun

for _name, _law in {
    "linear_elastic": LinearElastic,
    "linear_dashpot": LinearDashpot,
    "hysteretic_cr": HystereticCR,
    "walton_braun": WaltonBraun,
    "coulomb": Coulomb,
    "frictionless": Frictionless,
    "bond": Bond,
}.items():
    register(_name, _law)

__all__ = [
    "Bond",
    "BondBatch",
    "ContactBatch",
    "ContactLaw",
    "ContactModel",
    "Coulomb",
    "Frictionless",
    "HystereticCR",
    "LinearDashpot",
    "LinearElastic",
    "NormalLaw",
    "TangentialLaw",
    "WaltonBraun",
    "available",
    "combined_friction",
    "get",
    "load_law_file",
    "make",
    "register",
    "series_stiffness",
]
