"""Your own slope: a section 3 avalanche on a topographic profile you give as points.

``ProfileScenario`` takes every parameter of a Table 2 model (:class:`AvalancheParameters`: the
particles, friction, rebound, packing, procedure, stopping rule and measurements) and replaces the
paper's Figure 2 site by yours:

* ``profile``: the ground as points ``[x, y]`` or ``[x, y, fillet_radius]`` [m], x increasing, the
  air above (:mod:`pydem_edu.topography`); in a scenario file either inline or as
  ``profile_file = "my_slope.csv"`` (columns x, y[, fillet_radius], read relative to the file);
* the release mass: ``release_polygon``, its corners ``[x, y]`` [m] (the edges that lie on the
  ground are left to the ground, the others become the walls that hold the mass until release),
  or ``release_box = [x_left, x_right, top_y]``: the region above the ground from x_left to
  x_right and below the height top_y;
* ``window_depth`` [m]: how far above the bed the flow window reaches (the window sits where the
  ground has come down ``window_height_fraction`` of the way from the release's upslope base
  corner to the profile's lowest point, as on Figure 2's slope).

The run is the Table 2 run (:func:`pydem_edu.runs.avalanche.run_avalanche`): the same
metrics.json, time series, figures and VTK.  L is measured from the release's upslope base
corner (its leftmost corner on the ground), F = atan(H / L) with H the drop from that corner to
the ground under the front.  A vertical stop closes the profile's right end.

Presets are the example files shipped in ``pydem_edu/scenarios/profiles/``:
``profile-figure2`` rebuilds the paper's Figure 2 from three points and a fillet (its walls equal
model 3's to 4e-15 m, its packing is model 3's), and ``profile-valley`` is a slope of our own:
a convex edge, a steep face, a valley floor and a counter-slope.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from pydem_edu.errors import InputError, UnknownNameError
from pydem_edu.measure.flow import SlopeWindow
from pydem_edu.scenarios.avalanche import UNITS, AvalancheParameters
from pydem_edu.scenarios.files import read_scenario_table, refuse_name_with_preset, scenario_from_table, scenario_to_toml
from pydem_edu.topography import TopographicProfile, read_profile_csv
from pydem_edu.validation import require_positive
from pydem_edu.walls import Segment, Wall

#: where the example profiles live (package data)
PROFILES_DIRECTORY = Path(__file__).with_name("profiles")

#: a release corner within this fraction of the smallest disc radius of the ground is on it (the
#: overlap a packing may start with against a wall, `initial_overlap_tolerance`)
ON_GROUND_FRACTION = 0.05

Rows = tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class ProfileScenario(AvalancheParameters):
    """A section 3 avalanche on a profile of your own (module docstring).  Lengths m, angles deg."""

    kind: ClassVar[str] = "profile"

    name: str = "profile"
    profile: Rows = ()
    release_polygon: Rows = ()
    release_box: tuple[float, ...] = ()
    window_depth: float = 40.0

    def __post_init__(self) -> None:
        super().__post_init__()
        require_positive("window_depth", self.window_depth, "m")
        # lists from Python or a file become tuples of floats (a scenario is a hashable value)
        for name in ("profile", "release_polygon"):
            object.__setattr__(self, name, _numbers(name, getattr(self, name), rows=True))
        object.__setattr__(self, "release_box", _numbers("release_box", self.release_box, rows=False))
        if not self.profile:
            raise InputError("profile is empty: give the ground as points [[x, y], ...] in m (or profile_file = "
                             "\"FILE.csv\" in a scenario file)")
        ground = TopographicProfile.from_rows(self.profile, "profile")
        if bool(self.release_polygon) == bool(self.release_box):
            raise InputError("give the release mass as exactly one of release_polygon (its corners [[x, y], ...] in m) "
                             f"or release_box ([x_left, x_right, top_y] in m); got release_polygon = "
                             f"{list(self.release_polygon)!r}, release_box = {list(self.release_box)!r}")
        polygon, on_ground = self._release(ground)
        if not on_ground.any():
            raise InputError(f"release_polygon: no edge lies on the ground (within {self._tolerance():.3g} m): the mass "
                             "must rest on the profile (its edges along the ground are the ground's)")
        object.__setattr__(self, "_ground", ground)
        object.__setattr__(self, "_polygon", polygon)
        object.__setattr__(self, "_on_ground", on_ground)
        self._check_release_size()

    # ------------------------------------------------------------------ the release mass
    def _tolerance(self) -> float:
        smallest = min(r for _, _, r in self.shape.discs) * (1.0 - self.dispersity)
        return ON_GROUND_FRACTION * smallest

    def _release(self, ground: TopographicProfile) -> tuple[np.ndarray, np.ndarray]:
        """(polygon corners (k, 2) counter-clockwise, and per edge k -> k+1 whether it lies on the ground)."""
        low, high = ground.x_range
        if self.release_box:
            if len(self.release_box) != 3:
                raise InputError(f"release_box = {list(self.release_box)!r} must be [x_left, x_right, top_y] in m")
            left, right, top = (float(v) for v in self.release_box)
            if not low <= left < right <= high:
                raise InputError(f"release_box = {list(self.release_box)!r}: need {low:g} <= x_left < x_right <= "
                                 f"{high:g} m (the profile's span)")
            if top <= max(ground.height_at(left), ground.height_at(right)):
                raise InputError(f"release_box = {list(self.release_box)!r}: top_y must lie above the ground at both "
                                 f"ends ({ground.height_at(left):.6g} and {ground.height_at(right):.6g} m)")
            surface = ground.surface()
            inner = surface[(surface[:, 0] > left) & (surface[:, 0] < right)]
            bottom = np.vstack([[left, ground.height_at(left)], inner, [right, ground.height_at(right)]])
            if np.any(bottom[:, 1] >= top):
                raise InputError(f"release_box = {list(self.release_box)!r}: the ground rises to "
                                 f"{bottom[:, 1].max():.6g} m between x_left and x_right, above top_y")
            polygon = np.vstack([bottom, [[right, top], [left, top]]])
            on_ground = np.zeros(len(polygon), dtype=bool)
            on_ground[: len(bottom) - 1] = True  # the bottom, walked left to right
            return polygon, on_ground
        corners = []
        for k, row in enumerate(self.release_polygon):
            if len(row) != 2:
                raise InputError(f"release_polygon corner {k} = {list(row)!r} must be [x, y] in m")
            corners.append([float(row[0]), float(row[1])])
        polygon = np.array(corners)
        if len(polygon) < 3:
            raise InputError(f"release_polygon has {len(polygon)} corners; a polygon needs at least 3")
        area = 0.5 * float(np.sum(polygon[:, 0] * np.roll(polygon[:, 1], -1) - np.roll(polygon[:, 0], -1) * polygon[:, 1]))
        if area == 0.0:
            raise InputError("release_polygon encloses no area")
        if area < 0.0:  # clockwise: walk it the other way
            polygon = polygon[::-1].copy()
        outside = (polygon[:, 0] < low) | (polygon[:, 0] > high)
        if outside.any():
            k = int(np.flatnonzero(outside)[0])
            raise InputError(f"release_polygon corner ({polygon[k, 0]:.6g}, {polygon[k, 1]:.6g}) m lies outside the "
                             f"profile's span, x from {low:g} to {high:g} m")
        tolerance = self._tolerance()
        below = polygon[:, 1] < ground.height_at(polygon[:, 0]) - tolerance
        if below.any():
            k = int(np.flatnonzero(below)[0])
            raise InputError(f"release_polygon corner ({polygon[k, 0]:.6g}, {polygon[k, 1]:.6g}) m lies below the "
                             f"ground (at {ground.height_at(polygon[k, 0]):.6g} m there)")
        ends = np.roll(polygon, -1, axis=0)
        probe = np.concatenate([polygon, 0.5 * (polygon + ends), ends])
        near = _distance_to_polyline(probe, ground.surface()) <= tolerance
        k = len(polygon)
        return polygon, near[:k] & near[k:2 * k] & near[2 * k:]

    def release_region(self) -> np.ndarray:
        """The release region's corners (k, 2) [m], counter-clockwise (what is packed)."""
        return self._polygon.copy()

    # ------------------------------------------------------------------ the site
    @property
    def ground(self) -> TopographicProfile:
        return self._ground

    def site_keys(self) -> dict[str, object]:
        return {"release_polygon": self._polygon.tolist()}

    def bed_walls(self) -> list[Wall]:
        """The profile as one-sided walls (one surface where the pieces join smoothly or convexly)."""
        return self._ground.walls(self.bed)

    def end_stop(self) -> Wall:
        """A vertical stop at the profile's right end, ten times the relief tall (the release's top above
        the lowest ground)."""
        x_end, y_end = self._ground.points[-1]
        relief = float(self._polygon[:, 1].max()) - float(self._ground.surface()[:, 1].min())
        return Segment((x_end, y_end + 10.0 * relief), (x_end, y_end), self.bed, side="right")  # free: x < x_end

    def release_walls(self) -> list[Wall]:
        """The release polygon's edges that are not on the ground (two-sided walls)."""
        ends = np.roll(self._polygon, -1, axis=0)
        return [Segment(a, b, self.bed) for a, b, ground in zip(self._polygon, ends, self._on_ground, strict=True)
                if not ground]

    @property
    def runout_origin(self) -> np.ndarray:
        """The release's upslope base corner: its leftmost corner on the ground [m]."""
        on = self._on_ground | np.roll(self._on_ground, 1)  # a corner at either end of a ground edge
        corners = self._polygon[on]
        return corners[int(np.argmin(corners[:, 0]))].copy()

    def flow_window(self) -> SlopeWindow:
        """The window where the ground has come down window_height_fraction of the way from the runout
        origin to the profile's lowest point, along the ground there."""
        origin = self.runout_origin
        lowest = float(self._ground.surface()[:, 1].min())
        height = lowest + self.window_height_fraction * (float(origin[1]) - lowest)
        centre, downslope = self._ground.descend_to(float(origin[0]), height)
        return SlopeWindow(centre, downslope, self.window_width, self.window_depth)

    # ------------------------------------------------------------------ files and presets
    @classmethod
    def presets(cls) -> tuple[str, ...]:
        """The example files: "profile-" + the name of each ``profiles/*.toml``."""
        return tuple(f"profile-{path.stem}" for path in sorted(PROFILES_DIRECTORY.glob("*.toml")))

    @classmethod
    def from_preset(cls, name: str, /, quick: bool = False, **changes: object) -> ProfileScenario:
        """The example ``name`` (see :meth:`presets`); ``quick``: the quick changes (coarser particles);
        ``changes``: fields (not ``name``: files.refuse_name_with_preset)."""
        if name not in cls.presets():
            raise UnknownNameError(f"unknown profile preset {name!r}; valid: {', '.join(cls.presets())}")
        refuse_name_with_preset(name, changes)
        scenario = cls.from_toml(PROFILES_DIRECTORY / f"{name.removeprefix('profile-')}.toml")
        return scenario.replace(**({**cls.quick_changes, **changes} if quick else changes)) if (quick or changes) \
            else scenario

    @classmethod
    def from_toml(cls, path: str | Path) -> ProfileScenario:
        """Read a scenario file; ``profile_file`` is read relative to the file's directory."""
        table = read_scenario_table(path)
        kind = table.get("kind", "avalanche")
        if kind != cls.kind:
            raise InputError(f"{path}: kind = {kind!r}; ProfileScenario reads profile scenario files")
        return scenario_from_table(cls, resolve_profile_file(table, Path(path).parent, str(path)), str(path))

    def to_toml(self) -> str:
        """The scenario as a TOML file (every key, with its unit in a comment; the profile inline)."""
        return scenario_to_toml(self, [f"pydem-edu profile scenario {self.name!r}: a section 3 avalanche on your own "
                                       "slope; edit and run with", "  pydem-edu run THIS_FILE.toml --out DIR"],
                                {**UNITS, **PROFILE_UNITS})

    def replace(self, **changes: object) -> ProfileScenario:
        return super().replace(**changes)  # type: ignore[return-value]


