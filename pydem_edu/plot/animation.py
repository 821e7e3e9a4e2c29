"""An animation of a run: discs coloured by speed over the walls, one frame per recorded snapshot.

Written as MP4 when ffmpeg is available to matplotlib, else as an animated GIF (Pillow, which
matplotlib already depends on).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib import animation

from pydem_edu.errors import InputError
from pydem_edu.io.files import atomic_output
from pydem_edu.plot.snapshots import draw_discs, draw_walls
from pydem_edu.walls import Wall


def write_animation(path_stem: str | Path, times: Sequence[float], centres: Sequence[np.ndarray], radii: np.ndarray,
                    speeds: Sequence[np.ndarray], walls: Sequence[Wall], title: str = "", fps: int = 8,
                    xlim: tuple[float, float] | None = None, ylim: tuple[float, float] | None = None) -> Path:
    """Write ``path_stem``.mp4 (ffmpeg) or ``path_stem``.gif; returns the path written."""
    if not len(times):
        raise InputError("write_animation needs at least one frame")
    figure, ax = plt.subplots(figsize=(10, 4.2))
    draw_walls(ax, walls)
    vmax = max(1.0, float(max(np.max(s) for s in speeds)))
    discs = draw_discs(ax, centres[0], radii, speeds[0], vmin=0.0, vmax=vmax)
    figure.colorbar(discs, ax=ax, label="speed [m/s]", shrink=0.8)
    if xlim is None:
        every = np.vstack(centres)
        xlim = (float(every[:, 0].min()) - 20.0, float(every[:, 0].max()) + 20.0)
    ax.set_xlim(*xlim)
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    label = ax.set_title("")

    def show(k: int):
        discs.set_offsets(centres[k])
        discs.set_array(np.asarray(speeds[k]))
        label.set_text(f"{title}  t = {times[k]:.1f} s")
        return discs, label

    movie = animation.FuncAnimation(figure, show, frames=len(times), blit=False)
    stem = Path(path_stem)
    ffmpeg = animation.writers.is_available("ffmpeg")
    path, other = (stem.with_suffix(".mp4"), stem.with_suffix(".gif")) if ffmpeg else \
        (stem.with_suffix(".gif"), stem.with_suffix(".mp4"))
    writer = animation.FFMpegWriter(fps=fps) if ffmpeg else animation.PillowWriter(fps=fps)
    try:
        with atomic_output(path) as temporary:
            movie.save(str(temporary), writer=writer, dpi=100 if ffmpeg else 80)
    finally:
        plt.close(figure)
    other.unlink(missing_ok=True)  # an earlier run's, in the other format
    return path
