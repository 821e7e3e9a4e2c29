"""Shared fixtures and hypothesis settings.

Hypothesis profiles (``HYPOTHESIS_PROFILE`` chooses one; ``ci`` when the ``CI`` variable is set):

* ``default``: 20 examples per property, random each run, failures kept in ``.hypothesis/`` and
  replayed first next time.
* ``ci``: 20 examples, drawn from a seed fixed by the commit being tested (the first 8 hex digits
  of ``git rev-parse HEAD``).  Each commit explores new cases, and a failure is reproduced by
  running the suite again at that commit, or anywhere with the ``--hypothesis-seed`` the report
  header prints; ``print_blob`` adds the ``@reproduce_failure`` line to a failure's report.
  (A derandomized profile, as before, replayed the same 20 cases on every commit for ever.)
"""

import os
import subprocess
from pathlib import Path

import pytest
from hypothesis import HealthCheck, core, settings

from tests.helpers import TINY_AVALANCHE

settings.register_profile("default", max_examples=20, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("ci", max_examples=20, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "default")
settings.load_profile(PROFILE)


def commit_seed() -> int | None:
    """The first 8 hex digits of the checked-out commit as an integer; None outside a git clone."""
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent, capture_output=True,
                              text=True, check=True, timeout=10).stdout.strip()
        return int(head[:8], 16)
    except (OSError, subprocess.SubprocessError, ValueError):
        return None


def pytest_configure(config: pytest.Config) -> None:
    if PROFILE == "ci" and config.getoption("hypothesis_seed", None) is None:
        seed = commit_seed()
        if seed is not None:
            core.global_force_seed = seed  # what ``--hypothesis-seed`` sets


#: modules whose tests take minutes (the tutorial notebooks, the packings, the section 4 heaps), run
#: first: with one worker per core (pytest-xdist), the short tests then fill the gaps instead of
#: one worker finishing a long notebook alone at the end
LONG_MODULES = ("test_tutorials.py", "test_packing.py", "test_section4.py")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    def first_if_long(item: pytest.Item) -> int:
        name = item.path.name
        return LONG_MODULES.index(name) if name in LONG_MODULES else len(LONG_MODULES)

    items.sort(key=first_if_long)  # stable: the order within each module is kept


def pytest_report_header(config: pytest.Config) -> str:
    seed = core.global_force_seed
    origin = "random each run" if seed is None else f"seed {seed} (reproduce: python -m pytest --hypothesis-seed={seed})"
    return f"hypothesis profile {PROFILE!r}: {settings.default.max_examples} examples, {origin}"


@pytest.fixture(scope="session")
def tiny_avalanche_run(tmp_path_factory):
    """The output directory of ``pydem-edu run`` on ``TINY_AVALANCHE`` (every output file)."""
    from pydem_edu.cli import main

    folder = tmp_path_factory.mktemp("tiny")
    scenario = folder / "tiny.toml"
    scenario.write_text(TINY_AVALANCHE)
    out = folder / "out"
    assert main(["run", str(scenario), "--out", str(out)]) == 0
    return out
