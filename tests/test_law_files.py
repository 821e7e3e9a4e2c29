"""A contact law in a user's own file runs compiled, in a script, a scenario file and a sweep, and equals the built-in.

The user's law is a textual copy of contact_laws/hysteretic_cr.py under other names (class,
one-contact function, registered name), written to a file outside the package and loaded with
:func:`contact_laws.load_law_file`: the compiled engine must run it (not fall back to NumPy) and give
the built-in's numbers to the last bit, since the arithmetic is the same.
"""

from __future__ import annotations

import json
import multiprocessing
import sys
import uuid
from pathlib import Path

import numpy as np
import pytest

import contact_laws
from contact_laws import ContactModel, Coulomb, HystereticCR, registry
from contact_laws.law_files import load_law_file, loaded_law_files
from pydem_edu import kernels
from pydem_edu.compiled import kernel_cache
from pydem_edu.errors import InputError, InputFileError
from pydem_edu.scenarios.avalanche import AvalancheScenario
from pydem_edu.scenarios.column_collapse import column_collapse

BUILT_IN = Path(contact_laws.__file__).with_name("hysteretic_cr.py")

#: a section 3 avalanche small enough for a test (tests/test_sweeps.py's), with CR = 0.5 so the law matters
TINY = """[scenario]
preset = "model2"
particle_scale = 5.0
porosity = 0.3
max_settle_time = 0.5
max_duration = 1.0
flow_time = 0.5
sample_interval = 0.1
frame_interval = 0.5
CRd = 0.5
CRs = 0.5
normal_law = "{law}"
"""


def _user_copy(folder: Path) -> tuple[Path, str, type]:
    """A copy of the built-in HystereticCR in a file of its own: (path, registered name, class)."""
    tag = uuid.uuid4().hex[:8]
    text = BUILT_IN.read_text().replace("HystereticCR", f"UserCR{tag}").replace("hysteretic_cr_contact",
                                                                                 f"user_cr_{tag}_contact")
    name = f"user_cr_{tag}"
    path = folder / f"user_laws_{tag}.py"
    path.write_text(text + f"\n\nfrom contact_laws import register\n\nregister({name!r}, UserCR{tag})\n")
    assert load_law_file(path) == [name]
    return path, name, registry.get(name)


def test_a_law_from_a_users_file_runs_compiled_and_equals_the_built_in_bit_for_bit(tmp_path):
    path, name, user_law = _user_copy(tmp_path)
    assert user_law.__module__ == path.stem and not user_law.__module__.startswith("contact_laws")
    runs = {}
    for law in (HystereticCR, user_law):
        sim = column_collapse(12, 12, model=ContactModel(law(CR=0.3), Coulomb()), kernel="auto", track_energy=True)
        assert sim.kernel == "compiled"
        sim.run(steps=1500)
        runs[law] = sim
    built_in, user = runs[HystereticCR], runs[user_law]
    assert user.compiled_kernel().module is not built_in.compiled_kernel().module  # its own kernel, its function inlined
    assert len(user.contacts) > 20
    for field in ("position", "velocity", "angle", "angular_velocity"):
        np.testing.assert_array_equal(getattr(user.bodies, field), getattr(built_in.bodies, field), err_msg=field)
    assert user.energy.dissipated_normal == built_in.energy.dissipated_normal > 0.0
    assert str(path.resolve()) in loaded_law_files() and load_law_file(path) == [name]  # loaded once


def test_a_scenario_file_names_the_users_law_and_the_cli_loads_its_file(tmp_path, capsys):
    from pydem_edu.cli import main

    path, name, user_law = _user_copy(tmp_path)
    scenario_file = tmp_path / "mine.toml"
    scenario_file.write_text(TINY.format(law=name) + "law_parameters = { resolve_turning_point = false }\n")
    scenario = AvalancheScenario.from_toml(scenario_file)
    particle_model, wall_model = scenario.contact_models()
    assert type(particle_model.normal) is user_law and particle_model.normal.CR == 0.5
    assert particle_model.normal.resolve_turning_point is False
    assert kernels.choose_kernel("auto", [], {"p": particle_model, "w": wall_model}) == "compiled"
    assert main(["laws", "--law-file", str(path)]) == 0
    listed = capsys.readouterr().out
    assert f"{name} (normal, {path.stem}.{user_law.__qualname__})" in listed and "runs compiled" in listed


def _run_in_a_fresh_process(arguments: tuple) -> dict:
    from pydem_edu.sweeps.runner import execute_run

    return execute_run(*arguments)


def test_a_sweep_runs_the_users_law_in_worker_processes_as_the_built_in(tmp_path):
    """Two runs of a sweep, the user's law and the built-in, in the sweep's worker processes: the same
    deposit.  Then one run again in a spawned process (nothing inherited): it loads the law file itself."""
    from pydem_edu.sweeps import run_sweep

    _path, name, _ = _user_copy(tmp_path)
    (tmp_path / "tiny.toml").write_text(TINY.format(law="hysteretic_cr"))
    sweep = tmp_path / "laws.toml"
    sweep.write_text(f'[sweep]\nbase = "tiny.toml"\n[grid]\nnormal_law = ["{name}", "hysteretic_cr"]\n')
    assert run_sweep(sweep, workers=2, progress=False)["done"] == 2
    metrics = [json.loads(p.read_text()) for p in sorted((tmp_path / "laws" / "runs").glob("*/metrics.json"))]
    assert {m["scenario"]["normal_law"] for m in metrics} == {name, "hysteretic_cr"}
    assert metrics[0]["ours"] == metrics[1]["ours"] and metrics[0]["ours"]["L"] > 0.0
    user_run = next(m for m in metrics if m["scenario"]["normal_law"] == name)
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        again = pool.apply(_run_in_a_fresh_process, (("avalanche", user_run["scenario"], str(tmp_path / "again"), None,
                                                      loaded_law_files()),))
    assert again["metrics"]["L"] == user_run["ours"]["L"] and not again["reused"]


