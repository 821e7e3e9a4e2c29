"""Progress that does not mislead: a bound is said to be a bound, no ETA from the first instants, no
carriage returns in a log file."""

from __future__ import annotations

from types import SimpleNamespace

from pydem_edu.progress import ProgressBar
from pydem_edu.sweeps.runner import _Progress


def test_a_run_that_stops_at_rest_shows_its_bound_as_a_bound(capsys):
    sim = SimpleNamespace(time=15.0, dt=0.01, step_count=1500)
    bar = ProgressBar(sim, total_steps=15000, limit=True)  # max_duration 150 s; at rest sooner, usually
    bar.update(1500, elapsed=20.0)
    line = capsys.readouterr().err
    assert "t = 15 s of at most 150 s (it stops earlier once at rest)" in line
    assert "at most 180 s to go" in line and "%" not in line  # no bar filling towards the bound


def test_no_eta_from_the_first_instants(capsys):
    sim = SimpleNamespace(time=1e-4, dt=1e-4, step_count=1)
    ProgressBar(sim, total_steps=10**7).update(1, elapsed=20.0)  # 1e-7 of the way: its rate is noise
    line = capsys.readouterr().err
    assert "ETA ..." in line and "e+" not in line
    sim.time = 1.0
    ProgressBar(sim, total_steps=1000).update(100, elapsed=20.0)
    assert "ETA  180.0 s" in capsys.readouterr().err


def test_a_sweeps_progress_in_a_log_file_is_lines_not_carriage_returns(capsys):
    progress = _Progress(total=4, concurrency=2, enabled=True)
    progress.show({"done": 0}, running=2)
    progress.show({"done": 0}, running=2)  # nothing changed: no new line
    progress.show({"done": 1}, running=2)
    err = capsys.readouterr().err
    assert "\r" not in err
    assert err.splitlines() == ["[                              ] 0/4 done, 2 running, 0 failed",
                                "[#######                       ] 1/4 done, 2 running, 0 failed"]
