"""A user's mistake on the command line gets one line naming the parameter, file or value, never a traceback.

Exit status 2 for bad input (a missing, unreadable or malformed file, a bad value, an unknown name,
an existing file given as an output directory), 1 for a run that fails (the run's records up to
the failure are kept, and the line says where).  Each case runs ``pydem_edu.cli.main`` in this
process and reads what it wrote to stderr.
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import pytest

from pydem_edu.cli import main
from pydem_edu.errors import PydemError
from pydem_edu.sweeps.index import SweepIndex
from tests.helpers import TINY_AVALANCHE

#: TINY_AVALANCHE with an overlap limit that its release overruns within a few hundred steps
#: (grains hitting the bed at a few m/s overlap by more than 5 % of their radius)
FAILING_AVALANCHE = TINY_AVALANCHE.replace("max_settle_time = 0.5", "max_settle_time = 0.3") \
    + "max_overlap_fraction = 0.05\n"


def run_cli(capsys, *argv) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def error_line(err: str, command: str) -> str:
    """The only line on stderr: ``pydem-edu COMMAND: error: ...``."""
    assert "Traceback" not in err, err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"pydem-edu {command}: error: "), err
    return lines[0]


def last_error_line(err: str, command: str) -> str:
    """A run logs its progress to stderr; its error is one line, the last, and the only error line."""
    assert "Traceback" not in err, err
    lines = err.splitlines()
    errors = [line for line in lines if f"pydem-edu {command}: error:" in line]
    assert len(errors) == 1 and lines[-1] == errors[0], err
    assert lines[-1].startswith(f"pydem-edu {command}: error: "), err
    return lines[-1]


@pytest.fixture
def afile(tmp_path):
    path = tmp_path / "afile"
    path.write_text("not a directory\n")
    return path


@pytest.fixture
def tiny_toml(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY_AVALANCHE)
    return path


# ---------------------------------------------------------------- (a) a run that fails
def test_a_run_that_fails_is_one_line_exit_1_and_keeps_its_records(tmp_path, capsys):
    scenario = tmp_path / "soft.toml"
    scenario.write_text(FAILING_AVALANCHE)
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "run", scenario, "--out", out, "--no-vtk", "--no-animation")
    assert code == 1
    line = last_error_line(err, "run")
    assert "exceeds max_overlap_fraction = 0.05" in line and "at step" in line
    assert str(out) in line and "timeseries.csv" in line and "failure.json" in line
    with (out / "timeseries.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) >= 2 and float(rows[0]["time_s"]) == 0.0  # the samples recorded after release
    failure = json.loads((out / "failure.json").read_text())
    assert failure["step"] > 0 and "max_overlap_fraction" in failure["error"]
    assert failure["scenario"]["max_overlap_fraction"] == 0.05
    assert not (out / "metrics.json").exists()  # not a finished run: sweeps and table2 --reuse would take it


def test_a_sweep_whose_run_fails_exits_1_with_one_error_line(tmp_path, capsys):
    (tmp_path / "soft.toml").write_text(FAILING_AVALANCHE)
    study = tmp_path / "study.toml"
    study.write_text('[sweep]\nbase = "soft.toml"\n[[runs]]\nseed = 0\n')
    code, out, err = run_cli(capsys, "sweep", study, "--workers", 1)
    assert code == 1 and "1 failed" in out
    line = last_error_line(err, "sweep")
    assert "1 of 1 runs failed" in line and "sweep-report" in line and str(tmp_path / "study") in line
    (run_dir,) = (tmp_path / "study" / "runs").iterdir()
    assert (run_dir / "failure.json").exists() and (run_dir / "timeseries.csv").exists()


def test_table2_with_a_failed_model_exits_1(tmp_path, capsys, monkeypatch):
    import pydem_edu.runs.table2 as table2
    from pydem_edu.errors import SimulationError

    def failing(scenario, out, **options):
        raise SimulationError("overlap of 0.9 m exceeds max_overlap_fraction = 0.05", step=12, time=0.5)

    monkeypatch.setattr(table2, "pack", lambda *args, **kwargs: None)
    monkeypatch.setattr(table2, "run_avalanche", failing)  # inherited by the forked worker
    code, _, err = run_cli(capsys, "table2", "--out", tmp_path / "t2", "--models", "2", "--quick", "--workers", 1)
    assert code == 1
    line = error_line(err, "table2")
    assert "model2" in line and "max_overlap_fraction" in line and str(tmp_path / "t2" / "table2.md") in line


# ---------------------------------------------------------------- (b) an existing file as an output directory
@pytest.mark.parametrize("command", [
    ["run", "model3", "--quick", "--out", "{file}"],
    ["run", "exp87", "--quick", "--out", "{file}"],
    ["run", "model3", "--quick", "--out", "{file}", "--resume"],
    ["run", "{tiny}", "--out", "{tmp}/out", "--cache", "{file}"],
    ["repose", "--material", "glass", "--out", "{file}"],
    ["section4", "--out", "{file}"],
    ["table2", "--out", "{file}", "--models", "2"],
    ["table2", "--out", "{tmp}/t2", "--models", "2", "--runs-dir", "{file}"],
    ["sweep", "{sweep}", "--out", "{file}"],
])
def test_an_existing_file_as_output_directory(command, tmp_path, afile, tiny_toml, capsys):
    sweep = tmp_path / "study.toml"
    sweep.write_text('[sweep]\nbase = "model3"\nquick = true\n[[runs]]\nseed = 1\n')
    argv = [a.format(file=afile, tmp=tmp_path, tiny=tiny_toml, sweep=sweep) for a in command]
    code, _, err = run_cli(capsys, *argv)
    assert code == 2
    line = error_line(err, command[0])
    assert str(afile) in line and "not a directory" in line
    assert afile.read_text() == "not a directory\n"


# ---------------------------------------------------------------- (c) a TOML syntax error
@pytest.mark.parametrize("command", [
    ["run", "{bad}", "--out", "{tmp}/out"],
    ["scenario", "{bad}"],
    ["sweep", "{sweep}"],  # the sweep's base scenario file is the broken one
])
def test_a_toml_syntax_error_names_the_file_and_the_line(command, tmp_path, capsys):
    bad = tmp_path / "broken.toml"
    bad.write_text('[scenario]\npreset = "model2"\nkn = = 3\n')
    sweep = tmp_path / "study.toml"
    sweep.write_text('[sweep]\nbase = "broken.toml"\n[[runs]]\nseed = 1\n')
    code, _, err = run_cli(capsys, *[a.format(bad=bad, tmp=tmp_path, sweep=sweep) for a in command])
    assert code == 2
    line = error_line(err, command[0])
    assert str(bad) in line and "line 3" in line


# ---------------------------------------------------------------- other input files
@pytest.mark.parametrize("command", [["run", "{path}", "--out", "{tmp}/out"], ["scenario", "{path}"], ["sweep", "{path}"]])
def test_an_input_file_that_is_a_directory(command, tmp_path, capsys):
    folder = tmp_path / "scenario.toml"
    folder.mkdir()
    code, _, err = run_cli(capsys, *[a.format(path=folder, tmp=tmp_path) for a in command])
    assert code == 2
    line = error_line(err, command[0])
    assert str(folder) in line and "directory" in line


def test_a_corrupt_checkpoint_is_named(tmp_path, tiny_toml, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "checkpoint.npz").write_text("garbage\n")
    code, _, err = run_cli(capsys, "run", tiny_toml, "--out", out, "--resume")
    assert code == 2
    line = error_line(err, "run")
    assert str(out / "checkpoint.npz") in line and "without --resume" in line


def test_a_corrupt_sweep_index_is_named(tmp_path, capsys):
    (tmp_path / "index.sqlite").write_text("not a database\n")
    code, _, err = run_cli(capsys, "sweep-report", tmp_path)
    assert code == 2
    assert str(tmp_path / "index.sqlite") in error_line(err, "sweep-report")


def test_a_corrupt_section4_json_is_named(tmp_path, capsys):
    (tmp_path / "section4.json").write_text("{not json\n")
    code, _, err = run_cli(capsys, "section4", "--out", tmp_path, "--rerender")
    assert code == 2
    line = error_line(err, "section4")
    assert str(tmp_path / "section4.json") in line and "line 1" in line


# ---------------------------------------------------------------- unknown names
def _sweep_directory(tmp_path):
    tmp_path.mkdir()
    index = SweepIndex(tmp_path)
    index.add("k1", 0, {"seed": 1}, "runs/k1")
    index.set_done("k1", {"L": 1.0, "F": 2.0}, 1.0)
    index.close()
    return tmp_path


@pytest.mark.parametrize("command, words", [
    (["run", "exp99", "--out", "{tmp}/out"], ["'exp99'", "exp87", "model1", ".toml"]),
    (["scenario", "model99"], ["'model99'", "model9", "model15"]),
    (["run", "{unknown}", "--out", "{tmp}/out"], ["'phi'", "phi_m", "unknown.toml"]),
    (["sweep", "{sweep}"], ["'phi'", "phi_m", "study.toml"]),
    (["sweep-report", "{index}", "--x", "nope"], ["'nope'", "seed"]),
    (["sweep-report", "{index}", "--metrics", "L,nope"], ["'nope'", "F"]),
])
def test_an_unknown_name_is_named_with_the_valid_ones(command, words, tmp_path, capsys):
    unknown = tmp_path / "unknown.toml"
    unknown.write_text('[scenario]\npreset = "model2"\nphi = 30.0\n')
    sweep = tmp_path / "study.toml"
    sweep.write_text('[sweep]\nbase = "model3"\n[grid]\nphi = [30.0]\n')
    index = _sweep_directory(tmp_path / "sweep") if "sweep-report" in command else None
    argv = [a.format(tmp=tmp_path, unknown=unknown, sweep=sweep, index=index) for a in command]
    code, _, err = run_cli(capsys, *argv)
    assert code == 2
    line = error_line(err, command[0])
    message = line.split(": error: ", 1)[1]
    assert not message.startswith(("'", '"')), line  # the message itself, not the repr of a KeyError
    for word in words:
        assert word in line


# ---------------------------------------------------------------- bad values
@pytest.mark.parametrize("command, words", [
    (["repose", "--material", "glass", "--seeds", "0", "--out", "{tmp}/r"], ["--seeds", "0"]),
    (["repose", "--material", "glass", "--calibrate", "95", "--out", "{tmp}/r"], ["--calibrate", "95"]),
    (["section4", "--out", "{tmp}/s", "--seeds", "0", "--rerender"], ["--seeds", "0"]),
    (["sweep", "{sweep}", "--workers", "-1"], ["workers", "-1"]),
    (["bench", "--sizes", "a"], ["--sizes", "'a'"]),
    (["bench", "--sizes", "0", "--steps", "10", "--repeats", "1"], ["--sizes", "0"]),
    (["bench", "--sizes", "2", "--kernel", "foo", "--steps", "10", "--repeats", "1"], ["--kernel", "'foo'", "numpy"]),
    (["bench", "--sizes", "2", "--steps", "0", "--repeats", "1"], ["--steps", "0"]),
    (["bench", "--sizes", "2", "--steps", "10", "--repeats", "0"], ["--repeats", "0"]),
    (["bench", "--sizes", "2", "--steps", "10", "--repeats", "1", "--skin", "wide"], ["--skin", "'wide'", "engine"]),
    (["bench", "--sizes", "2", "--steps", "10", "--repeats", "1", "--skin", "-1"], ["--skin", "'-1'", "> 0"]),
    (["bench", "--sizes", "2", "--steps", "10", "--repeats", "1", "--threads", "0"], ["--threads", "0"]),
    (["bench", "--sizes", "2", "--steps", "10", "--repeats", "1", "--threads", "1,two"], ["--threads", "'1,two'"]),
    # values refused by the library (an InputError), not by the command line itself
    (["repose", "--material", "glass", "--phi-m", "95", "--out", "{tmp}/r"], ["phi_m = 95.0 deg", "[0, 90)"]),
    (["repose", "--material", "glass", "--pour-damping", "1", "--out", "{tmp}/r"], ["pour_damping = 1.0", "[0, 1)"]),
    (["repose", "--material", "glass", "--base-disc-factor", "0", "--out", "{tmp}/r"], ["base_disc_factor = 0.0"]),
    (["repose", "--material", "glass", "--quick", "--count", "5", "--out", "{tmp}/r"], ["count = 5", ">= 20"]),
    (["section4", "--out", "{tmp}/r", "--workers", "0"], ["workers = 0", ">= 1"]),
    (["table2", "--out", "{tmp}/r", "--models", "2", "--workers", "0"], ["workers = 0", ">= 1"]),
    (["run", "exp87", "--quick", "--resume", "--out", "{tmp}/r"], ["no checkpoint to resume from", "checkpoint.npz"]),
])
def test_a_bad_value_is_named_before_anything_runs(command, words, tmp_path, capsys):
    sweep = tmp_path / "study.toml"
    sweep.write_text('[sweep]\nbase = "model3"\nquick = true\n[[runs]]\nseed = 1\n')
    code, out, err = run_cli(capsys, *[a.format(tmp=tmp_path, sweep=sweep) for a in command])
    assert code == 2 and out == ""
    line = error_line(err, command[0])
    for word in words:
        assert word in line
    assert not (tmp_path / "r").exists() and not (tmp_path / "study").exists()  # nothing made before the check


@pytest.mark.parametrize("line, words", [
    ("kn = 1500.0", ["kn = 1500 N/m", "smallest workable stiffness is kn = kn_bed = ", "Table 1"]),
    ("phi_m = 95.0", ["phi_m = 95.0 deg", "[0, 90)"]),
])
def test_a_bad_value_in_a_scenario_file_names_the_file_and_runs_nothing(line, words, tmp_path, capsys):
    """Table 1's printed stiffness in a scenario file is refused before packing (it packed for 600
    steps and died with a traceback inside REDF); the line names the file, the value and the fix."""
    path = tmp_path / "mine.toml"
    path.write_text(f'[scenario]\npreset = "model3"\n{line}\n')
    code, _, err = run_cli(capsys, "run", path, "--out", tmp_path / "out")
    assert code == 2
    message = error_line(err, "run")
    assert str(path) in message
    for word in words:
        assert word in message
    assert not (tmp_path / "out").exists()


# ---------------------------------------------------------------- a bug is not an input error
#: each command and a library function its handler calls (looked up when the handler runs)
HANDLER_CALLS = [
    (["run", "model3", "--out", "{tmp}/out"], "pydem_edu.scenarios.kinds", "load_scenario"),
    (["scenario", "model3"], "pydem_edu.scenarios.kinds", "load_scenario"),
    (["table2", "--out", "{tmp}/t2", "--models", "2"], "pydem_edu.runs.table2", "run_table2"),
    (["repose", "--material", "glass", "--out", "{tmp}/r"], "pydem_edu.runs.repose", "write_repose_study"),
    (["section4", "--out", "{tmp}/s"], "pydem_edu.runs.section4", "run_section4"),
    (["sweep", "{tmp}/study.toml"], "pydem_edu.sweeps", "run_sweep"),
    (["sweep-report", "{tmp}"], "pydem_edu.sweeps", "sweep_report"),
    (["table2-ensemble", "{tmp}"], "pydem_edu.runs.table2_ensemble", "read_ensemble"),
    (["demo", "--out", "{tmp}/d"], "pydem_edu.runs.demo", "run_demo"),
    (["bench", "--sizes", "2", "--steps", "10", "--repeats", "1"], "pydem_edu.benchmarks.throughput", "run"),
]


@pytest.mark.parametrize("command, module, function", HANDLER_CALLS, ids=[c[0][0] for c in HANDLER_CALLS])
@pytest.mark.parametrize("error", [ValueError, KeyError, TypeError])
def test_a_bug_in_the_library_propagates_with_its_traceback(command, module, function, error, tmp_path, capsys,
                                                            monkeypatch):
    """A plain ValueError (KeyError, TypeError) from inside the library is a bug, not the user's
    mistake: ``main`` lets it through (the console script then prints its traceback) instead of
    turning it into a one-line "error: bug" and exit status 2."""
    import importlib

    def broken(*args, **kwargs):
        raise error("bug")

    monkeypatch.setattr(importlib.import_module(module), function, broken)
    with pytest.raises(error) as raised:
        main([a.format(tmp=tmp_path) for a in command])
    assert str(raised.value) in ("bug", "'bug'") and not isinstance(raised.value, PydemError)
    assert "error: bug" not in capsys.readouterr().err


def test_the_console_script_shows_a_bug_as_a_traceback(tmp_path):
    """The same through the interpreter, as a user runs it: a traceback ending in the ValueError,
    exit status 1 (Python's own for an uncaught exception), not our one line with status 2."""
    script = ("import sys, pydem_edu.scenarios.kinds as kinds\n"
              "def broken(*args, **kwargs):\n"
              "    raise ValueError('bug')\n"
              "kinds.load_scenario = broken\n"
              "from pydem_edu.cli import main\n"
              "sys.exit(main(['scenario', 'model3']))\n")
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert run.returncode == 1, run.stderr
    assert "Traceback (most recent call last)" in run.stderr and run.stderr.rstrip().endswith("ValueError: bug")
    assert "pydem-edu scenario: error:" not in run.stderr


def test_the_same_bad_value_is_still_one_line_through_the_console_script(tmp_path):
    run = subprocess.run([sys.executable, "-m", "pydem_edu.cli", "repose", "--material", "glass", "--phi-m", "95",
                          "--out", str(tmp_path / "r")], capture_output=True, text=True, timeout=300)
    assert run.returncode == 2
    line = error_line(run.stderr, "repose")
    assert "phi_m = 95.0 deg is outside the allowed range [0, 90) deg" in line
