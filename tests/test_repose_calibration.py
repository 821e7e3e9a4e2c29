"""The fit-and-predict test of a heap procedure (pydem_edu.measure.calibration, pydem-edu repose-fit)."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from pydem_edu.cli import main
from pydem_edu.measure.calibration import MeanCurve, first_crossing, fit_and_predict, heap_curves, read_curve


def test_first_crossing_and_reading_the_mean_curve():
    x, means = [0.0, 0.2, 0.4], [16.0, 26.0, 30.0]
    assert first_crossing(x, means, 28.0) == pytest.approx(0.3)
    assert first_crossing(x, means, 26.0) == pytest.approx(0.2)
    assert first_crossing(x, means, 31.0) is None  # never reached
    assert first_crossing(x, means, 10.0) is None  # already above at the first value: no crossing
    assert first_crossing(x, means, 16.0) == 0.0
    assert first_crossing([0.0, 0.1, 0.2], [20.0, 30.0, 25.0], 28.0) == pytest.approx(0.08)  # the first of two
    assert read_curve(x, means, 0.3) == pytest.approx(28.0)
    assert read_curve(x, means, None) is None and read_curve(x, means, 0.5) is None


def _curve(x, means, spread=0.0, n=5):
    offsets = np.linspace(-spread, spread, n)
    return MeanCurve(tuple(x), tuple(np.asarray(m + offsets) for m in means))


def test_a_procedure_that_predicts_and_one_that_does_not():
    """Glass rising 16 -> 30 deg and vestolen 5.5 deg above it everywhere: the chi fitted on glass
    (28 deg at 0.3) predicts vestolen at 33.5 exactly, every resampling within the target when the
    packings agree; vestolen 10 deg above misses by +4.5 deg, no draw within the target."""
    x = [0.0, 0.2, 0.4]
    glass = _curve(x, [16.0, 26.0, 30.0])
    close = fit_and_predict(glass, _curve(x, [21.5, 31.5, 35.5]), 28.0, 33.5, draws=50)
    assert close.x_fit == pytest.approx(0.3) and close.predicted_deg == pytest.approx(33.5)
    assert close.predicts and close.share_in_target == 1.0 and close.draws_predicted == 50
    far = fit_and_predict(glass, _curve(x, [26.0, 36.0, 40.0]), 28.0, 33.5, draws=50)
    assert far.miss_deg == pytest.approx(4.5) and not far.predicts and far.share_in_target == 0.0
    noisy = fit_and_predict(_curve(x, [16.0, 26.0, 30.0], spread=2.0), _curve(x, [21.5, 31.5, 35.5], spread=2.0),
                            28.0, 33.5, draws=400, seed=3)
    assert noisy.x_range[0] < 0.3 < noisy.x_range[1] and 0.0 < noisy.share_in_target < 1.0
    unreached = fit_and_predict(glass, glass, 45.0, 33.5, draws=20)
    assert unreached.x_fit is None and unreached.predicted_deg is None and not unreached.predicts
    with pytest.raises(ValueError, match="draws"):
        fit_and_predict(glass, glass, 28.0, 33.5, draws=0)


def _write_report(path, rows, columns=("position", "status", "base", "pour_damping", "seed", "angle_deg", "at_rest")):
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow({c: row.get(c, "") for c in columns})


def _rows(base, chi, angles, **extra):
    return [{"status": "done", "base": base, "pour_damping": chi, "seed": s, "angle_deg": a, "at_rest": "True",
             **extra} for s, a in enumerate(angles)]


def test_heap_curves_read_the_sweep_reports(tmp_path):
    """Done heaps at rest only; --where applies to the tables that have the column; a heap met
    twice is refused."""
    first = tmp_path / "a.csv"
    rows = (_rows("heap-glass", 0.0, [15.0, 17.0]) + _rows("heap-glass", 0.2, [26.0, 27.0])
            + [{"status": "failed", "base": "heap-glass", "pour_damping": 0.4, "seed": 0, "angle_deg": "", "at_rest": ""},
               {"status": "done", "base": "heap-glass", "pour_damping": 0.4, "seed": 1, "angle_deg": 99.0,
                "at_rest": "False"}])
    _write_report(first, rows)
    second = tmp_path / "b.csv"
    _write_report(second, _rows("heap-vestolen", 0.0, [21.0], outlet=1.0) + _rows("heap-vestolen", 0.2, [30.0], outlet=0.7),
                  columns=("position", "status", "base", "pour_damping", "seed", "angle_deg", "at_rest", "outlet"))
    curves = heap_curves([first, second], "pour_damping", {"outlet": "1.0"})
    assert curves["heap-glass"].x == (0.0, 0.2) and curves["heap-glass"].means() == pytest.approx([16.0, 26.5])
    assert curves["heap-vestolen"].x == (0.0,)
    with pytest.raises(ValueError, match="twice"):
        heap_curves([first, first], "pour_damping")
    with pytest.raises(ValueError, match="column x = 'CRd'"):
        heap_curves([first], "CRd")


def test_the_repose_fit_command(tmp_path, capsys):
    table = tmp_path / "report.csv"
    _write_report(table, _rows("heap-glass", 0.0, [15.0, 17.0]) + _rows("heap-glass", 0.4, [29.0, 31.0])
                  + _rows("heap-vestolen", 0.0, [20.0, 22.0]) + _rows("heap-vestolen", 0.4, [34.0, 36.0]))
    out = tmp_path / "fit.md"
    assert main(["repose-fit", str(table), "--draws", "100", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert text == out.read_text()
    assert "| heap-glass | 16.0 ± 1.4 (2) | 30.0 ± 1.4 (2) |" in text
    # glass reaches 28 at 0.4 * 12/14; vestolen read there: 21 + 14 * 12/14 = 33
    assert "| heap-glass (28°) | 0.343" in text and "33.0°" in text and "-0.5°" in text
    assert main(["repose-fit", str(table), "--where", "nonsense"]) == 2
    assert "[BASE:]COLUMN=VALUE" in capsys.readouterr().err
    one = tmp_path / "one.csv"
    _write_report(one, _rows("heap-glass", 0.0, [15.0]))
    assert main(["repose-fit", str(one)]) == 2
    assert "need two" in capsys.readouterr().err


def test_a_filter_for_one_material_counts_a_missing_column_as_the_default(tmp_path):
    """--where heap-glass:CRd=0.37 keeps glass only where CRd is 0.37; heap-vestolen:CRd= keeps
    vestolen only at its default (a table without the column, or an empty value)."""
    varied = tmp_path / "crd.csv"
    columns = ("position", "status", "base", "pour_damping", "seed", "angle_deg", "at_rest", "CRd")
    _write_report(varied, _rows("heap-glass", 0.1, [20.0, 22.0], CRd=0.37) + _rows("heap-glass", 0.1, [30.0], CRd=0.6)
                  + _rows("heap-vestolen", 0.1, [40.0], CRd=0.85), columns=columns)
    default = tmp_path / "default.csv"
    _write_report(default, _rows("heap-glass", 0.1, [25.0]) + _rows("heap-vestolen", 0.1, [33.0, 35.0]))
    curves = heap_curves([varied, default], "pour_damping", {"heap-glass:CRd": "0.37", "heap-vestolen:CRd": ""})
    assert curves["heap-glass"].means() == pytest.approx([21.0])
    assert curves["heap-vestolen"].means() == pytest.approx([34.0])


def test_a_column_fixed_by_the_sweep_is_given_with_default(tmp_path, capsys):
    """A sweep that fixed pour_damping in [scenario] reports no such column: --default gives it."""
    fixed = tmp_path / "fixed.csv"
    _write_report(fixed, _rows("heap-glass", "", [26.0, 28.0]) + _rows("heap-vestolen", "", [31.0, 33.0]),
                  columns=("position", "status", "base", "seed", "angle_deg", "at_rest"))
    grid = tmp_path / "grid.csv"
    _write_report(grid, _rows("heap-glass", 0.4, [30.0, 32.0]) + _rows("heap-vestolen", 0.4, [35.0, 37.0]))
    curves = heap_curves([fixed, grid], "pour_damping", defaults={"pour_damping": "0.3"})
    assert curves["heap-glass"].x == (0.3, 0.4) and curves["heap-glass"].means() == pytest.approx([27.0, 31.0])
    with pytest.raises(ValueError, match="column x = 'pour_damping'"):
        heap_curves([fixed], "pour_damping")
    assert main(["repose-fit", str(fixed), str(grid), "--default", "pour_damping=0.3", "--draws", "10"]) == 0
    assert "| heap-glass (28°) | 0.325" in capsys.readouterr().out
    assert main(["repose-fit", str(grid), "--default", "oops"]) == 2
