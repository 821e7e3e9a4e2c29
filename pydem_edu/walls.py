"""Walls: straight segments and circular arcs, and a slope-arc-flat profile built from them.

A wall is rigid and fixed.  A disc touches a wall where its centre lies within its radius of the
wall's closest point; the contact normal points from that closest point to the disc centre, so
both sides of a segment and both the concave (inside) and convex (outside) sides of an arc work.
Where two walls join (a profile), their ends at the joint are made "open"
(``end_caps=(.., False)``): a disc whose closest point would be that end belongs to the
neighbouring wall, so it is not pushed twice at the joint; a disc above a convex corner touches
the corner point, once.  Walls joined smoothly (or at a convex corner of a solid bed) form one
*surface*, and a disc's contact with a surface keeps its history from one wall onto the next
(:class:`WallArrays`).
"""

from __future__ import annotations

import math
import warnings
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from scipy.spatial import cKDTree

from pydem_edu.errors import InputError
from pydem_edu.materials import Material
from pydem_edu.validation import require_in_range, require_positive, require_vector


class Wall(ABC):
    """Base of :class:`Segment` and :class:`Arc`: a material (k_ns, k_ss, delta), end caps and a side.

    ``side`` says where the free space is.  "both" (default): a thin wall, touched from either
    side.  A one-sided wall is the surface of a solid half-space (a bed): a Segment's "left" or
    "right" of the direction start -> end, an Arc's "inside" or "outside" of its circle.  There the
    contact normal always points into the free side and the overlap is r minus the *signed*
    distance, so a disc that hits the bed so hard that its centre passes the surface is still
    pushed back out, never through to the other side.
    """

    SIDES: tuple[str, ...] = ("both",)
    #: the row code of this kind of wall in :class:`WallArrays`: its index in :data:`WALL_KINDS`
    #: (set by :func:`register_wall_kind`); the compiled narrow phase has a branch per built-in code
    kind: ClassVar[int] = -1

    def __init__(self, material: Material, end_caps: tuple[bool, bool] = (True, True), side: str = "both") -> None:
        if not isinstance(material, Material):
            raise TypeError(f"material must be a pydem_edu.Material, got {material!r}")
        if side not in self.SIDES:
            raise InputError(f"{type(self).__name__} side = {side!r}; allowed: {', '.join(self.SIDES)}")
        self.material = material
        self.end_caps = (bool(end_caps[0]), bool(end_caps[1]))
        self.side = side

    @property
    def side_sign(self) -> float:
        """0 for "both"; +1 for "left" / "inside", -1 for "right" / "outside"."""
        return {"both": 0.0, "left": 1.0, "inside": 1.0, "right": -1.0, "outside": -1.0}[self.side]

    # A kind of wall owns its geometry: the numbers of its row in WallArrays, and the array
    # methods below, each called once per step with the rows of this kind (``rows``: wall rows of
    # ``arrays``, ``points`` (len(rows), 2) [m]).  A new shape is a new subclass with these methods,
    # registered with :func:`register_wall_kind`; without a compiled twin it runs with kernel="numpy".
    @abstractmethod
    def geometry(self) -> tuple[np.ndarray, np.ndarray, float, float]:
        """(p0, p1, angle0 [rad], span [rad]): the numbers of this wall's row in :class:`WallArrays`."""

    @classmethod
    @abstractmethod
    def array_end_points(cls, arrays: WallArrays, rows: np.ndarray) -> np.ndarray:
        """(len(rows), 2, 2): the start and end point [m] of each wall."""

    @classmethod
    @abstractmethod
    def array_end_tangents(cls, arrays: WallArrays, rows: np.ndarray) -> np.ndarray:
        """(len(rows), 2, 2): the unit tangent at the start and at the end of each wall, walking start -> end."""

    @classmethod
    @abstractmethod
    def array_signed_side(cls, arrays: WallArrays, points: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Signed distance [m] of each point from the wall's supporting line or curve, > 0 on its free
        side (0 for a two-sided wall)."""

    @classmethod
    @abstractmethod
    def array_beyond_end(cls, arrays: WallArrays, points: np.ndarray, rows: np.ndarray, end: np.ndarray) -> np.ndarray:
        """True where a point lies beyond end ``end`` (0 start, 1 end) of its wall."""

    @classmethod
    @abstractmethod
    def array_distance_and_gap(cls, arrays: WallArrays, points: np.ndarray, rows: np.ndarray,
                               open_ends: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(distance with open ends [m], unit normal, distance with every end capped [m]), as
        :meth:`WallArrays.distance_and_gap`."""

    @classmethod
    def array_too_tight(cls, arrays: WallArrays, rows: np.ndarray, size: float) -> np.ndarray:
        """True for a wall on which a disc of radius ``size`` [m] could touch both its neighbours at once
        (it then stays a surface of its own); none by default."""
        return np.zeros(len(rows), dtype=bool)


class Segment(Wall):
    """A straight wall from ``start`` to ``end`` [m]; ``side`` "both" (default), "left" or "right"
    (the free side, seen walking from start to end)."""

    SIDES = ("both", "left", "right")

    def __init__(
        self,
        start: tuple[float, float],
        end: tuple[float, float],
        material: Material,
        end_caps: tuple[bool, bool] = (True, True),
        side: str = "both",
    ) -> None:
        super().__init__(material, end_caps, side)
        self.start = require_vector("start", start)
        self.end = require_vector("end", end)
        if np.allclose(self.start, self.end):
            raise InputError(f"Segment start and end coincide ({start!r}); a wall needs a length > 0")

    def __repr__(self) -> str:
        return f"Segment({tuple(self.start)}, {tuple(self.end)})"

    def sample(self, n: int = 2) -> np.ndarray:
        """Points (n, 2) along the wall, for plotting."""
        s = np.linspace(0.0, 1.0, n)[:, None]
        return self.start + s * (self.end - self.start)

    def geometry(self) -> tuple[np.ndarray, np.ndarray, float, float]:
        """p0 = start, p1 = end."""
        return self.start, self.end, 0.0, 0.0

    @classmethod
    def array_end_points(cls, arrays: WallArrays, rows: np.ndarray) -> np.ndarray:
        return np.stack([arrays.p0[rows], arrays.p1[rows]], axis=1)

    @classmethod
    def array_end_tangents(cls, arrays: WallArrays, rows: np.ndarray) -> np.ndarray:
        direction = arrays.p1[rows] - arrays.p0[rows]
        segment = direction / np.maximum(np.hypot(direction[:, 0], direction[:, 1]), 1e-300)[:, None]
        return np.stack([segment, segment], axis=1)

    @classmethod
    def array_signed_side(cls, arrays: WallArrays, points: np.ndarray, rows: np.ndarray) -> np.ndarray:
        d = arrays.p1[rows] - arrays.p0[rows]
        free = np.column_stack([-d[:, 1], d[:, 0]]) / np.hypot(d[:, 0], d[:, 1])[:, None]
        return arrays.side[rows] * np.einsum("ij,ij->i", points - arrays.p0[rows], free)

    @classmethod
    def array_beyond_end(cls, arrays: WallArrays, points: np.ndarray, rows: np.ndarray, end: np.ndarray) -> np.ndarray:
        """Past the segment's end along its direction (s < 0 or s > 1)."""
        start, direction = arrays.p0[rows], arrays.p1[rows] - arrays.p0[rows]
        s = np.einsum("ij,ij->i", points - start, direction) / np.einsum("ij,ij->i", direction, direction)
        return np.where(end == 0, s < 0.0, s > 1.0)

    @classmethod
    def array_distance_and_gap(cls, arrays: WallArrays, points: np.ndarray, wall: np.ndarray,
                               open_ends: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The closest point at s = clip((x - p0).d / |d|^2, 0, 1); one-sided: the signed distance
        along the free side's normal within the span (and just past an open end, sunk at a joint)."""
        start, end = arrays.p0[wall], arrays.p1[wall]
        direction = end - start
        s = np.einsum("ij,ij->i", points - start, direction) / np.einsum("ij,ij->i", direction, direction)
        open_end = ((s < 0.0) & ~arrays.caps[wall, 0]) | ((s > 1.0) & ~arrays.caps[wall, 1])
        rows = np.flatnonzero(open_end) if open_ends else ()
        if len(rows):  # the corner of a joint stays touchable, once
            open_end[rows] = ~arrays._owns_corner(points[rows], wall[rows], (s[rows] > 1.0).astype(np.int64))
        closest = start + np.clip(s, 0.0, 1.0)[:, None] * direction
        capped, normal = _distance_and_normal(points - closest)
        distance = np.where(open_end, np.inf, capped)
        side = arrays.side[wall]
        candidates = np.flatnonzero(side != 0.0)
        if candidates.size:  # one-sided: signed distance along the free side's normal
            d = direction[candidates]
            length = np.hypot(d[:, 0], d[:, 1])
            free = side[candidates, None] * np.column_stack([-d[:, 1], d[:, 0]]) / length[:, None]
            signed = np.einsum("ij,ij->i", points[candidates] - start[candidates], free)
            t = s[candidates]
            beyond = np.maximum(-t, t - 1.0).clip(min=0.0) * length  # distance past the nearer end [m]
            # within the span; or just past an open end (a joint of a profile) but deeper below
            # the surface than it is past the end: a disc sinking at a joint stays on the surface.
            # Past a capped end (the far end of a bed) a disc falls off as past a thin wall.
            near_end = (t > 1.0).astype(np.int64)
            open_end_near = ~arrays.caps[wall[candidates], near_end]
            sunk = (signed < 0.0) & (beyond <= -signed) & open_end_near
            rows = np.flatnonzero(sunk)
            if rows.size:  # ... and on the solid side of the neighbour too (not in free space above it)
                other = arrays.neighbour[wall[candidates[rows]], near_end[rows]]
                joined = np.flatnonzero(other >= 0)
                below = np.ones(rows.size, dtype=bool)
                below[joined] = arrays._signed_side(points[candidates[rows[joined]]], other[joined]) < 0.0
                sunk[rows] = below
            use = (beyond == 0.0) | sunk
            rows = candidates[use]
            normal[rows] = free[use]
            distance[rows] = capped[rows] = signed[use]
        return distance, normal, capped


class Arc(Wall):
    """A circular arc of ``radius`` [m] about ``center``, counter-clockwise from ``start_deg`` to ``end_deg``.

    Angles in degrees from the +x axis; the span must be in (0, 360].  Both the concave side
    (disc inside the circle, e.g. the transition at the foot of a slope) and the convex side work;
    ``side`` = "inside" or "outside" makes it the surface of a solid on the other side.
    """

    SIDES = ("both", "inside", "outside")

    def __init__(
        self,
        center: tuple[float, float],
        radius: float,
        start_deg: float,
        end_deg: float,
        material: Material,
        end_caps: tuple[bool, bool] = (True, True),
        side: str = "both",
    ) -> None:
        super().__init__(material, end_caps, side)
        self.center = require_vector("center", center)
        self.radius = require_positive("radius", radius, "m")
        self.start_deg = float(start_deg)
        span = float(end_deg) - self.start_deg
        self.span_deg = require_in_range("end_deg - start_deg", span, 0.0, 360.0, low_inclusive=False, unit="deg")

    def __repr__(self) -> str:
        return f"Arc({tuple(self.center)}, {self.radius}, {self.start_deg}, {self.start_deg + self.span_deg})"

    def sample(self, n: int = 64) -> np.ndarray:
        t = np.radians(self.start_deg + np.linspace(0.0, self.span_deg, n))
        return self.center + self.radius * np.column_stack([np.cos(t), np.sin(t)])

    def geometry(self) -> tuple[np.ndarray, np.ndarray, float, float]:
        """p0 = centre, p1 = (radius, 0), angle0 = start angle, span [rad]."""
        return self.center, np.array([self.radius, 0.0]), math.radians(self.start_deg), math.radians(self.span_deg)

    @classmethod
    def array_end_points(cls, arrays: WallArrays, rows: np.ndarray) -> np.ndarray:
        ends = np.zeros((len(rows), 2, 2))
        for e, angle in enumerate((arrays.angle0[rows], arrays.angle0[rows] + arrays.span[rows])):
            ends[:, e] = arrays.p0[rows] + arrays.p1[rows, :1] * np.column_stack([np.cos(angle), np.sin(angle)])
        return ends

    @classmethod
    def array_end_tangents(cls, arrays: WallArrays, rows: np.ndarray) -> np.ndarray:
        tangents = np.zeros((len(rows), 2, 2))
        for e, angle in enumerate((arrays.angle0[rows], arrays.angle0[rows] + arrays.span[rows])):
            tangents[:, e] = np.column_stack([-np.sin(angle), np.cos(angle)])  # counter-clockwise
        return tangents

    @classmethod
    def array_signed_side(cls, arrays: WallArrays, points: np.ndarray, rows: np.ndarray) -> np.ndarray:
        rho = np.hypot(*(points - arrays.p0[rows]).T)
        return arrays.side[rows] * (arrays.p1[rows, 0] - rho)

    @classmethod
    def array_beyond_end(cls, arrays: WallArrays, points: np.ndarray, rows: np.ndarray, end: np.ndarray) -> np.ndarray:
        """Outside the arc's angular span, on the side of end ``end`` (the end whose angle is closer)."""
        radial = points - arrays.p0[rows]
        relative = np.mod(np.arctan2(radial[:, 1], radial[:, 0]) - arrays.angle0[rows], 2.0 * np.pi)
        past = relative > arrays.span[rows]
        # outside the span: the end whose angle is closer (mid-way through the gap)
        nearer_start = relative - arrays.span[rows] > 0.5 * (2.0 * np.pi - arrays.span[rows])
        return past & np.where(end == 0, nearer_start, ~nearer_start)

    @classmethod
    def array_distance_and_gap(cls, arrays: WallArrays, points: np.ndarray, wall: np.ndarray,
                               open_ends: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Within the span the closest point is on the circle, else the nearer end; one-sided within
        the span: side (R - rho), the normal towards the free side."""
        center, radius = arrays.p0[wall], arrays.p1[wall, 0]
        radial = points - center
        rho = np.hypot(radial[:, 0], radial[:, 1])
        relative = np.mod(np.arctan2(radial[:, 1], radial[:, 0]) - arrays.angle0[wall], 2.0 * np.pi)
        within = relative <= arrays.span[wall]
        on_circle = center + radial * (radius / np.where(rho > 0.0, rho, 1.0))[:, None]
        a0 = arrays.angle0[wall]
        a1 = a0 + arrays.span[wall]
        end0 = center + radius[:, None] * np.column_stack([np.cos(a0), np.sin(a0)])
        end1 = center + radius[:, None] * np.column_stack([np.cos(a1), np.sin(a1)])
        nearer0 = np.sum((points - end0) ** 2, axis=1) <= np.sum((points - end1) ** 2, axis=1)
        end = np.where(nearer0[:, None], end0, end1)
        closest = np.where(within[:, None], on_circle, end)
        open_end = ~within & np.where(nearer0, ~arrays.caps[wall, 0], ~arrays.caps[wall, 1])
        rows = np.flatnonzero(open_end) if open_ends else ()
        if len(rows):  # the corner of a joint stays touchable, once
            open_end[rows] = ~arrays._owns_corner(points[rows], wall[rows], (~nearer0[rows]).astype(np.int64))
        capped, normal = _distance_and_normal(points - closest)
        distance = np.where(open_end, np.inf, capped)
        side = arrays.side[wall]
        one_sided = (side != 0.0) & within & (rho > 0.0)
        if np.any(one_sided):  # inside free (+1): distance R - rho, normal towards the centre
            rows = np.flatnonzero(one_sided)
            outward = radial[rows] / rho[rows, None]
            normal[rows] = -side[rows, None] * outward
            distance[rows] = capped[rows] = side[rows] * (radius[rows] - rho[rows])
        return distance, normal, capped

    @classmethod
    def array_too_tight(cls, arrays: WallArrays, rows: np.ndarray, size: float) -> np.ndarray:
        """An arc whose free concave side is tighter than ``size``: a disc in it touches both neighbours."""
        return (arrays.side[rows] >= 0.0) & (arrays.p1[rows, 0] < size)


#: the kinds of wall, by row code (``Wall.kind``): Segment 0, Arc 1 (the compiled narrow phase's codes)
WALL_KINDS: list[type[Wall]] = []


def register_wall_kind(kind: type[Wall]) -> type[Wall]:
    """Give a Wall subclass its row code (the next free one) so that :class:`WallArrays` accepts it."""
    if not (isinstance(kind, type) and issubclass(kind, Wall)):
        raise TypeError(f"register_wall_kind needs a Wall subclass, got {kind!r}")
    if kind not in WALL_KINDS:
        kind.kind = len(WALL_KINDS)
        WALL_KINDS.append(kind)
    return kind


register_wall_kind(Segment)
register_wall_kind(Arc)


def slope_arc_flat(
    slope_deg: float,
    top_height: float,
    arc_radius: float,
    flat_length: float,
    material: Material,
    foot_x: float = 0.0,
    back_length: float = 0.0,
    solid_bed: bool = True,
) -> list[Wall]:
    """Inclined plane -> tangent circular arc -> horizontal plane (the paper's Figure 2 profile).

    The horizontal plane is y = 0 and starts at the arc's foot x = ``foot_x``; the arc (radius
    ``arc_radius`` [m], centre (foot_x, arc_radius)) is tangent to both planes; the inclined plane
    rises to the upper left at ``slope_deg`` until y = ``top_height`` [m]; the horizontal plane
    runs ``flat_length`` [m] to the right.  ``back_length`` > 0 adds a short horizontal ledge
    behind the top.  The arc spans Rc(1 - cos a) of height and Rc sin a of horizontal distance.
    ``solid_bed`` (default True): the walls are one-sided, the surface of a solid ground below
    (see :class:`Wall`), so that no impact can push a disc through the bed.
    """
    line_side, arc_side = ("left", "inside") if solid_bed else ("both", "both")
    alpha = math.radians(
        require_in_range("slope_deg", slope_deg, 0.0, 90.0, low_inclusive=False, high_inclusive=False, unit="deg"))
    arc_radius = require_positive("arc_radius", arc_radius, "m")
    flat_length = require_positive("flat_length", flat_length, "m")
    tangent = np.array([foot_x - arc_radius * math.sin(alpha), arc_radius * (1.0 - math.cos(alpha))])
    if top_height <= tangent[1]:
        raise InputError(
            f"top_height = {top_height!r} m must exceed the arc's height Rc(1 - cos a) = {tangent[1]:.4g} m"
        )
    top = np.array([tangent[0] - (top_height - tangent[1]) / math.tan(alpha), top_height])
    walls: list[Wall] = []
    if back_length > 0.0:
        walls.append(Segment(top - (back_length, 0.0), top, material, end_caps=(True, False), side=line_side))
    walls += [
        Segment(top, tangent, material, end_caps=(back_length <= 0.0, False), side=line_side),
        Arc((foot_x, arc_radius), arc_radius, 270.0 - math.degrees(alpha), 270.0, material, end_caps=(False, False),
            side=arc_side),
        Segment((foot_x, 0.0), (foot_x + flat_length, 0.0), material, end_caps=(False, True), side=line_side),
    ]
    return walls


#: two open wall ends closer than this fraction of (1 m + the largest coordinate) are one joint
JOINT_TOLERANCE = 1e-7
#: |t_a x t_b| below this: the walls meet with a common tangent (a smooth joint)
TANGENT_TOLERANCE = 1e-6


@dataclass
class WallArrays:
    """All walls as arrays (one row per wall), for the vectorized narrow phase.

    kind : 0 segment, 1 arc.  For segments p0 = start, p1 = end; for arcs p0 = centre,
    p1 = (radius, 0), angle0 = start angle [rad], span [rad].  caps (n, 2) bool.
    kn, ks [N/m], tan_friction per wall; side: 0 both sides, +1 left / inside, -1 right /
    outside free (one-sided walls, see :class:`Wall`).

    Joints and surfaces.  Two walls whose open ends (``end_caps`` False) meet at one point form a
    *joint*: ``neighbour[k, e]`` is the wall joined to end e (0 start, 1 end) of wall k, or -1, and
    ``neighbour_end[k, e]`` which of its ends.  Walls joined head to tail with the same material
    and side make one ``surface`` (an int per wall) when they meet with a common tangent, or, for
    one-sided walls, at a convex corner (the free side on the outside of the turn).  A disc has at
    most one contact with a surface, and that contact keeps its history (the hysteretic law's
    loading force, the shear spring) while it passes from one wall of the surface onto the next.
    At a concave corner the two walls are separate surfaces: a disc in the corner touches both.

    The corner point of a joint: a disc whose centre lies beyond the joined ends of both walls
    (in the wedge between their normals, above a convex corner) touches the corner point itself;
    the wall of the two with the lower index reports that contact, so it exists once.
    ``corner[k, e]`` says whether that point is touchable: not at a concave corner of a solid bed,
    where the wedge lies inside the solid.  Walls may be given in either direction (an Arc always
    runs counter-clockwise): a joint compares the free sides seen walking through it.
    """

    kind: np.ndarray
    p0: np.ndarray
    p1: np.ndarray
    angle0: np.ndarray
    span: np.ndarray
    caps: np.ndarray
    kn: np.ndarray
    ks: np.ndarray
    tan_friction: np.ndarray
    side: np.ndarray
    neighbour: np.ndarray
    neighbour_end: np.ndarray
    corner: np.ndarray
    surface: np.ndarray

    @classmethod
    def from_walls(cls, walls: list[Wall], smallest_linked_arc: float = 0.0) -> WallArrays:
        """The arrays of ``walls``, with their joints and surfaces.

        ``smallest_linked_arc`` [m]: an arc whose free concave side is tighter than this (the
        simulation passes its largest disc radius) stays a surface of its own, since a disc in
        it can touch both its neighbours at once.  An open end that joins no other wall is
        warned about (a disc past it would touch nothing).
        """
        n = len(walls)
        kind = np.zeros(n, dtype=np.int8)
        p0 = np.zeros((n, 2))
        p1 = np.zeros((n, 2))
        angle0 = np.zeros(n)
        span = np.zeros(n)
        for k, wall in enumerate(walls):
            if not isinstance(wall, Wall) or not 0 <= wall.kind < len(WALL_KINDS):
                raise TypeError(f"walls must be Segment or Arc (or a registered Wall kind), got {wall!r}")
            kind[k] = wall.kind
            p0[k], p1[k], angle0[k], span[k] = wall.geometry()
        arrays = cls(
            kind=kind,
            p0=p0,
            p1=p1,
            angle0=angle0,
            span=span,
            caps=np.array([w.end_caps for w in walls], dtype=bool).reshape(n, 2),
            kn=np.array([w.material.kn for w in walls], dtype=float),
            ks=np.array([w.material.ks for w in walls], dtype=float),
            tan_friction=np.array([w.material.tan_friction for w in walls], dtype=float),
            side=np.array([w.side_sign for w in walls], dtype=float),
            neighbour=np.full((n, 2), -1, dtype=np.int64),
            neighbour_end=np.zeros((n, 2), dtype=np.int64),
            corner=np.zeros((n, 2), dtype=bool),
            surface=np.arange(n, dtype=np.int64),
        )
        arrays._find_joints(smallest_linked_arc)
        return arrays

    def __len__(self) -> int:
        return int(self.kind.shape[0])

    @property
    def n_surfaces(self) -> int:
        return int(self.surface.max()) + 1 if len(self) else 0

    # ------------------------------------------------------------------ joints
    def kinds(self, wall: np.ndarray):
        """(kind of wall, positions in ``wall``) for each kind of wall among the rows ``wall``."""
        codes = self.kind[wall]
        for code in np.unique(codes):
            yield WALL_KINDS[int(code)], np.flatnonzero(codes == code)

    def end_points(self) -> np.ndarray:
        """(n, 2, 2): the start and end point [m] of every wall."""
        ends = np.zeros((len(self), 2, 2))
        every = np.arange(len(self))
        for kind, rows in self.kinds(every):
            ends[rows] = kind.array_end_points(self, rows)
        return ends

    def end_tangents(self) -> np.ndarray:
        """(n, 2, 2): the unit tangent at the start and at the end of every wall, walking start -> end."""
        tangents = np.zeros((len(self), 2, 2))
        every = np.arange(len(self))
        for kind, rows in self.kinds(every):
            tangents[rows] = kind.array_end_tangents(self, rows)
        return tangents

    def _find_joints(self, smallest_linked_arc: float = 0.0) -> None:
        """Set ``neighbour``, ``neighbour_end``, ``corner`` and ``surface`` (see the class docstring)."""
        n = len(self)
        if n == 0:
            return
        ends = self.end_points().reshape(2 * n, 2)
        is_open = ~self.caps.reshape(2 * n)
        candidates = np.flatnonzero(is_open)
        tolerance = JOINT_TOLERANCE * (1.0 + float(np.abs(ends).max()))
        if candidates.size >= 2:
            pairs = cKDTree(ends[candidates]).query_pairs(tolerance, output_type="ndarray")
        else:
            pairs = np.zeros((0, 2), dtype=np.int64)
        a, b = candidates[pairs[:, 0]], candidates[pairs[:, 1]]
        shared = np.concatenate([a, b])
        if shared.size != np.unique(shared).size:
            point = ends[np.bincount(shared).argmax()]
            raise InputError(f"more than two open wall ends meet at ({point[0]:.6g}, {point[1]:.6g}) m: a joint "
                             "joins exactly two walls (cap the other ends, end_caps=(True, ...))")
        dangling = np.setdiff1d(candidates, shared)
        if dangling.size:
            k = int(dangling[0])
            warnings.warn(f"wall {k // 2} has an open {'end' if k % 2 else 'start'} at ({ends[k, 0]:.6g}, "
                          f"{ends[k, 1]:.6g}) m that joins no other wall (within {tolerance:.2g} m): a disc past it "
                          "touches nothing there; cap it (end_caps) or join it to the next wall", stacklevel=3)
        wall_a, end_a, wall_b, end_b = a // 2, a % 2, b // 2, b % 2
        self.neighbour[wall_a, end_a], self.neighbour_end[wall_a, end_a] = wall_b, end_b
        self.neighbour[wall_b, end_b], self.neighbour_end[wall_b, end_b] = wall_a, end_a
        # walk from wall a into wall b through the joint: the direction out of a, the direction
        # into b, and the free side's sign seen along that walk (a wall walked backwards, entered
        # or left through its start, has its free side on the other hand)
        tangents = self.end_tangents()
        leaving = np.where(end_a == 1, 1.0, -1.0)
        entering = np.where(end_b == 0, 1.0, -1.0)
        out_of_a = leaving[:, None] * tangents[wall_a, end_a]
        into_b = entering[:, None] * tangents[wall_b, end_b]
        side_a, side_b = leaving * self.side[wall_a], entering * self.side[wall_b]
        turn = out_of_a[:, 0] * into_b[:, 1] - out_of_a[:, 1] * into_b[:, 0]  # > 0: turning left
        smooth = (np.abs(turn) <= TANGENT_TOLERANCE) & (np.einsum("ij,ij->i", out_of_a, into_b) > 0.0)
        one_sided = (side_a != 0.0) & (side_a == side_b)
        convex = one_sided & (side_a * turn < 0.0) & ~smooth  # the free side outside the turn
        concave = one_sided & ~convex & ~smooth
        # a corner point is touchable unless it lies inside a solid bed (a concave corner)
        self.corner[wall_a, end_a] = self.corner[wall_b, end_b] = ~concave
        same = ((side_a == side_b) & (self.kn[wall_a] == self.kn[wall_b]) & (self.ks[wall_a] == self.ks[wall_b])
                & (self.tan_friction[wall_a] == self.tan_friction[wall_b]))
        # one contact per surface holds while a disc cannot touch two of its parts at once: no arc
        # whose concave side is free and tighter than the largest disc
        tight = np.zeros(n, dtype=bool)
        for kind, rows in self.kinds(np.arange(n)):
            tight[rows] = kind.array_too_tight(self, rows, smallest_linked_arc)
        link = same & (smooth | convex) & ~tight[wall_a] & ~tight[wall_b]
        parent = np.arange(n)

        def root(k: int) -> int:
            while parent[k] != k:
                parent[k] = parent[parent[k]]
                k = parent[k]
            return k

        for i, j in zip(wall_a[link].tolist(), wall_b[link].tolist(), strict=True):  # once per joint, at construction
            ri, rj = root(i), root(j)
            parent[max(ri, rj)] = min(ri, rj)
        roots = np.array([root(k) for k in range(n)])
        _, self.surface = np.unique(roots, return_inverse=True)
        self.surface = self.surface.astype(np.int64)

    def _signed_side(self, points: np.ndarray, wall: np.ndarray) -> np.ndarray:
        """Signed distance [m] of each point from the supporting line (segment) or circle (arc) of a
        one-sided ``wall``, > 0 on its free side (0 for a two-sided wall)."""
        signed = np.zeros(len(wall))
        for kind, rows in self.kinds(wall):
            signed[rows] = kind.array_signed_side(self, points[rows], wall[rows])
        return signed

    def _beyond_end(self, points: np.ndarray, wall: np.ndarray, end: np.ndarray) -> np.ndarray:
        """True where a point lies beyond end ``end`` (0 start, 1 end) of ``wall``: past the segment's
        end along its direction, or outside the arc's angular span on that end's side."""
        beyond = np.zeros(len(wall), dtype=bool)
        for kind, rows in self.kinds(wall):
            beyond[rows] = kind.array_beyond_end(self, points[rows], wall[rows], end[rows])
        return beyond

    def _owns_corner(self, points: np.ndarray, wall: np.ndarray, end: np.ndarray) -> np.ndarray:
        """True where the point lies beyond a joined end ``end`` of ``wall`` *and* beyond the joined
        end of its neighbour (the corner's wedge), and ``wall`` is the lower-indexed of the two."""
        other = self.neighbour[wall, end]
        owns = (other >= 0) & (wall < other) & self.corner[wall, end]
        rows = np.flatnonzero(owns)
        if rows.size:
            owns[rows] = self._beyond_end(points[rows], other[rows], self.neighbour_end[wall[rows], end[rows]])
        return owns

    # ------------------------------------------------------------------ distance
    def distance(self, points: np.ndarray, wall: np.ndarray, open_ends: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Distance [m] and unit normal (wall -> point) for each (point, wall index) row.

        Rows whose closest point would be an open end get distance = inf, unless ``open_ends``
        is False (the broad phase: a disc near the end of a wall must stay a candidate), or the
        point lies in the wedge of a joint's corner that this wall owns (see the class docstring).
        """
        distance, normal, capped = self.distance_and_gap(points, wall, open_ends)
        return (distance if open_ends else capped), normal

    def distance_and_gap(self, points: np.ndarray, wall: np.ndarray,
                         open_ends: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(distance with open ends [m], unit normal, distance with every end capped [m]) per row.

        The capped distance is finite everywhere: the energy ledger uses it as the gap of a
        contact that has just opened past a wall's end.  ``open_ends=False`` (the broad phase,
        which needs the capped distance only) skips the corners' ownership.
        """
        if not np.any(self.kind):  # segments only (the common case): no split
            return Segment.array_distance_and_gap(self, points, wall, open_ends)
        distance = np.full(len(wall), np.inf)
        capped = np.full(len(wall), np.inf)
        normal = np.zeros((len(wall), 2))
        for kind, rows in self.kinds(wall):
            distance[rows], normal[rows], capped[rows] = kind.array_distance_and_gap(self, points[rows], wall[rows],
                                                                                      open_ends)
        return distance, normal, capped


def _distance_and_normal(offset: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    distance = np.hypot(offset[:, 0], offset[:, 1])
    normal = offset / np.where(distance > 0.0, distance, 1.0)[:, None]
    return distance, normal
