"""Table 2's presets and the Section 3 geometry (Figure 2, Table 1; docs/paper-notes.md, section 3 geometry)."""

import math

import numpy as np
import pytest

from pydem_edu.scenarios import TABLE2, Section3Geometry, preset
from tests.helpers import BED


def test_sixteen_models_with_the_papers_parameters():
    assert list(TABLE2) == [f"model{k}" for k in range(1, 9)] + ["model8b"] + [f"model{k}" for k in range(9, 16)]
    assert [m.particle_type for m in TABLE2.values()][:3] == ["A", "B", "C"]
    m = preset("model15")
    assert (m.phi_m, m.delta, m.CRd, m.CRs) == (25.0, 25.0, 0.2, 0.2)
    assert preset("model8b").phi_m == 32.5 and preset("model11").delta == 25.0
    assert preset("model1").paper["L"] == 1195.8 and preset("model15").paper["Tf"] == 17.9


def test_fahrboeschung_column_is_atan_h_over_l():
    """Consistency of the typed table with the paper's definition tan F = H / L
    (docs/paper-notes.md, section 3 geometry).

    The printed F is 0.04-0.2 deg above atan(364.6 / L) in every row (as if H were ~366 m, or F
    were rounded up); a typing error would show as a larger miss.
    """
    for model in TABLE2.values():
        f = math.degrees(math.atan(364.6 / model.paper["L"]))
        assert 0.0 < model.paper["F"] - f < 0.25, model.name


def test_unknown_preset_names_the_valid_ones():
    with pytest.raises(KeyError, match=r"Did you mean 'model3'\?.*Valid presets: model1"):
        preset("modle3")


def test_geometry_of_the_box_and_the_profile():
    g = Section3Geometry()
    c0, c1, c2, c3 = g.box_polygon()
    assert c0[1] == pytest.approx(364.6)
    assert np.hypot(*(c1 - c0)) == pytest.approx(86.7)
    assert np.hypot(*(c2 - c3)) == pytest.approx(86.7 - 2 * 17.3 / math.tan(math.radians(30.0)))  # ~26.8 m top
    slope, _arc, _flat = g.profile(BED)
    # the box's base lies on the slope line
    direction = (slope.end - slope.start) / np.hypot(*(slope.end - slope.start))
    for corner in (c0, c1):
        offset = corner - slope.start
        assert abs(offset[0] * direction[1] - offset[1] * direction[0]) < 1e-9
    assert slope.end[1] == pytest.approx(45.0 * (1 - math.cos(math.radians(45.0))))
    x, y = np.array([c0, c1, c2, c3]).T
    area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))  # shoelace
    assert area == pytest.approx(0.5 * (86.7 + 86.7 - 2 * 17.3 / math.tan(math.radians(30.0))) * 17.3)
    assert len(g.box_walls(BED)) == 3
