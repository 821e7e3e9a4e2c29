"""Set-ups: *what* is simulated, as values built from the public API only, as a user would write them.

A set-up goes here; the code that runs one goes in :mod:`pydem_edu.runs`.  Each kind of scenario
(``kinds``: avalanche, profile, chute, heap) is a frozen dataclass with presets, a TOML file
round trip (``files``) and validation, and the functions that build and prepare it: pack
(REDF), build the simulation with its walls, settle (``preparation.settle``).  ``banton2009``
holds the paper's Table 2 and Figure 2; ``avalanche`` the section 3 procedure on any site,
``profile`` the same on your own slope; ``chute`` and ``repose`` section 4; ``column_collapse``
the benchmark; ``small_avalanche`` the demo.  docs/scenarios.md: how to add a kind of your own.
"""

from pydem_edu.scenarios.banton2009 import TABLE2, Section3Geometry, Table2Model, preset
from pydem_edu.scenarios.column_collapse import column_collapse
from pydem_edu.scenarios.small_avalanche import at_rest, follow_to_rest, small_avalanche

__all__ = ["TABLE2", "Section3Geometry", "Table2Model", "at_rest", "column_collapse", "follow_to_rest", "preset",
           "small_avalanche"]
