"""Input that used to pass silently, or fail only once a run had started, is refused when it is given.

Each test builds a scenario, a file or a body and checks the refusal: nothing is packed or run.
The refusals name the parameter, its value and what is allowed (tests/test_bad_input.py has the
older ones).
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from pydem_edu import Clump, Cluster, Disc, validation
from pydem_edu.bodies.shapes import ParticleShape
from pydem_edu.errors import InputError, PreflightError, UnknownNameError
from pydem_edu.packing.redf import redf_pack
from pydem_edu.scenarios import avalanche
from pydem_edu.scenarios.avalanche import AvalancheScenario
from pydem_edu.scenarios.chute import ChuteScenario
from pydem_edu.scenarios.kinds import all_presets, load_scenario
from pydem_edu.scenarios.profile import ProfileScenario
from pydem_edu.scenarios.repose import ReposeScenario
from pydem_edu.sweeps.spec import load_sweep
from tests.helpers import ROCK

#: one preset of each built-in kind
PRESETS = ("model3", "profile-figure2", "exp87", "heap-glass")
SCENARIO_CLASSES = (AvalancheScenario, ProfileScenario, ChuteScenario, ReposeScenario)


def _default(cls: type) -> object:
    return cls.from_preset(cls.presets()[0])


# ---------------------------------------------------------------------- scenario files
@pytest.mark.parametrize("preset", PRESETS)
def test_a_misspelled_table_is_refused_naming_the_file_and_the_table(tmp_path, preset):
    """``[scenari]`` holding CRd = 0.5 was ignored: the run used the preset's CRd.  Every table but
    [scenario] is refused, with the close match."""
    path = tmp_path / "typo.toml"
    path.write_text(all_presets()[preset].scenario_class.from_preset(preset).to_toml() + "\n[scenari]\nCRd = 0.5\n")
    with pytest.raises(UnknownNameError) as error:
        load_scenario(str(path))
    message = str(error.value)
    assert str(path) in message and "[scenari]" in message and "Did you mean [scenario]?" in message


def test_a_key_outside_the_scenario_table_is_refused(tmp_path):
    """A key written above [scenario] belongs to no table: TOML reads it, the scenario never saw it."""
    path = tmp_path / "above.toml"
    path.write_text('CRd = 0.5\n[scenario]\npreset = "model3"\n')
    with pytest.raises(UnknownNameError, match=r"above.toml: CRd = 0.5 lies outside the \[scenario\] table"):
        load_scenario(str(path))


def test_a_sweep_file_given_as_a_scenario_is_refused_saying_so(tmp_path):
    """A sweep file has a [scenario] table too (the changes of every run): run as a scenario, its
    base and its runs were ignored."""
    path = tmp_path / "sweep.toml"
    path.write_text('[sweep]\nbase = "model3"\n[scenario]\nphi_m = 30.0\n[grid]\nseed = [0, 1]\n')
    with pytest.raises(UnknownNameError, match=r"sweep.toml: unknown table\(s\) \[grid\], \[sweep\].*a sweep file: "
                                               r"run it with `pydem-edu sweep`"):
        load_scenario(str(path))


@pytest.mark.parametrize("preset", PRESETS)
def test_name_and_preset_together_are_refused_not_a_type_error(tmp_path, preset):
    """A preset's scenario carries the preset's name (Table 2's results and the ensemble reports find a
    run by it): ``name`` beside ``preset`` is refused, in a file and as a change (a sweep file cannot
    sweep ``name``: its parameters are the fields but the name)."""
    path = tmp_path / "named.toml"
    path.write_text(f'[scenario]\nkind = "{all_presets()[preset].name}"\npreset = "{preset}"\nname = "mine"\n')
    for load in (lambda: load_scenario(str(path)), lambda: load_scenario(preset, name="mine"),
                 lambda: all_presets()[preset].scenario_class.from_preset(preset, name="mine")):
        with pytest.raises(InputError, match=f"name = 'mine' and preset = '{preset}' together"):
            load()


@pytest.mark.parametrize("cls", SCENARIO_CLASSES, ids=lambda cls: cls.__name__)
def test_an_unknown_change_is_refused_with_the_close_match(cls):
    """``from_preset(..., CRdd=0.5)`` and ``replace(CRdd=0.5)`` were TypeErrors (unexpected keyword)."""
    scenario = _default(cls)
    expected = r"unknown (chute )?scenario key 'phi_mm'\. Did you mean 'phi_m'\?"
    with pytest.raises(UnknownNameError, match=expected):
        cls.from_preset(cls.presets()[0], phi_mm=30.0)
    with pytest.raises(UnknownNameError, match=expected):
        scenario.replace(phi_mm=30.0)


# ---------------------------------------------------------------------- seeds, counts, memory
@pytest.mark.parametrize("cls", SCENARIO_CLASSES, ids=lambda cls: cls.__name__)
def test_a_negative_seed_is_refused_when_the_scenario_is_built(cls):
    """NumPy's default_rng takes no negative seed: seed = -1 failed at packing time, after the run began."""
    with pytest.raises(InputError, match=r"seed = -1 must be an integer >= 0"):
        _default(cls).replace(seed=-1)