PROFILE_UNITS = {"profile": "[x, y] or [x, y, fillet_radius] in m, x increasing, the air above",
                 "release_polygon": "corners [x, y] in m (or release_box)",
                 "release_box": "[x_left, x_right, top_y] in m (or release_polygon)",
                 "window_depth": "m above the bed",
                 "window_height_fraction": "of the drop from the release corner to the lowest ground"}


def resolve_profile_file(table: dict, directory: Path, where: str) -> dict:
    """A [scenario] table with its ``profile_file`` key (if any) replaced by the file's points (read
    relative to ``directory``)."""
    table = dict(table)
    name = table.pop("profile_file", None)
    if name is None:
        return table
    if not isinstance(name, str):
        raise InputError(f"{where}: profile_file = {name!r} must be a file name (a string)")
    if "profile" in table:
        raise InputError(f"{where}: give the profile either inline (profile = [...]) or as profile_file, not both")
    path = Path(name) if Path(name).is_absolute() else directory / name
    table["profile"] = [list(row) for row in read_profile_csv(path)]
    return table


def _numbers(name: str, value: object, rows: bool) -> tuple:
    """``value`` as a tuple of floats, or (``rows``) a tuple of tuples of floats; InputError naming ``name``."""
    def sequence(item: object) -> bool:
        return isinstance(item, list | tuple | np.ndarray)

    def number(item: object) -> bool:
        return isinstance(item, int | float | np.number) and not isinstance(item, bool)

    shape = "a list of [x, y] rows in m" if rows else "a list of numbers in m"
    if not sequence(value) or not all((sequence(item) and all(number(v) for v in item)) if rows else number(item)
                                      for item in value):
        raise InputError(f"{name} = {value!r} must be {shape}")
    return tuple(tuple(float(v) for v in item) for item in value) if rows else tuple(float(v) for v in value)


def _distance_to_polyline(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Each point's distance [m] to the polyline ``line`` (m, 2)."""
    a, b = line[:-1], line[1:]
    ab = b - a
    length2 = np.einsum("ij,ij->i", ab, ab)
    rel = points[:, None, :] - a[None, :, :]
    s = np.clip(np.einsum("pij,ij->pi", rel, ab) / np.where(length2 > 0.0, length2, 1.0), 0.0, 1.0)
    closest = a[None, :, :] + s[..., None] * ab[None, :, :]
    return np.min(np.hypot(*(points[:, None, :] - closest).transpose(2, 0, 1)), axis=1)

