"""Shared fixtures and hypothesis settings."""

import os

import pytest
from hypothesis import HealthCheck, settings

from tests.helpers import TINY_AVALANCHE

settings.register_profile("default", max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("ci", max_examples=20, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else "default")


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
