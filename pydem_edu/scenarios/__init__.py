"""Ready-made set-ups built from the public API only, as a user would write them."""

from pydem_edu.scenarios.column_collapse import column_collapse
from pydem_edu.scenarios.small_avalanche import at_rest, small_avalanche

__all__ = ["at_rest", "column_collapse", "small_avalanche"]