def test_an_edited_law_file_gets_a_new_kernel(tmp_path):
    """Numba's cache would keep the old machine code of an edited law function (it checks only the file
    of the function it compiles): the kernel's name is a digest of the law's source file, so an edit
    names another module and compiles afresh."""
    path, _name, user_law = _user_copy(tmp_path)
    functions = (*kernel_cache.model_functions(ContactModel(user_law(CR=0.3), Coulomb())),) * 2
    before, text = kernel_cache.kernel_source(functions)
    path.write_text(path.read_text().replace("secant = CR * kn * overlap  # eq 9", "secant = 0.9 * CR * kn * overlap"))
    after, same_text = kernel_cache.kernel_source(functions)
    assert after != before and same_text == text  # the generated text is the same: only the law's file changed
    assert kernel_cache.kernel_source(functions, parallel=True)[0] not in (before, after)


def test_a_law_file_that_cannot_be_loaded_is_refused_naming_it(tmp_path):
    tag = uuid.uuid4().hex[:8]
    cases = {
        "no such file": (tmp_path / "missing.py", None, "no such Python file"),
        "not an identifier": (tmp_path / "my-laws.py", "x = 1\n", "not a Python identifier"),
        "shadows a module": (tmp_path / "numpy.py", "x = 1\n", "a module named 'numpy' exists already"),
        "registers nothing": (tmp_path / f"nothing_{tag}.py", "x = 1\n", "registers no contact law"),
        "fails when run": (tmp_path / f"broken_{tag}.py",
                           "from contact_laws import register, HystereticCR\n"
                           f"class Half{tag}(HystereticCR):\n    pass\nregister('half_{tag}', Half{tag})\n1 / 0\n",
                           "failed when run: ZeroDivisionError"),
    }
    for what, (path, text, message) in cases.items():
        if text is not None:
            path.write_text(text)
        with pytest.raises(InputFileError, match=message):
            load_law_file(path)
        assert path.stem not in sys.modules or what == "shadows a module", what
    assert f"half_{tag}" not in registry.available()  # what a failed file registered is forgotten


def test_an_unknown_law_or_parameter_in_a_scenario_is_refused_with_the_close_match(tmp_path):
    with pytest.raises(InputError, match=r"normal_law = 'hysteretic_rc' is not a registered normal law\. "
                                         r"Did you mean 'hysteretic_cr'\?.*--law-file"):
        AvalancheScenario.from_preset("model3", normal_law="hysteretic_rc")
    with pytest.raises(KeyError, match=r"hysteretic_cr takes no parameter 'resolve_turning'\. "
                                       r"Did you mean 'resolve_turning_point'\?"):
        AvalancheScenario.from_preset("model3", law_parameters={"resolve_turning": False})
    with pytest.raises(InputError, match=r"law_parameters sets 'CR', which CRd sets"):
        AvalancheScenario.from_preset("model3", law_parameters={"CR": 0.5})
    with pytest.raises(InputError, match=r"LinearElastic has no coefficient of rebound"):
        AvalancheScenario.from_preset("model3", normal_law="linear_elastic", CRd=0.5)
    assert AvalancheScenario.from_preset("model3", normal_law="linear_elastic").contact_models()[0].normal.get_params() == {}


def test_a_kernel_about_to_be_compiled_is_announced_and_one_in_the_cache_is_not(tmp_path, monkeypatch, caplog):
    """The first run of new laws waits 15-20 s for Numba: the engine says so on the ``pydem_edu`` logger
    (the command line prints it); a kernel whose machine code is in Numba's cache loads silently."""
    import logging

    _, name, user_law = _user_copy(tmp_path)
    monkeypatch.setenv("PYDEM_EDU_KERNEL_DIR", str(tmp_path / "kernels"))
    functions = (*kernel_cache.model_functions(ContactModel(user_law(CR=0.3), Coulomb())),) * 2
    with caplog.at_level(logging.INFO, logger="pydem_edu"):
        kernel_cache._load(*kernel_cache.kernel_source(functions), kernel_cache.describe(functions))  # imported,
        # not compiled (Numba compiles lazily)
    assert f"compiling the contact loop for particles {name} + coulomb, walls {name} + coulomb" in caplog.text
    cached, text = kernel_cache.kernel_source(functions, parallel=True)
    (tmp_path / "kernels" / "__pycache__").mkdir(exist_ok=True)
    (tmp_path / "kernels" / "__pycache__" / f"{cached}.leapfrog_steps-400.py311.nbi").write_bytes(b"")
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="pydem_edu"):
        kernel_cache._load(cached, text, kernel_cache.describe(functions))
    assert "compiling" not in caplog.text
