"""The step profiler that docs/performance.md quotes runs, names the stages' functions and refuses bad input."""

import pytest

from pydem_edu.benchmarks.profile_collapse import main, profile_collapse


@pytest.mark.parametrize("kernel, hot_function", [("numpy", "disc_pairs"), ("compiled", "leapfrog_steps")])
def test_the_profile_reports_the_kernels_own_functions(kernel, hot_function):
    report = profile_collapse(kernel, side=4, warm=20, steps=30)
    assert report.startswith(f"kernel {kernel}, N = 16: steps 20-50 in ")
    assert "tottime" in report and hot_function in report


@pytest.mark.parametrize("argv, named", [(["numpy", "--side", "0"], "--side = 0"),
                                         (["compiled", "--steps", "-3"], "--steps = -3"),
                                         (["numpy", "--warm", "-1"], "--warm = -1")])
def test_bad_sizes_are_refused_by_name(argv, named, capsys):
    with pytest.raises(SystemExit):
        main(argv)
    assert named in capsys.readouterr().err
