"""The paper's section 3 set-up: the 45 deg slope geometry (Figure 2, Table 1) and Table 2's models.

``TABLE2`` holds, for each of the 16 models, the parameters (particle type, phi_m, delta, CRd,
CRs) and the paper's results, typed from Banton et al. (2009) Table 2.  ``preset(name)`` looks a
model up ("model1" ... "model15", "model8b"); ``Section3Geometry`` builds the profile walls and the
trapezoidal release box (docs/paper-notes.md, section 3 geometry).  Packing, release, the run to
rest and the measurements are not here: they are in :mod:`pydem_edu.scenarios.avalanche` (the
scenario) and :mod:`pydem_edu.runs.avalanche` (the runner).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field

import numpy as np

from pydem_edu.errors import InputError, UnknownNameError
from pydem_edu.materials import Material
from pydem_edu.walls import Segment, Wall, slope_arc_flat

#: the paper's result columns of Table 2 (t_s [s], zeta, N_d, V_m [m/s], L [m], F [deg], G [deg],
#: sigma [m], Lf [m], Tf [m])
RESULT_COLUMNS = ("t_s", "zeta", "N_d", "V_m", "L", "F", "G", "sigma", "Lf", "Tf")


@dataclass(frozen=True)
class Table2Model:
    """One row of Table 2: parameters and the paper's results (``paper``, keyed by RESULT_COLUMNS)."""

    name: str
    particle_type: str  # "A" discs, "B" clumps, "C" clusters
    phi_m: float  # interparticle friction angle [deg]
    delta: float  # substratum friction angle [deg]
    CRd: float  # coefficient of rebound between particles
    CRs: float  # coefficient of rebound with the substratum
    paper: dict[str, float] = field(default_factory=dict)


def _row(name: str, kind: str, phi: float, delta: float, crd: float, crs: float, *results: float) -> Table2Model:
    return Table2Model(name, kind, phi, delta, crd, crs, dict(zip(RESULT_COLUMNS, results, strict=True)))


TABLE2: dict[str, Table2Model] = {m.name: m for m in (
    #     name       type  phi   delta CRd  CRs   t_s    zeta N_d  V_m   L       F     G     sigma  Lf     Tf
    _row("model1", "A", 25.0, 25.0, 1.0, 1.0, 15.13, 0.2, 47, 46.8, 1195.8, 17.0, 25.7, 139.2, 721.5, 3.4),
    _row("model2", "B", 25.0, 25.0, 1.0, 1.0, 15.02, 0.2, 150, 46.3, 1122.9, 18.0, 29.2, 115.1, 664.8, 4.9),
    _row("model3", "C", 25.0, 25.0, 1.0, 1.0, 15.25, 2.4, 168, 47.5, 842.4, 23.5, 31.9, 58.9, 362.4, 8.3),
    _row("model4", "C", 26.0, 26.0, 1.0, 1.0, 14.00, 1.4, 222, 45.9, 876.0, 22.7, 33.0, 62.0, 423.0, 9.6),
    _row("model5", "C", 27.0, 27.0, 1.0, 1.0, 14.08, 0.7, 190, 44.6, 936.3, 21.3, 33.5, 77.0, 494.7, 9.6),
    _row("model6", "C", 28.0, 28.0, 1.0, 1.0, 14.13, 0.4, 217, 43.7, 935.4, 21.4, 33.4, 88.7, 527.1, 7.2),
    _row("model7", "C", 29.0, 29.0, 1.0, 1.0, 14.23, 0.2, 191, 43.9, 876.9, 22.7, 33.9, 88.4, 467.1, 6.3),
    _row("model8", "C", 30.0, 30.0, 1.0, 1.0, 14.24, 0.2, 211, 43.0, 946.2, 21.1, 33.9, 93.6, 541.5, 6.6),
    _row("model8b", "C", 32.5, 32.5, 1.0, 1.0, 14.30, 0.1, 186, 42.9, 987.6, 20.3, 34.4, 96.6, 607.5, 6.2),
    _row("model9", "C", 35.0, 35.0, 1.0, 1.0, 14.31, 0.1, 151, 43.4, 870.3, 22.8, 34.8, 92.9, 488.4, 6.6),
    _row("model10", "C", 30.0, 25.0, 1.0, 1.0, 13.96, 2.0, 248, 47.5, 789.6, 24.9, 31.9, 56.2, 320.4, 7.9),
    _row("model11", "C", 35.0, 25.0, 1.0, 1.0, 13.98, 1.8, 287, 47.2, 913.8, 21.8, 32.0, 64.2, 443.7, 7.8),
    _row("model12", "C", 35.0, 30.0, 1.0, 1.0, 14.25, 0.1, 196, 42.7, 1029.0, 19.6, 33.9, 98.7, 638.4, 6.1),
    _row("model13", "C", 25.0, 25.0, 0.2, 1.0, 14.91, 2.6, 178, 47.2, 713.7, 27.2, 31.9, 58.9, 253.2, 7.2),
    _row("model14", "C", 25.0, 25.0, 1.0, 0.2, 15.93, 0.2, 142, 38.8, 790.8, 24.8, 38.0, 73.1, 424.8, 8.0),
    _row("model15", "C", 25.0, 25.0, 0.2, 0.2, 18.85, 0.7, 102, 33.3, 538.5, 34.3, 42.6, 29.8, 185.4, 17.9),
)}

