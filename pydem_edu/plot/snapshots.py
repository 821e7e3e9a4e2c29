"""Snapshots of the discs over the wall profile, and the avalanche summary figure."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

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
    """Four snapshots coloured by speed [m/s], then the front position and the energy ledger in time.

    ``times``, ``centers`` and ``speeds`` give the snapshots (the first four are drawn);
    ``series`` holds arrays ``time``, ``front`` and any energy terms (``kinetic``,
    ``dissipated_normal``, ``dissipated_friction``, ...), all SI.
    """
    fig = plt.figure(figsize=(13, 10), layout="constrained")
    grid = fig.add_gridspec(3, 2, height_ratios=[1.0, 1.0, 1.1])
    vmax = max(float(np.max(s)) for s in speeds[:4]) or 1.0
    all_c = np.vstack(centers)
    pad = 3.0
    xlim = (all_c[:, 0].min() - pad, all_c[:, 0].max() + pad)
    ylim = (min(-1.0, all_c[:, 1].min() - pad), all_c[:, 1].max() + pad)
    collection = None
    snapshot_axes = []
    for k, (t, c, s) in enumerate(zip(times[:4], centers[:4], speeds[:4], strict=False)):
        ax = fig.add_subplot(grid[k // 2, k % 2])
        snapshot_axes.append(ax)
        draw_walls(ax, walls)
        collection = draw_discs(ax, c, radii, s, vmin=0.0, vmax=vmax)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal")
        ax.set_title(f"t = {t:.1f} s", fontsize=10)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    if collection is not None:
        fig.colorbar(collection, ax=snapshot_axes, label="speed [m/s]", shrink=0.7)
    if title:
        fig.suptitle(title)

    ax_front = fig.add_subplot(grid[2, 0])
    ax_front.plot(series["time"], series["front"], color="C3")
    ax_front.set_xlabel("time [s]")
    ax_front.set_ylabel("front position x [m]")
    ax_front.grid(alpha=0.3)

    ax_energy = fig.add_subplot(grid[2, 1])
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


def save_figure(figure: plt.Figure, path: str | Path, dpi: int = 110) -> None:
    """Write ``figure`` to ``path`` (atomically: :func:`~pydem_edu.io.files.atomic_output`) and close it
    (a long run or a sweep worker draws many)."""
    from pydem_edu.io.files import atomic_output

    try:
        with atomic_output(path) as temporary:
            figure.savefig(temporary, dpi=dpi)
    finally:
        plt.close(figure)
