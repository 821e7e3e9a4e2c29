"""A topographic profile: the bed of your own slope, given as points, built as one-sided walls.

A profile is a list of points (x_i, y_i) [m] with x strictly increasing: a vertical section of a
slope as read off a map or a terrain model, the ground below the line and the air above it.
Walking from one point to the next, the air is on the left, so each straight piece is a
one-sided :class:`~pydem_edu.walls.Segment` (``side="left"``): no impact can push a grain through
the ground.  An inner point may carry a *fillet radius* r_i [m]: its corner is rounded by the
circular arc of that radius tangent to both neighbouring pieces (the paper's Figure 2 rounds its
45 deg slope into the horizontal plane with Rc = 45 m).  With d1 the unit direction into the point P,
d2 the one out of it, and theta the angle between them (the turn)::

    t  = r tan(theta / 2)        distance of each tangent point from P along its piece
    T1 = P - t d1,  T2 = P + t d2
    C  = T1 + s r n1             n1 = d1 turned 90 deg to the left; s = +1 where the profile
                                 turns left (a concave corner: a valley, a slope's foot),
                                 s = -1 where it turns right (a convex edge)

The arc is an :class:`~pydem_edu.walls.Arc` with its free side "inside" (concave) or "outside"
(convex).  Every joint between pieces is open, so the pieces joined smoothly (the fillets) or at
a convex corner form one *surface*: a grain's contact keeps its history (the hysteretic law's
loading force, the shear spring) as it passes from one piece to the next.  A sharp concave corner
(no fillet) stays two surfaces, and a grain in it touches both, as it would touch a real kink.

``TopographicProfile.from_rows`` takes the points as rows of two or three numbers (x, y[, r]);
``read_profile_csv`` reads them from a CSV file (columns x, y and an optional fillet_radius; a
header line is allowed).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pydem_edu.errors import InputError, InputFileError
from pydem_edu.materials import Material
from pydem_edu.walls import Arc, Segment, Wall

#: the largest angle [deg] between two neighbouring points of :meth:`TopographicProfile.surface` on an arc
SURFACE_STEP_DEG = 0.5


class TopographicProfile:
    """The points (n, 2) [m] of a profile, x strictly increasing, and a fillet radius [m] per point
    (0: a sharp corner; the two end points have none).  Checked at construction: every value
    finite, at least two points, x increasing, each fillet fitting between its neighbours."""

    def __init__(self, points: np.ndarray, fillet_radii: np.ndarray | None = None, where: str = "profile") -> None:
        points = np.array(points, dtype=float)
        if points.ndim != 2 or points.shape[1] != 2 or len(points) < 2:
            raise InputError(f"{where}: needs at least two points (x, y), got an array of shape {points.shape}")
        radii = np.zeros(len(points)) if fillet_radii is None else np.array(fillet_radii, dtype=float)
        if radii.shape != (len(points),):
            raise InputError(f"{where}: {radii.size} fillet radii for {len(points)} points")
        bad = np.flatnonzero(~np.isfinite(points).all(axis=1) | ~np.isfinite(radii))
        if bad.size:
            raise InputError(f"{where}: point {bad[0]} = {_row_text(points[bad[0]], radii[bad[0]])} is not finite")
        step = np.diff(points[:, 0])
        if np.any(step <= 0.0):
            k = int(np.flatnonzero(step <= 0.0)[0])
            raise InputError(f"{where}: x must increase strictly from point to point (the ground below, the air above); "
                             f"point {k + 1} ({points[k + 1, 0]:.6g}, {points[k + 1, 1]:.6g}) m does not lie to the "
                             f"right of point {k} ({points[k, 0]:.6g}, {points[k, 1]:.6g}) m")
        if np.any(radii < 0.0):
            k = int(np.flatnonzero(radii < 0.0)[0])
            raise InputError(f"{where}: point {k} has fillet radius {radii[k]:g} m; allowed: >= 0 (0: a sharp corner)")
        for k in (0, len(points) - 1):
            if radii[k] > 0.0:
                raise InputError(f"{where}: point {k} is an end of the profile and has fillet radius {radii[k]:g} m; "
                                 "only an inner point's corner can be rounded (set it to 0)")
        self.points = points
        self.fillet_radii = radii
        self.where = where
        self._pieces = self._build_pieces()

    @classmethod
    def from_rows(cls, rows: Sequence[Sequence[float]], where: str = "profile") -> TopographicProfile:
        """From rows (x, y) or (x, y, fillet_radius) [m]."""
        points, radii = [], []
        for k, row in enumerate(rows):
            values = list(row) if isinstance(row, Sequence) and not isinstance(row, str) else None
            if values is None or len(values) not in (2, 3) or not all(
                    isinstance(v, int | float) and not isinstance(v, bool) for v in values):
                raise InputError(f"{where}: point {k} = {row!r} must be [x, y] or [x, y, fillet_radius] in m")
            points.append(values[:2])
            radii.append(values[2] if len(values) == 3 else 0.0)
        return cls(np.array(points, dtype=float).reshape(-1, 2), np.array(radii, dtype=float), where)

    def rows(self) -> tuple[tuple[float, ...], ...]:
        """The points as rows (x, y) or (x, y, r) for a filleted one: what :meth:`from_rows` reads."""
        return tuple((float(x), float(y), float(r)) if r > 0.0 else (float(x), float(y))
                     for (x, y), r in zip(self.points, self.fillet_radii, strict=True))

    # ------------------------------------------------------------------ geometry
    def _build_pieces(self) -> list[tuple]:
        """The pieces in order: ("line", start, end) and ("arc", centre, radius, a_from, a_to, turn, end),
        angles [rad] walked from a_from to a_to, turn +1 (left, concave) or -1 (right, convex), end
        the tangent point where the next piece starts."""
        p, r = self.points, self.fillet_radii
        n = len(p)
        direction = np.diff(p, axis=0)
        length = np.hypot(direction[:, 0], direction[:, 1])
        direction /= length[:, None]
        # how far each inner point's fillet reaches along its two pieces
        reach = np.zeros(n)
        turn = np.zeros(n)
        for k in range(1, n - 1):
            d1, d2 = direction[k - 1], direction[k]
            cross = d1[0] * d2[1] - d1[1] * d2[0]
            theta = math.atan2(abs(cross), float(d1 @ d2))
            turn[k] = 1.0 if cross > 0.0 else -1.0
            if r[k] > 0.0:
                if theta < 1e-12:
                    raise InputError(f"{self.where}: point {k} {_row_text(p[k], r[k])} has a fillet but no corner "
                                     "(its neighbours are in line with it); set its radius to 0")
                reach[k] = r[k] * math.tan(0.5 * theta)
        for k in range(n - 1):
            needed = reach[k] + reach[k + 1]
            if needed > length[k] * (1.0 + 1e-12):
                worst = k if reach[k] >= reach[k + 1] else k + 1
                # the room on each side of the worst point, after its other neighbour's fillet
                room = min(length[worst - 1] - reach[worst - 1], length[worst] - reach[worst + 1])
                fits = r[worst] * room / reach[worst]
                raise InputError(f"{self.where}: the fillet of point {worst} (radius {r[worst]:g} m) does not fit: the "
                                 f"fillets at points {k} and {k + 1} need {needed:.4g} m of the {length[k]:.4g} m between "
                                 f"them; the largest radius that fits at point {worst} is {max(fits, 0.0):.4g} m")
        pieces: list[tuple] = []
        start = p[0]
        for k in range(1, n):
            d_in = direction[k - 1]
            end = p[k] - reach[k] * d_in if (k < n - 1 and reach[k] > 0.0) else p[k]
            if np.hypot(*(end - start)) > 1e-9 * (1.0 + float(np.abs(p).max())):
                pieces.append(("line", start, end))
            if k < n - 1 and reach[k] > 0.0:
                d_out = direction[k]
                tangent_out = p[k] + reach[k] * d_out
                normal_in = np.array([-d_in[1], d_in[0]])
                centre = end + turn[k] * r[k] * normal_in
                a_from = math.atan2(end[1] - centre[1], end[0] - centre[0])
                a_to = math.atan2(tangent_out[1] - centre[1], tangent_out[0] - centre[0])
                if turn[k] > 0.0 and a_to < a_from:  # walked counter-clockwise
                    a_to += 2.0 * math.pi
                if turn[k] < 0.0 and a_to > a_from:  # walked clockwise
                    a_to -= 2.0 * math.pi
                pieces.append(("arc", centre, float(r[k]), a_from, a_to, turn[k], tangent_out))
                start = tangent_out
            else:
                start = end
        return pieces

    def walls(self, material: Material) -> list[Wall]:
        """The profile as one-sided walls of ``material``, in order, joined at open ends (the two
        ends of the profile capped)."""
        walls: list[Wall] = []
        last = len(self._pieces) - 1
        for i, piece in enumerate(self._pieces):
            caps = (i == 0, i == last)
            if piece[0] == "line":
                walls.append(Segment(piece[1], piece[2], material, end_caps=caps, side="left"))
            else:
                _, centre, radius, a_from, a_to, turn, _ = piece
                # an Arc runs counter-clockwise from its start angle, taken in [0, 360) deg
                low, high = (a_from, a_to) if turn > 0.0 else (a_to, a_from)
                start_deg = math.degrees(low) % 360.0
                end_deg = start_deg + math.degrees(high - low)
                if turn > 0.0:  # walked counter-clockwise, the air inside
                    walls.append(Arc(centre, radius, start_deg, end_deg, material, end_caps=caps, side="inside"))
                else:  # walked clockwise: the Arc's start is the walk's end; the air outside
                    walls.append(Arc(centre, radius, start_deg, end_deg, material, end_caps=(caps[1], caps[0]),
                                     side="outside"))
        return walls

    def surface(self) -> np.ndarray:
        """Points (m, 2) [m] along the profile, x increasing: the straight pieces' ends and each arc
        sampled every :data:`SURFACE_STEP_DEG` at most (for heights, drawing and windows)."""
        points = [self.points[:1]]
        for piece in self._pieces:
            if piece[0] == "line":
                points.append(piece[2][None, :])
            else:
                _, centre, radius, a_from, a_to, _, end = piece
                count = max(2, math.ceil(abs(math.degrees(a_to - a_from)) / SURFACE_STEP_DEG) + 1)
                angle = np.linspace(a_from, a_to, count)[1:-1]  # the ends: the neighbours' exact points
                points.append(centre + radius * np.column_stack([np.cos(angle), np.sin(angle)]))
                points.append(end[None, :])
        return np.concatenate(points)

    @property
    def x_range(self) -> tuple[float, float]:
        return float(self.points[0, 0]), float(self.points[-1, 0])

    def height_at(self, x: float | np.ndarray) -> float | np.ndarray:
        """The ground's height y [m] at ``x`` (linear between :meth:`surface` points: exact on the
        straight pieces); ValueError outside the profile."""
        low, high = self.x_range
        values = np.asarray(x, dtype=float)
        if np.any((values < low) | (values > high)):
            raise InputError(f"{self.where}: x = {x!r} m lies outside the profile, which spans {low:g} to {high:g} m")
        surface = self.surface()
        heights = np.interp(values, surface[:, 0], surface[:, 1])
        return float(heights) if np.ndim(heights) == 0 else heights

    def descend_to(self, x_start: float, height: float) -> tuple[np.ndarray, np.ndarray]:
        """The first point of the ground at ``height`` [m] walking right from ``x_start``, and the unit
        direction of the ground there (downslope: x increasing); ValueError if it never gets there."""
        surface = self.surface()
        y = surface[:, 1]
        above = y - height
        for k in range(len(surface) - 1):
            if surface[k + 1, 0] < x_start:
                continue
            if above[k] >= 0.0 >= above[k + 1] and above[k] != above[k + 1]:
                s = above[k] / (above[k] - above[k + 1])
                point = surface[k] + s * (surface[k + 1] - surface[k])
                if point[0] >= x_start:
                    piece = surface[k + 1] - surface[k]
                    return point, piece / np.hypot(*piece)
        raise InputError(f"{self.where}: the ground never comes down to y = {height:.6g} m to the right of "
                         f"x = {x_start:.6g} m")

    def __repr__(self) -> str:
        return f"TopographicProfile({len(self.points)} points, {len(self._pieces)} pieces, x {self.x_range})"


def _row_text(point: np.ndarray, radius: float) -> str:
    return f"({point[0]:.6g}, {point[1]:.6g}" + (f", r = {radius:g}" if radius else "") + ") m"


def read_profile_csv(path: str | Path) -> tuple[tuple[float, ...], ...]:
    """The rows (x, y[, fillet_radius]) [m] of a profile CSV file; a first line that is not numbers is
    a header.  InputFileError naming the file and the line for anything else."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise InputFileError(f"cannot read the profile file {path}: {error}") from None
    rows: list[tuple[float, ...]] = []
    for number, line in enumerate(csv.reader(text.splitlines()), start=1):
        cells = [cell.strip() for cell in line]
        if not cells or all(not cell for cell in cells) or cells[0].startswith("#"):
            continue
        try:
            values = tuple(float(cell) for cell in cells if cell)
        except ValueError:
            if not rows and number == 1:  # a header line
                continue
            raise InputFileError(f"{path}, line {number}: {','.join(cells)!r} is not two or three numbers "
                                 "(x, y[, fillet_radius] in m)") from None
        if len(values) not in (2, 3):
            raise InputFileError(f"{path}, line {number}: {len(values)} values; a profile row is x, y[, fillet_radius] "
                                 "in m")
        rows.append(values)
    if len(rows) < 2:
        raise InputFileError(f"{path}: {len(rows)} profile point(s); a profile needs at least two rows x, y")
    return tuple(rows)


def surface_height(walls: Sequence[Wall], x: float) -> float:
    """The height [m] of the highest of ``walls`` above ``x`` (their sample points joined by straight
    lines: exact on segments): the ground's height under a point of a profile of any walls."""
    best = -math.inf
    for wall in walls:
        points = wall.sample(2 if isinstance(wall, Segment) else 181)
        order = np.argsort(points[:, 0], kind="stable")
        xs, ys = points[order, 0], points[order, 1]
        if xs[0] <= x <= xs[-1] and xs[-1] > xs[0]:
            best = max(best, float(np.interp(x, xs, ys)))
    if best == -math.inf:
        raise InputError(f"no wall lies above or below x = {x:.6g} m")
    return best
