"""Figures (matplotlib, Agg backend when there is no display)."""

from pydem_edu.plot.snapshots import avalanche_figure, draw_discs, draw_walls

__all__ = ["avalanche_figure", "draw_discs", "draw_walls"]
