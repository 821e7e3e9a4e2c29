"""The command line: the README's demo runs end to end and writes its outputs."""

import json
import subprocess
import sys

import pytest


def test_demo_quick_writes_figure_metrics_and_series(tmp_path):
    out = tmp_path / "demo"
    run = subprocess.run([sys.executable, "-m", "pydem_edu.cli", "demo", "--quick", "--out", str(out)],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    for name in ("avalanche.png", "timeseries.csv", "metrics.json"):
        assert (out / name).stat().st_size > 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["at_rest"] is True
    # the scheme's energy error: measured 7.4e-5 of the dissipated at the automatic dt (the dense
    # collapses of test_conservation.py: 1e-5 to 4e-4, second order); allowed 5e-4
    assert abs(metrics["balance_residual_over_dissipated"]) < 5e-4
    again = subprocess.run([sys.executable, "-m", "pydem_edu.cli", "demo", "--quick", "--out", str(out)],
                           capture_output=True, text=True, timeout=600)
    assert again.returncode == 2 and "--overwrite" in again.stderr


@pytest.mark.parametrize("argv", [["--help"], ["bench", "--help"], ["demo", "--help"]])
def test_help(argv):
    run = subprocess.run([sys.executable, "-m", "pydem_edu.cli", *argv], capture_output=True, text=True)
    assert run.returncode == 0 and "usage" in run.stdout


def test_the_console_gives_each_metric_its_unit_and_says_when_the_paper_is_not_expected(capsys):
    """A run's metrics on the console carry metrics.json's units; a coarse version (particle_scale != 1)
    beside the paper's Table 2 says that its columns are not expected to match."""
    from pydem_edu.cli import _print_metrics

    metrics = {"stop_reason": "at rest", "wall_time_s": {"total": 30.0}, "scenario": {"particle_scale": 3.0},
               "ours": {"L": 1098.2, "zeta": 0.58, "N_d": 95, "V_m": 3.2}, "paper": {"L": 842.4, "zeta": 2.4,
                                                                                    "N_d": 168, "V_m": 47.5},
               "units": {"L": "m", "zeta": "1", "N_d": "particles", "V_m": "m/s"}}
    _print_metrics("model3", metrics)
    out = capsys.readouterr().out
    assert "L = 1098 m   (paper 842.4 m)" in out and "V_m = 3.2 m/s   (paper 47.5 m/s)" in out
    assert "zeta = 0.58   (paper 2.4)" in out and "N_d = 95 particles   (paper 168)" in out
    assert "3 times the paper's size: a coarse version, not expected to match" in out
    metrics["scenario"]["particle_scale"] = 1.0
    _print_metrics("model3", metrics)
    assert "coarse version" not in capsys.readouterr().out


def test_every_command_has_a_description_an_example_that_parses_and_help_for_each_option(capsys):
    import argparse
    import shlex

    from pydem_edu.cli import build_parser

    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, command in commands.choices.items():
        assert command.description and len(command.description) > 40, name
        assert command.epilog.startswith("example:\n  pydem-edu "), name
        for line in command.epilog.splitlines()[1:]:  # each example is a valid command line for this parser
            words = shlex.split(line.strip().split(" > ")[0])  # without a shell redirection
            assert words[0] == "pydem-edu" and words[1] == name, line
            parser.parse_args(words[1:])
        for action in command._actions:
            assert action.help or isinstance(action, argparse._HelpAction), (name, action.option_strings or action.dest)
    with pytest.raises(SystemExit) as stop:
        parser.parse_args(["--version"])
    assert stop.value.code == 0 and capsys.readouterr().out.startswith("pydem-edu ")
