"""A scenario's normal law, chosen by name from the registry: built-in, from an installed package, or loaded from a file.

The scenarios (avalanche, profile, chute, repose) name their normal law (``normal_law``) as the
registry knows it (``pydem-edu laws`` lists them) and give its parameters as a table
(``law_parameters``); the coefficients of rebound of the paper (CRd between particles, CRs with
the substratum) set the law's own rebound parameter through
:meth:`contact_laws.base.NormalLaw.from_rebound`.  There is no list of laws here: a law a user
registers (``contact_laws.register``, an entry point, or ``pydem-edu --law-file``) is accepted
like a built-in.
"""

from __future__ import annotations

import difflib
import inspect
from collections.abc import Mapping

from contact_laws import registry
from contact_laws.base import NormalLaw
from pydem_edu.errors import InputError, UnknownNameError


def normal_law_names() -> list[str]:
    """The registered normal laws, by name."""
    return [name for name in registry.available() if issubclass(registry.get(name), NormalLaw)]


def normal_law_class(name: str) -> type[NormalLaw]:
    """The registered normal law ``name``; an InputError (a value out of its choices, as for every
    scenario field) names the close matches and the choices."""
    names = normal_law_names()
    if not isinstance(name, str) or name not in names:
        close = difflib.get_close_matches(str(name), names, n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        raise InputError(f"normal_law = {name!r} is not a registered normal law.{hint} Registered: "
                               f"{', '.join(names)} (a law of your own: register it, or pass its file with "
                               "pydem-edu --law-file)")
    return registry.get(name)


def make_normal_law(name: str, rebound: float, parameters: Mapping[str, object], rebound_name: str) -> NormalLaw:
    """The law ``name`` with coefficient of rebound ``rebound`` (the scenario's ``rebound_name``: CRd
    or CRs) and the other ``parameters``; InputError naming the law and the parameter on a bad one."""
    law = normal_law_class(name)
    rebound_parameter = law.rebound_parameter
    if rebound_parameter is not None and rebound_parameter in parameters:
        raise InputError(f"law_parameters sets {rebound_parameter!r}, which {rebound_name} sets for {name}: "
                         f"give it as {rebound_name}")
    try:
        return law.from_rebound(rebound, **parameters)
    except TypeError as error:  # an unknown keyword of the law's constructor
        accepted = [p for p in inspect.signature(law).parameters if p not in (rebound_parameter, "self")]
        unknown = [p for p in parameters if p not in accepted]
        close = difflib.get_close_matches(unknown[0], accepted, n=1) if unknown else []
        hint = f" Did you mean {close[0]!r}?" if close else ""
        raise UnknownNameError(f"law_parameters: {name} takes no parameter {unknown[0] if unknown else ''!r}.{hint} "
                               f"Its parameters: {', '.join(accepted) or 'none'} ({error})") from None
    except InputError as error:
        raise type(error)(f"{name} ({rebound_name} = {rebound!r}): {error}") from None


def check_law_parameters(parameters: object) -> dict[str, float | bool]:
    """``parameters`` as a dict of name -> number or bool (a TOML table), else InputError."""
    if not isinstance(parameters, Mapping):
        raise InputError(f"law_parameters = {parameters!r} must be a table of the law's parameters "
                         "(in a file: law_parameters = {{ name = value }})")
    for key, value in parameters.items():
        if not isinstance(key, str) or not isinstance(value, int | float | bool):
            raise InputError(f"law_parameters: {key!r} = {value!r}; each parameter is a number or true/false")
    return dict(parameters)
