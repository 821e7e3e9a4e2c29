"""Snapshots of the discs over the wall profile, and the avalanche summary figure."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import EllipseCollection

from pydem_edu.walls import Wall


def draw_walls(ax: plt.Axes, walls: Sequence[Wall], **style: object) -> None:
    """Draw every wall as a line (segments) or a polyline (arcs)."""
    for wall in walls:
        points = wall.sample()
        ax.plot(points[:, 0], points[:, 1], **({"color": "0.2", "lw": 1.5} | style))


def draw_discs(ax: plt.Axes, centers: np.ndarray, radii: np.ndarray, values: np.ndarray | None = None,
               cmap: str = "viridis", vmin: float | None = None, vmax: float | None = None) -> EllipseCollection:
    """Discs drawn to scale (data units), coloured by ``values`` (e.g. speed)."""
    diameters = 2.0 * np.asarray(radii)
    collection = EllipseCollection(diameters, diameters, np.zeros_like(diameters), units="xy",
                                   offsets=centers, offset_transform=ax.transData, cmap=cmap,
                                   edgecolors="none")
    if values is not None:
        collection.set_array(np.asarray(values))
        collection.set_clim(vmin, vmax)
    ax.add_collection(collection)
    return collection


def avalanche_figure(times: Sequence[float], centers: Sequence[np.ndarray], speeds: Sequence[np.ndarray],
                     radii: np.ndarray, walls: Sequence[Wall], series: dict[str, np.ndarray],
                     title: str = "") -> plt.Figure:
    """Snapshots (top, coloured by speed [m/s]), front position and energy ledger against time.

    ``series`` holds arrays ``time``, ``front`` and any energy terms (``kinetic``,
    ``dissipated_normal``, ``dissipated_friction``, ...), all SI.
    """
    fig = plt.figure(figsize=(12, 8), layout="constrained")
    grid = fig.add_gridspec(2, 2, height_ratios=[1.3, 1.0])
    ax = fig.add_subplot(grid[0, :])
    vmax = max(float(np.max(s)) for s in speeds) or 1.0
    alphas = np.linspace(0.35, 1.0, len(times))
    collection = None
    for t, c, s, a in zip(times, centers, speeds, alphas, strict=True):
        collection = draw_discs(ax, c, radii, s, vmin=0.0, vmax=vmax)
        collection.set_alpha(a)
        top = c[np.argmax(c[:, 1])]
        ax.annotate(f"{t:.1f} s", top, textcoords="offset points", xytext=(0, 8), ha="center", fontsize=8)
    draw_walls(ax, walls)
    all_c = np.vstack(centers)
    pad = 3.0
    ax.set_xlim(all_c[:, 0].min() - pad, all_c[:, 0].max() + pad)
    ax.set_ylim(min(-1.0, all_c[:, 1].min() - pad), all_c[:, 1].max() + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title or "snapshots (colour: speed)")
    if collection is not None:
        fig.colorbar(collection, ax=ax, label="speed [m/s]", shrink=0.8)

    ax_front = fig.add_subplot(grid[1, 0])
    ax_front.plot(series["time"], series["front"], color="C3")
    ax_front.set_xlabel("time [s]")
    ax_front.set_ylabel("front position x [m]")
    ax_front.grid(alpha=0.3)

    ax_energy = fig.add_subplot(grid[1, 1])
    for key, label in (("kinetic", "kinetic"), ("dissipated_normal", "dissipated: normal (CR)"),
                       ("dissipated_friction", "dissipated: friction"), ("dissipated_damping", "dissipated: damping"),
                       ("residual", "balance residual")):
        if key in series and np.any(series[key] != 0.0):
            ax_energy.plot(series["time"], np.asarray(series[key]) / 1e6, label=label)
    ax_energy.set_xlabel("time [s]")
    ax_energy.set_ylabel("energy [MJ per m of thickness]")
    ax_energy.legend(fontsize=8)
    ax_energy.grid(alpha=0.3)
    return fig
