"""A law from a user's own file against the built-in it copies: compile time and throughput.

The user's law is a textual copy of ``contact_laws/hysteretic_cr.py`` under other names (class,
one-contact function, registered name), written to a file in a temporary folder outside the
package and loaded with :func:`contact_laws.load_law_file`, the way a student's law arrives.  On
the benchmark's column collapse (:func:`pydem_edu.scenarios.column_collapse`, N = side^2 discs)
with ``ContactModel(law(CR=0.5), Coulomb())`` for the particles and the floor it measures:

1. **first compile**: a fresh process with an empty kernel folder (``PYDEM_EDU_KERNEL_DIR``)
   builds the collapse with the user's law and takes three steps (the first is Leapfrog's start, in
   Python: every compiled function runs): their wall time is what
   a student waits for a new law, Numba's start-up in the process, the generation and the
   compilation of the law's kernel (the engine's law-independent compiled modules, the cell list
   and the geometry, come from their own cache, as on any machine that has run pydem-edu once);
2. **second process**: the same in a new process with the kernel folder now filled: the time to
   load the compiled kernel and take the first three steps, after the imports (printed apart);
3. **throughput**: in one process, both kernels warmed, the built-in and the user's law run the
   collapse ``repeats`` times each, interleaved (built-in, user, built-in, ...), and the medians of
   particle-steps per second and their ratio are printed.

    python -m pydem_edu.benchmarks.user_law                 # N = 3600, 5000 steps, 5 repeats
    python -m pydem_edu.benchmarks.user_law --side 30 --steps 2000 --repeats 3

Targets (docs/performance.md): ratio >= 0.9, first compile <= 15 s, second process <= 2 s.
Time it with nothing else heavy on the machine.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import contact_laws

BUILT_IN_FILE = Path(contact_laws.__file__).with_name("hysteretic_cr.py")
USER_NAME = "bench_user_cr"


def write_user_copy(folder: Path) -> Path:
    """The user's copy of HystereticCR in ``folder``: class UserCR, function user_cr_contact,
    registered as :data:`USER_NAME`."""
    text = BUILT_IN_FILE.read_text().replace("HystereticCR", "UserCR").replace("hysteretic_cr_contact",
                                                                               "user_cr_contact")
    path = folder / "bench_user_laws.py"
    path.write_text(text + f"\n\nfrom contact_laws import register\n\nregister({USER_NAME!r}, UserCR)\n")
    return path


def _collapse(law_name: str, side: int):
    from contact_laws import ContactModel, Coulomb, registry
    from pydem_edu.scenarios.column_collapse import column_collapse

    return column_collapse(side, side, model=ContactModel(registry.get(law_name)(CR=0.5), Coulomb()), kernel="compiled")


def _first_step(law_file: str, side: int) -> dict:
    """In a fresh process: load the law file, build the collapse, time its first three steps."""
    started = time.perf_counter()
    from contact_laws.law_files import load_law_file

    load_law_file(law_file)
    imported = time.perf_counter() - started
    sim = _collapse(USER_NAME, side)
    start = time.perf_counter()
    sim.run(steps=3)  # the first step is Leapfrog's start, in Python; the others run in the compiled loop
    return {"first_step_s": time.perf_counter() - start, "startup_s": imported, "kernel": sim.kernel}


def _throughput(law_file: str, side: int, steps: int, repeats: int) -> dict:
    from contact_laws.law_files import load_law_file

    load_law_file(law_file)
    for name in ("hysteretic_cr", USER_NAME):
        _collapse(name, 2).run(steps=2)  # compiled, or loaded, outside the timing
    rates: dict[str, list[float]] = {"hysteretic_cr": [], USER_NAME: []}
    for _ in range(repeats):
        for name in rates:
            sim = _collapse(name, side)
            start = time.perf_counter()
            sim.run(steps=steps)
            rates[name].append(len(sim.bodies) * steps / (time.perf_counter() - start))
    return rates


def _child(function: str, *arguments: object, kernel_dir: str) -> dict:
    code = (f"import json, sys; from pydem_edu.benchmarks.user_law import {function}; "
            f"print(json.dumps({function}(*json.loads(sys.argv[1]))))")
    environment = {**os.environ, "PYDEM_EDU_KERNEL_DIR": kernel_dir, "OMP_NUM_THREADS": "1"}
    started = time.perf_counter()
    output = subprocess.run([sys.executable, "-c", code, json.dumps(arguments)], check=True, capture_output=True,
                            text=True, env=environment).stdout
    result = json.loads(output.strip().splitlines()[-1])
    if function == "_first_step":
        result["process_s"] = time.perf_counter() - started  # the whole process: interpreter, imports, the work
    return result


def run(side: int = 60, steps: int = 5000, repeats: int = 5) -> dict:
    """Measure (module docstring) and print; returns the figures."""
    with tempfile.TemporaryDirectory(prefix="pydem-user-law-") as folder:
        law_file = str(write_user_copy(Path(folder)))
        kernel_dir = str(Path(folder) / "kernels")
        first = _child("_first_step", law_file, side, kernel_dir=kernel_dir)
        second = _child("_first_step", law_file, side, kernel_dir=kernel_dir)
        rates = _child("_throughput", law_file, side, steps, repeats, kernel_dir=kernel_dir)
    built_in, user = (statistics.median(rates[name]) for name in ("hysteretic_cr", USER_NAME))
    figures = {"N": side * side, "steps": steps, "repeats": repeats, "first_compile_s": first["first_step_s"],
               "second_process_first_step_s": second["first_step_s"], "second_process_s": second["process_s"],
               "kernel": first["kernel"], "built_in_particle_steps_per_s": built_in,
               "user_particle_steps_per_s": user, "ratio": user / built_in, "rates": rates}
    print(f"user law (a copy of HystereticCR in {Path(law_file).name}, outside the package) on the column "
          f"collapse, N = {side * side}, kernel {first['kernel']}")
    print(f"  first compile (fresh process, empty kernel folder): {first['first_step_s']:.1f} s   (target <= 15 s)")
    print(f"  second process: first steps {second['first_step_s']:.2f} s; the whole process (interpreter, "
          f"imports, law file, the collapse built, three steps) {second['process_s']:.2f} s   (target <= 2 s)")
    print(f"  throughput, medians of {repeats} interleaved runs of {steps} steps: built-in {built_in:.3e}, "
          f"user {user:.3e} particle-steps/s; ratio {user / built_in:.3f}   (target >= 0.9)")
    print("  runs (particle-steps/s): " + "; ".join(f"{name}: " + ", ".join(f"{r:.3e}" for r in values)
                                                 for name, values in rates.items()))
    return figures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--side", type=int, default=60, help="column side (N = side^2; default 60)")
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    run(args.side, args.steps, args.repeats)
    return 0


if __name__ == "__main__":
    sys.exit(main())
