"""The kinds of scenario (pydem_edu/scenarios/kinds.py): one protocol, one file format, one registry.

Every preset of every kind goes through its TOML file and back unchanged; a file names its kind;
the CLI and the sweeps find a kind registered by a third party with no edit anywhere else.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from typing import ClassVar

import pytest

from pydem_edu.cli import main
from pydem_edu.errors import UnknownNameError
from pydem_edu.runs.repose import run_repose
from pydem_edu.scenarios import kinds
from pydem_edu.scenarios.avalanche import AvalancheScenario
from pydem_edu.scenarios.chute import ChuteScenario
from pydem_edu.scenarios.kinds import ScenarioKind, all_presets, load_scenario, register_scenario_kind
from pydem_edu.scenarios.profile import ProfileScenario
from pydem_edu.scenarios.repose import ReposeScenario
from pydem_edu.sweeps.spec import load_sweep


@pytest.mark.parametrize("quick", [False, True], ids=["full", "quick"])
@pytest.mark.parametrize("preset", list(all_presets()))
def test_every_preset_goes_through_its_file_unchanged(tmp_path, preset, quick):
    scenario = load_scenario(preset, quick=quick)
    assert scenario.name == preset
    path = tmp_path / "scenario.toml"
    path.write_text(scenario.to_toml())
    assert load_scenario(str(path)) == scenario
    assert type(scenario).from_toml(path) == scenario


def test_the_kinds_and_their_classes():
    assert {name: kind.scenario_class for name, kind in kinds.scenario_kinds().items()} == {
        "avalanche": AvalancheScenario, "chute": ChuteScenario, "heap": ReposeScenario, "profile": ProfileScenario}
    assert load_scenario("exp97", quick=True).particle_scale == 2.0  # the chute's own quick version
    assert load_scenario("heap-glass").material == "glass"


def test_the_cli_prints_and_runs_any_kind_from_a_file(tmp_path, capsys):
    assert main(["scenario", "exp87"]) == 0
    text = capsys.readouterr().out
    assert 'kind = "chute"' in text
    path = tmp_path / "chute.toml"
    path.write_text(text.replace("phi_m = 28.5", "phi_m = 30.0"))
    assert load_scenario(str(path)) == ChuteScenario.from_preset("exp87", phi_m=30.0)
    heap = tmp_path / "heap.toml"
    heap.write_text(ReposeScenario.from_preset("heap-glass", quick=True, count=60).to_toml())
    assert main(["run", str(heap), "--out", str(tmp_path / "out")]) == 0  # the heap kind's own driver
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["scenario"]["material"] == "glass" and metrics["scenario"]["count"] == 60
    measurement, _ = run_repose(ReposeScenario.from_preset("heap-glass", quick=True, count=60))
    assert metrics["ours"]["angle_deg"] == measurement["angle_deg"]  # the same heap (deterministic)
    assert metrics["paper"] == {"angle_deg": 28.0}  # glass at the paper's phi_m = 26 deg
    assert (tmp_path / "out" / "repose.png").stat().st_size > 0
    assert "angle_deg" in capsys.readouterr().out


def test_a_file_of_an_unknown_kind_or_the_wrong_kind_is_refused(tmp_path):
    path = tmp_path / "odd.toml"
    path.write_text('[scenario]\nkind = "chutes"\n')
    with pytest.raises(UnknownNameError, match="Did you mean 'chute'"):
        load_scenario(str(path))
    path.write_text(ChuteScenario().to_toml())
    with pytest.raises(ValueError, match="AvalancheScenario reads avalanche scenario files"):
        AvalancheScenario.from_toml(path)
    path.write_text('[scenario]\nkind = "heap"\npreset = "heap-glass"\ncount = 10\n')
    with pytest.raises(ValueError, match="count = 10 must be an integer >= 20"):
        load_scenario(str(path))


@dataclass(frozen=True)
class SteepAvalanche(AvalancheScenario):
    """A kind of one's own: the section 3 avalanche on steeper slopes (presets steep50, steep60)."""

    kind: ClassVar[str] = "steep"

    @classmethod
    def presets(cls) -> tuple[str, ...]:
        return ("steep50", "steep60")

    @classmethod
    def from_preset(cls, name: str, quick: bool = False, **changes: object) -> SteepAvalanche:
        if name not in cls.presets():
            raise UnknownNameError(f"unknown steep preset {name!r}")
        base = AvalancheScenario.from_preset("model3", quick=quick)
        return cls(**{**base.__dict__, "name": name, "slope_deg": float(name.removeprefix("steep")), **changes})

    def replace(self, **changes: object) -> SteepAvalanche:
        return replace(self, **changes)


def test_a_kind_of_ones_own_is_found_by_the_cli_and_the_sweeps(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(kinds, "_kinds", dict(kinds._kinds))  # registered for this test only
    register_scenario_kind(ScenarioKind("steep", SteepAvalanche, "pydem_edu.runs.avalanche:run_avalanche",
                                        "section 3 on a steeper slope"))
    assert main(["scenario", "steep60"]) == 0
    printed = capsys.readouterr().out
    assert 'kind = "steep"' in printed and "slope_deg = 60.0" in printed
    path = tmp_path / "steep.toml"
    path.write_text(printed)
    assert load_scenario(str(path)) == SteepAvalanche.from_preset("steep60")
    sweep = tmp_path / "sweep.toml"
    sweep.write_text('[sweep]\nbase = "steep50"\nquick = true\n[grid]\nphi_m = [20.0, 30.0]\n')
    spec = load_sweep(sweep)
    assert spec.kind == "steep"
    assert [spec.scenario(run).phi_m for run in spec.runs] == [20.0, 30.0]
    assert all(isinstance(spec.scenario(run), SteepAvalanche) for run in spec.runs)

    class Steeper(SteepAvalanche):
        kind: ClassVar[str] = "steeper"

    with pytest.raises(ValueError, match="belong to 'steep'"):  # presets name one kind only
        register_scenario_kind(ScenarioKind("steeper", Steeper, None, "the same presets"))