def test_a_sweep_with_a_negative_seed_is_refused_before_any_run(tmp_path):
    path = tmp_path / "seeds.toml"
    path.write_text('[sweep]\nbase = "model3"\nquick = true\n[grid]\nseed = [0, -1]\n')
    with pytest.raises(InputError, match=r"run #2 \{'seed': -1\}: seed = -1 must be an integer >= 0"):
        load_sweep(path)


# ---------------------------------------------------------------------- the time step
@pytest.mark.parametrize("cls", SCENARIO_CLASSES, ids=lambda cls: cls.__name__)
def test_a_dt_safety_the_simulation_would_refuse_is_refused_when_the_scenario_is_built(cls):
    """dt_safety = 0.6 was accepted by every kind (the range was (0, 1]) and refused only by the
    Simulation built after the packing (4.5 steps per contact for discs, 5.0-5.3 for clumps, fewer than
    min_steps_per_contact = 6): the scenario now refuses it, naming the steps and the largest dt_safety."""
    with pytest.raises(PreflightError) as error:
        _default(cls).replace(dt_safety=0.6)
    message = str(error.value)
    assert re.search(r"dt_safety = 0\.6 gives [45]\.\d+ steps per contact", message), message
    assert "at least 6 (min_steps_per_contact), dt_safety <= 0." in message
    assert _default(cls).replace(dt_safety=0.25).dt_safety == 0.25  # within the accurate range: accepted


def test_a_sweep_with_a_coarse_time_step_is_refused_before_any_run(tmp_path):
    path = tmp_path / "time_steps.toml"
    path.write_text('[sweep]\nbase = "model3"\nquick = true\n[grid]\ndt_safety = [0.1, 0.6]\n')
    with pytest.raises(PreflightError, match=r"run #2 \{'dt_safety': 0\.6\}: dt_safety = 0\.6 gives 5\.3 steps"):
        load_sweep(path)


@pytest.mark.parametrize("cls", [AvalancheScenario, ProfileScenario], ids=lambda cls: cls.__name__)
def test_a_release_region_of_a_few_grains_is_refused(cls):
    """particle_scale = 30 in the quick version fills the box with about two particles (a 'one-particle
    avalanche'; porosity = 0.99 did too, now refused as a porosity): fewer than MIN_RELEASE_PARTICLES
    are refused, naming the count and the minimum."""
    quick = cls.from_preset(cls.presets()[0], quick=True)
    with pytest.raises(InputError) as error:
        quick.replace(particle_scale=30.0)  # 100 times fewer grains than the quick version's 182
    message = str(error.value)
    assert "porosity = 0.24" in message and "particle_scale = 30" in message
    minimum = avalanche.MIN_RELEASE_PARTICLES
    assert f"at least {minimum}" in message
    assert quick.replace(porosity=0.3).porosity == 0.3  # the tests' small avalanches stay allowed


@pytest.mark.parametrize("cls", SCENARIO_CLASSES, ids=lambda cls: cls.__name__)
@pytest.mark.parametrize("porosity", [0.35, 0.99])
def test_a_porosity_too_loose_to_pack_is_refused_naming_the_range(cls, porosity):
    """porosity = 0.99 at the paper's scale gave 22 particles and was accepted: a cloud, not a packing.
    Looser than MAX_POROSITY = 0.3, REDF's particles reach full size before they touch (at 0.35 most
    touch nothing) and gravity, not REDF, makes the packing (pydem_edu.packing.redf, the measurements)."""
    with pytest.raises(InputError, match=rf"porosity = {porosity} is outside the allowed range \(0, 0\.3\]: looser"):
        _default(cls).replace(porosity=porosity)
    assert _default(cls).replace(porosity=0.3).porosity == 0.3  # the edge is allowed (the tests' small avalanches)


def test_redf_pack_refuses_a_porosity_too_loose_to_pack_before_placing_anything():
    square = np.array([(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)])
    with pytest.raises(InputError, match=r"porosity = 0\.5 is outside the allowed range \(0, 0\.3\]"):
        redf_pack(square, ParticleShape.disc(0.3), ROCK, porosity=0.5)


@pytest.fixture
def eight_gib(monkeypatch):
    """A machine with 8 GiB available, whatever this one has."""
    monkeypatch.setattr(validation, "available_memory", lambda: (8 * 2**30, "a test's figure"))


