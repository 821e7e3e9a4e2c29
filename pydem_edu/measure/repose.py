"""The angle of repose of a pile, from its free surface (paper section 4.2).

Definition (choices marked *, docs/section4.md):

1. Surface*: the particles are binned in columns of width ``bin_width`` along x; the surface of a
   column is the highest top (y + r) of its particles.
2. Height: h = highest surface - ``base``.  The flanks are the columns on each side of the highest
   one, out to the first gap wider than ``max_gap``* along x (a particle that bounced away from the
   toe is not part of the heap).
3. Fit*: on each flank, a least-squares straight line through the surface points whose height
   above the base lies between ``fit_range[0]`` h and ``fit_range[1]`` h (the rounded crest and the
   toe are left out); the flank angle is atan of its slope.
4. The repose angle is the mean of the two flank angles (or of the one flank named: the wedge
   left behind a gate has one free flank); both are reported.

Lengths in m, angles in degrees.
"""

from __future__ import annotations

import math

import numpy as np

from pydem_edu.errors import InputError


def surface_profile(centres: np.ndarray, radii: np.ndarray, bin_width: float) -> tuple[np.ndarray, np.ndarray]:
    """(x of each non-empty column centre, its surface height) for columns of ``bin_width`` [m]."""
    centres = np.asarray(centres, dtype=float)
    radii = np.asarray(radii, dtype=float)
    if bin_width <= 0:
        raise InputError(f"bin_width = {bin_width!r} m must be > 0")
    if len(centres) == 0:
        raise InputError("surface_profile needs at least one particle")
    column = np.floor((centres[:, 0] - centres[:, 0].min()) / bin_width).astype(int)
    top = np.full(column.max() + 1, -np.inf)
    np.maximum.at(top, column, centres[:, 1] + radii)
    filled = np.isfinite(top)
    x = centres[:, 0].min() + (np.arange(len(top)) + 0.5) * bin_width
    return x[filled], top[filled]


def _flank(x: np.ndarray, top: np.ndarray, peak: int, step: int, base: float, height: float,
           fit_range: tuple[float, float], max_gap: float) -> dict | None:
    rows = [peak]
    k = peak + step
    while 0 <= k < len(x) and abs(x[k] - x[rows[-1]]) <= max_gap:  # the heap ends at the first wide gap
        rows.append(k)
        k += step
    rows = np.asarray(rows)
    level = (top[rows] - base) / height
    use = rows[(level >= fit_range[0]) & (level <= fit_range[1])]
    if len(use) < 3:
        return None
    slope, intercept = np.polyfit(x[use], top[use], 1)
    angle = math.degrees(math.atan(-step * slope))
    return {"angle_deg": angle, "slope": float(slope), "intercept": float(intercept), "points": len(use),
            "x_range": [float(x[use].min()), float(x[use].max())]}


def repose_angle(centres: np.ndarray, radii: np.ndarray, base: float, bin_width: float,
                 fit_range: tuple[float, float] = (0.15, 0.85), max_gap: float | None = None,
                 flanks: tuple[str, ...] = ("left", "right")) -> dict:
    """The repose angle of the pile of discs (``centres``, ``radii``) on a base at y = ``base``.

    Returns {"angle_deg" (mean of the flanks that could be fitted), "left", "right" (each
    {"angle_deg", "slope", "intercept", "points", "x_range"} or None), "height_m",
    "surface": {"x", "top"}}.  The flank angle is positive when the surface falls away from the
    crest.  ``max_gap`` (default 3 bin widths) is the widest empty stretch within the heap.
    ``flanks``: the flanks whose mean is the angle (("right",) for a wedge against a wall on its left).
    """
    if not 0.0 <= fit_range[0] < fit_range[1] <= 1.0:
        raise InputError(f"fit_range = {fit_range!r} must satisfy 0 <= low < high <= 1")
    if not flanks or any(f not in ("left", "right") for f in flanks):
        raise InputError(f"flanks = {flanks!r} must name 'left', 'right' or both")
    x, top = surface_profile(centres, radii, bin_width)
    max_gap = 3.0 * bin_width if max_gap is None else max_gap
    peak = int(np.argmax(top))
    height = float(top[peak] - base)
    if height <= 0:
        raise InputError(f"the pile's top {top[peak]:.4g} m is not above the base {base:.4g} m")
    left = _flank(x, top, peak, -1, base, height, fit_range, max_gap)
    right = _flank(x, top, peak, +1, base, height, fit_range, max_gap)
    fitted = {"left": left, "right": right}
    angles = [fitted[name]["angle_deg"] for name in flanks if fitted[name] is not None]
    if not angles:
        raise InputError(f"no flank of the pile named in flanks = {flanks!r} has three surface points in the fit "
                         "range: the pile is too small for this bin_width")
    return {"angle_deg": float(np.mean(angles)), "left": left, "right": right, "height_m": height,
            "surface": {"x": x.tolist(), "top": top.tolist()}}