#: particle counts filling the box at 18 % porosity (paper section 3.2)
PAPER_PARTICLE_COUNTS = {"A": 2762, "B": 1361, "C": 1735}


def preset(name: str) -> Table2Model:
    """The Table 2 model called ``name``; an UnknownNameError (a KeyError) lists the valid names with a close match."""
    try:
        return TABLE2[name]
    except KeyError:
        close = difflib.get_close_matches(str(name), TABLE2, n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        raise UnknownNameError(f"unknown preset {name!r}.{hint} Valid presets: {', '.join(TABLE2)}") from None


@dataclass(frozen=True)
class Section3Geometry:
    """Figure 2 / Table 1: slope alpha, arc Rc, trapezoid box (Li, Ti, beta) with its upslope base corner at H.

    The horizontal plane is y = 0 from the arc's foot at x = 0; all lengths in m, angles in deg.
    ``slope_above_corner`` is how far the inclined plane rises above the corner (along the
    vertical), ``flat_length`` how far the horizontal plane runs.
    """

    slope_deg: float = 45.0
    arc_radius: float = 45.0
    corner_height: float = 364.6
    box_length: float = 86.7
    box_thickness: float = 17.3
    box_angle_deg: float = 30.0
    slope_above_corner: float = 30.0
    flat_length: float = 1500.0

    def _slope_frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tangent point of slope and arc, unit vector down the slope, unit normal out of it."""
        a = math.radians(self.slope_deg)
        tangent = np.array([-self.arc_radius * math.sin(a), self.arc_radius * (1.0 - math.cos(a))])
        return tangent, np.array([math.cos(a), -math.sin(a)]), np.array([math.sin(a), math.cos(a)])

    @property
    def corner(self) -> np.ndarray:
        """The upslope base corner of the box, at height H: the origin of the runout L."""
        tangent, down, _ = self._slope_frame()
        along = (self.corner_height - tangent[1]) / math.sin(math.radians(self.slope_deg))
        return tangent - along * down

    def box_polygon(self) -> np.ndarray:
        """The trapezoid's vertices (4, 2), counter-clockwise from the upslope base corner."""
        _, down, normal = self._slope_frame()
        c0 = self.corner
        c1 = c0 + self.box_length * down
        inset = self.box_thickness / math.tan(math.radians(self.box_angle_deg))
        if 2.0 * inset >= self.box_length:
            raise InputError(f"box_length = {self.box_length} m is too short for box_thickness = "
                             f"{self.box_thickness} m at box_angle_deg = {self.box_angle_deg}")
        c2 = c1 - inset * down + self.box_thickness * normal
        c3 = c0 + inset * down + self.box_thickness * normal
        return np.array([c0, c1, c2, c3])

    def profile(self, material: Material) -> list[Wall]:
        """Slope -> arc -> flat walls (the substratum)."""
        return slope_arc_flat(self.slope_deg, self.corner_height + self.slope_above_corner, self.arc_radius,
                              self.flat_length, material)

    def box_walls(self, material: Material) -> list[Wall]:
        """The three walls of the box above the slope (downslope side, top, upslope side)."""
        c0, c1, c2, c3 = self.box_polygon()
        return [Segment(c1, c2, material), Segment(c2, c3, material), Segment(c3, c0, material)]
