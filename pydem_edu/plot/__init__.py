"""Figures (matplotlib; without a display, matplotlib draws with its Agg backend)."""

from pydem_edu.plot.snapshots import avalanche_figure, draw_discs, draw_walls

__all__ = ["avalanche_figure", "draw_discs", "draw_walls"]
