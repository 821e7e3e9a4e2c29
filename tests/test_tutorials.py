"""Every tutorial runs as a script in its quick mode and saves its figure."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

TUTORIALS = sorted((Path(__file__).resolve().parents[1] / "tutorials").glob("[0-9][0-9]_*.py"))


def test_there_are_tutorials():
    assert TUTORIALS, "no tutorial found in tutorials/"


@pytest.mark.parametrize("script", TUTORIALS, ids=[p.stem for p in TUTORIALS])
def test_tutorial_runs_in_quick_mode_and_saves_its_figure(tmp_path, script):
    env = {**os.environ, "PYDEM_EDU_TUTORIAL_OUT": str(tmp_path), "MPLBACKEND": "Agg"}
    env.pop("PYDEM_EDU_FULL", None)
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    figures = list(tmp_path.glob(f"{script.stem[:2]}_*.png"))
    assert figures, f"{script.name} saved no figure named {script.stem[:2]}_*.png in {tmp_path}"
