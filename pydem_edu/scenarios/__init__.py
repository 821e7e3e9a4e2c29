"""Ready-made set-ups built from the public API only, as a user would write them."""

from pydem_edu.scenarios.banton2009 import TABLE2, Section3Geometry, Table2Model, preset
from pydem_edu.scenarios.column_collapse import column_collapse
from pydem_edu.scenarios.small_avalanche import at_rest, follow_to_rest, small_avalanche

__all__ = ["TABLE2", "Section3Geometry", "Table2Model", "at_rest", "column_collapse", "follow_to_rest", "preset",
           "small_avalanche"]
