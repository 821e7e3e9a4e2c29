"""Every tutorial is a py:percent script paired with a notebook; the two hold the same cells, and
the notebook runs in a Jupyter kernel in its quick mode and saves its figure."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import jupytext
import nbformat
import pytest
from nbclient import NotebookClient

TUTORIALS = sorted((Path(__file__).resolve().parents[1] / "tutorials").glob("[0-9][0-9]_*.py"))


def test_there_are_tutorials():
    assert TUTORIALS, "no tutorial found in tutorials/"


def _cells(path: Path) -> list[tuple[str, str]]:
    return [(cell.cell_type, cell.source.strip()) for cell in jupytext.read(path).cells]


@pytest.mark.parametrize("script", TUTORIALS, ids=[p.stem for p in TUTORIALS])
def test_the_notebook_and_the_script_hold_the_same_cells(script):
    """Edit either and run ``jupytext --sync tutorials/[0-9]*.py`` (JupyterLab with jupytext saves both)."""
    notebook = script.with_suffix(".ipynb")
    assert notebook.exists(), f"{notebook.name} is missing: jupytext --sync {script}"
    assert _cells(notebook) == _cells(script), f"{notebook.name} and {script.name} differ: jupytext --sync {script}"
    assert nbformat.read(notebook, as_version=4).metadata["kernelspec"]["name"] == "python3"


@pytest.mark.parametrize("script", TUTORIALS, ids=[p.stem for p in TUTORIALS])
def test_tutorial_notebook_runs_in_quick_mode_and_saves_its_figure(tmp_path, script, monkeypatch):
    """The paired notebook, executed cell by cell in a kernel (as JupyterLab runs it), in quick mode."""
    monkeypatch.setenv("PYDEM_EDU_TUTORIAL_OUT", str(tmp_path))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.delenv("PYDEM_EDU_FULL", raising=False)
    notebook = nbformat.read(script.with_suffix(".ipynb"), as_version=4)
    NotebookClient(notebook, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    figures = list(tmp_path.glob(f"{script.stem[:2]}_*.png"))
    assert figures, f"{script.name} saved no figure named {script.stem[:2]}_*.png in {tmp_path}"


def test_a_tutorial_runs_as_a_script_too(tmp_path):
    """The script form (``python tutorials/01_contact_laws.py``) runs: one, the quickest, as a check."""
    env = {**os.environ, "PYDEM_EDU_TUTORIAL_OUT": str(tmp_path), "MPLBACKEND": "Agg"}
    env.pop("PYDEM_EDU_FULL", None)
    done = subprocess.run([sys.executable, str(TUTORIALS[0])], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert list(tmp_path.glob("01_*.png"))


def test_the_tutorials_write_into_the_repository_root_from_anywhere_inside_it(tmp_path, monkeypatch):
    from pydem_edu.io.files import tutorial_output_directory

    root = Path(__file__).resolve().parents[1]
    monkeypatch.delenv("PYDEM_EDU_TUTORIAL_OUT", raising=False)
    for where in (root, root / "tutorials", root / "tutorials" / "answers"):
        monkeypatch.chdir(where)
        assert tutorial_output_directory() == root / "tutorial_output"
    monkeypatch.chdir(tmp_path)  # outside any clone: the working directory
    assert tutorial_output_directory() == tmp_path.resolve() / "tutorial_output"
    monkeypatch.setenv("PYDEM_EDU_TUTORIAL_OUT", str(tmp_path / "mine"))
    assert tutorial_output_directory() == tmp_path / "mine"


FULL_FROM_RUNS = {"04_particle_shape": ["04_particle_shape.png"],
                  "05_friction": ["05_friction.png", "05_friction_flows.png"],
                  "06_restitution": ["06_restitution.png"]}


@pytest.fixture(scope="module")
def finished_table2_runs(tmp_path_factory, tiny_avalanche_run):
    """A PYDEM_EDU_RUNS directory in which every Table 2 model counts as finished.

    Each is a copy of the tiny avalanche's outputs with the model's own scenario written into its
    metrics.json (what ``run_table2(reuse=True)`` checks), and the paper's V_m and zeta as ours
    (the tiny run's window is empty).  The full tutorials then only read and draw: this tests their
    plumbing, not the physics (docs/results/table2.md has the real runs).
    """
    import json
    import shutil
    from dataclasses import asdict

    from pydem_edu.scenarios.avalanche import AvalancheScenario
    from pydem_edu.scenarios.banton2009 import TABLE2

    runs = tmp_path_factory.mktemp("paper_runs")
    for name in TABLE2:
        shutil.copytree(tiny_avalanche_run, runs / name)
        metrics = json.loads((runs / name / "metrics.json").read_text())
        metrics["scenario"] = json.loads(json.dumps(asdict(AvalancheScenario.from_preset(name))))
        metrics["paper"] = dict(TABLE2[name].paper)
        metrics["ours"].update(V_m=metrics["paper"]["V_m"], zeta=metrics["paper"]["zeta"])
        (runs / name / "metrics.json").write_text(json.dumps(metrics))
    return runs


@pytest.mark.parametrize("stem", FULL_FROM_RUNS)
def test_full_tutorial_reuses_finished_runs_and_draws_from_them(tmp_path, finished_table2_runs, stem):
    env = {**os.environ, "PYDEM_EDU_TUTORIAL_OUT": str(tmp_path), "MPLBACKEND": "Agg", "PYDEM_EDU_FULL": "1",
           "PYDEM_EDU_RUNS": str(finished_table2_runs)}
    script = next(p for p in TUTORIALS if p.stem == stem)
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "reused from" in done.stdout and " done in " not in done.stdout  # nothing was run again
    for figure in FULL_FROM_RUNS[stem]:
        assert (tmp_path / figure).stat().st_size > 0, figure