@pytest.mark.parametrize("make, parameter, count", [
    (lambda: ChuteScenario(particle_count=10**9), "particle_count = 1000000000", "1e+09 particles"),
    (lambda: ChuteScenario(particle_scale=0.001), "particle_scale = 0.001", "1.839e+09 particles"),
    (lambda: AvalancheScenario.from_preset("model3", particle_scale=0.001), "particle_scale = 0.001",
     "1.769e+09 particles"),
    (lambda: ProfileScenario.from_preset("profile-figure2", particle_scale=0.001), "particle_scale = 0.001",
     "1.769e+09 particles"),
    (lambda: ReposeScenario(count=10**9), "count = 1000000000", "1e+09 particles"),
    (lambda: ChuteScenario(particle_scale=1e-200), "particle_scale = 1e-200", "inf particles"),
], ids=["chute count", "chute scale", "avalanche scale", "profile scale", "heap count", "chute tiny scale"])
def test_a_run_larger_than_the_machine_is_refused_before_allocating(eight_gib, make, parameter, count):
    """particle_count = 1e9 or particle_scale = 0.001 tried to allocate 7-13 GiB at packing time."""
    with pytest.raises(InputError) as error:
        make()
    message = str(error.value)
    for words in (parameter, count, "memory", "this machine has 8 GiB (a test's figure)"):
        assert words in message, (words, message)


def test_redf_pack_called_directly_refuses_a_count_larger_than_the_machine(eight_gib):
    """The scenarios check their count, but redf_pack(count=10**9) called directly drew 10^9 sizes
    (8 GB) and gridded as many sites before anything said no; without a count, the count the porosity
    gives (a 100 m square of 1 cm discs: 2.5e7 of them) is checked the same way."""
    square = np.array([(0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (0.0, 100.0)])
    with pytest.raises(InputError) as error:
        redf_pack(square, ParticleShape.disc(0.3), ROCK, count=10**9)
    for words in ("count = 1000000000", "1e+09 particles (1 disc each)", "this machine has 8 GiB (a test's figure)"):
        assert words in str(error.value), (words, str(error.value))
    with pytest.raises(InputError, match=r"porosity = 0\.18 in a polygon of 1e\+04 m\^2 \(no count given\): about "
                                         r"2\.534e\+07 particles"):
        redf_pack(square, ParticleShape.disc(0.01), ROCK)


def test_the_memory_check_passes_a_run_that_fits_and_any_run_where_memory_is_unknown(eight_gib, monkeypatch):
    assert ChuteScenario(particle_count=100_000).count == 100_000  # about 1 GiB
    monkeypatch.setattr(validation, "available_memory", lambda: None)  # a system that does not say
    assert ChuteScenario(particle_count=10**9).count == 10**9


def test_available_memory_reads_memavailable_and_falls_back_to_physical_memory(tmp_path):
    meminfo = tmp_path / "meminfo"
    meminfo.write_text("MemTotal:       16000000 kB\nMemFree:  100 kB\nMemAvailable:    2048 kB\n")
    assert validation.available_memory(meminfo) == (2048 * 1024, "MemAvailable in /proc/meminfo")
    fallback = validation.available_memory(tmp_path / "missing")
    assert fallback is None or (fallback[0] > 0 and "physical memory" in fallback[1])


# ---------------------------------------------------------------------- bodies
@pytest.mark.parametrize("make", [
    lambda fixed: Disc(0.3, ROCK, fixed=fixed),
    lambda fixed: Clump([(0.0, 0.0, 0.3), (0.3, 0.0, 0.2)], ROCK, fixed=fixed),
    lambda fixed: Cluster([(0.0, 0.0, 0.3), (0.5, 0.0, 0.2)], ROCK, fixed=fixed),
    lambda fixed: ParticleShape.disc(0.3).make(ROCK, fixed=fixed),
], ids=["Disc", "Clump", "Cluster", "ParticleShape.make"])
@pytest.mark.parametrize("value", ["no", "False", 0, 1, None, 0.0])
def test_a_flag_that_is_not_true_or_false_is_refused(make, value):
    """``Disc(fixed='no')`` made a fixed disc (bool('no') is True)."""
    with pytest.raises(InputError, match=f"fixed = {value!r} must be True or False"):
        make(value)


def test_numpy_booleans_are_flags_too():
    assert Disc(0.3, ROCK, fixed=np.bool_(True)).fixed is True
    assert Disc(0.3, ROCK, fixed=False).fixed is False


@pytest.mark.parametrize("tolerance", [100.0, 0.02, -1e-9, float("nan")])
def test_a_touch_tolerance_beyond_a_fraction_of_the_smaller_radius_is_refused(tolerance):
    """touch_tolerance = 100 m bonded discs metres apart: the gap still counted as touching is at most
    MAX_TOUCH_FRACTION of the cluster's smallest radius (here 0.05 x 0.2 m = 0.01 m)."""
    with pytest.raises(InputError) as error:
        Cluster([(0.0, 0.0, 0.3), (4.9, 0.0, 0.2)], ROCK, touch_tolerance=tolerance)
    message = str(error.value)
    assert f"touch_tolerance = {tolerance!r}" in message and "[0, 0.01] m" in message
    assert "5 % of the smallest disc radius, 0.2 m" in message


def test_a_gap_within_the_touch_tolerance_is_bonded():
    cluster = Cluster([(0.0, 0.0, 0.3), (0.509, 0.0, 0.2)], ROCK, touch_tolerance=0.01)  # gap 0.009 m
    assert cluster.bond_pairs == [(0, 1)]
