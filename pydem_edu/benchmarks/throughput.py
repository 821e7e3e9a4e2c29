"""Throughput of the column collapse, beside LAMMPS in the same run.

The problem (:func:`pydem_edu.scenarios.column_collapse`): N = side^2 discs (side 30, 60, 120:
N = 900, 3600, 14400) of radius 0.3 m +- 15 % and areal density 3283 kg/m^2 on a hexagonal
lattice, collapsing under gravity onto a floor; linear contact stiffness 1.5e8 N/m (normal and
tangential) with a normal dashpot for e = 0.5 and Coulomb friction tan 25 deg; dt =
0.2 sqrt(m_min / K_n) = 4.229e-4 s; 20000 steps.

Each measurement runs in a fresh child process pinned to one thread, so that its peak resident
memory is its own; the figure of merit is particle-steps per second of the step loop (set-up
excluded), the median over ``repeats`` runs.  With ``lammps=True`` a LAMMPS driver script
(``lammps_script``: called as ``bash SCRIPT SIDE STEPS``, it prints a line with
``particle_steps_per_s=``) runs the same problem between our repeats, and the ratio of medians is
printed.  The script and its LAMMPS input are not part of the package; the developers' checkout
keeps them in the shared bench folder beside the repository, which is the default
(:data:`DEFAULT_LAMMPS_SCRIPT`, relative to the current directory: run from the repository root).

    pydem-edu bench                       # N = 900, 3600, 14400; 20000 steps; 3 repeats
    pydem-edu bench --sizes 60 --lammps   # N = 3600 only, with LAMMPS beside it
    pydem-edu bench --kernel numpy,compiled --sizes 60   # both contact kernels in one run

The compiled kernel is compiled (or loaded from Numba's cache) on a tiny collapse before the
timed one, so compilation is not in the figure.
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

SINGLE_THREAD = {k: "1" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS")}


#: the benchmark's Verlet skin [m] (LAMMPS's, in the shared input); ``skin=None`` measures the engine's default
BENCH_SKIN = 0.45


def measure_once(side: int, steps: int, track_energy: bool = False, kernel: str = "auto",
                 skin: float | None = BENCH_SKIN, threads: int = 1) -> dict[str, float]:
    """Build and run the collapse in this process; loop seconds and peak RSS [MiB]."""
    from pydem_edu.scenarios.column_collapse import column_collapse

    options = {"track_energy": track_energy, "kernel": kernel, "skin": skin}
    if threads > 1:
        options["threads"] = threads
    column_collapse(2, 2, **options).run(steps=2)  # compile outside the timing
    sim = column_collapse(side, side, **options)
    start = time.perf_counter()
    sim.run(steps=steps)
    loop = time.perf_counter() - start
    peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {
        "N": len(sim.bodies), "steps": steps, "loop_s": loop,
        "particle_steps_per_s": len(sim.bodies) * steps / loop, "peak_rss_mib": peak_kib / 1024.0,
        "rebuilds": sim._neighbours.rebuilds, "contacts": len(sim.contacts),
        "kinetic_energy_J": sim.kinetic_energy(), "kernel": sim.kernel, "skin_m": sim.skin, "threads": threads,
    }


def _child(side: int, steps: int, track_energy: bool, kernel: str, skin: float | None,
           threads: int = 1) -> dict[str, float]:
    # one BLAS thread; Numba's own threads as asked (its OpenMP layer obeys OMP_NUM_THREADS too)
    env = {**os.environ, **SINGLE_THREAD, "NUMBA_NUM_THREADS": str(threads), "OMP_NUM_THREADS": str(threads)}
    code = ("import json, sys; from pydem_edu.benchmarks.throughput import measure_once; "
            f"print(json.dumps(measure_once({side}, {steps}, {track_energy}, {kernel!r}, {skin!r}, {threads})))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _lammps(script: Path, side: int, steps: int, ranks: int = 1) -> float | None:
    env = {**os.environ, **SINGLE_THREAD}
    if ranks > 1:
        return _lammps_ranks(script.parent / "lammps_collapse2d.in", side, steps, ranks, env)
    out = subprocess.run(["bash", str(script), str(side), str(steps)], env=env, capture_output=True, text=True)
    for line in out.stdout.splitlines():
        if "particle_steps_per_s=" in line:
            return float(line.split("particle_steps_per_s=")[1].split()[0])
    sys.stderr.write(f"LAMMPS run failed:\n{out.stdout}\n{out.stderr}\n")
    return None


def _lammps_ranks(input_file: Path, side: int, steps: int, ranks: int, env: dict[str, str]) -> float | None:
    """LAMMPS on ``ranks`` MPI processes (``mpirun -np``), the driver script's input beside it."""
    import re
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        log = Path(folder) / "log.lammps"
        command = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(ranks), "lmp", "-in", str(input_file),
                   "-var", "nx", str(side), "-var", "ny", str(side), "-var", "nsteps", str(steps), "-log", str(log),
                   "-screen", "none"]
        out = subprocess.run(command, env=env, capture_output=True, text=True)
        text = log.read_text() if log.exists() else ""
    match = re.search(rf"^Loop time of (\S+) on \d+ procs for {steps} steps with (\d+) atoms", text, re.MULTILINE)
    if match is None:
        sys.stderr.write(f"LAMMPS on {ranks} ranks failed:\n{out.stdout}\n{out.stderr}\n")
        return None
    return int(match.group(2)) * steps / float(match.group(1))


#: Where the developers' checkout keeps the LAMMPS driver: the shared bench folder beside the
#: repository, relative to the repository root.  Not shipped with the package.
DEFAULT_LAMMPS_SCRIPT = Path("..", "shared", "bench", "lammps_throughput.sh")


def lammps_script_path(lammps_script: str | os.PathLike[str] | None = None) -> Path:
    """The LAMMPS driver script to run: ``lammps_script``, or :data:`DEFAULT_LAMMPS_SCRIPT` if None.

    Raises FileNotFoundError, with a one-line message naming the path, if there is no such file.
    """
    script = DEFAULT_LAMMPS_SCRIPT if lammps_script is None else Path(lammps_script)
    if not script.is_file():
        raise FileNotFoundError(f"LAMMPS script not found: {script} (give its path with lammps_script / --lammps-script)")
    return script


def run(sizes: list[int], steps: int, repeats: int, lammps: bool,
        lammps_script: str | os.PathLike[str] | None = None,
        track_energy: bool = False, kernels: tuple[str, ...] = ("auto",),
        skin: float | None = BENCH_SKIN, threads: int | tuple[int, ...] = 1) -> list[dict[str, float]]:
    """Measure every size, kernel and thread count; print one line per measurement and a summary; return
    the summary rows.

    ``lammps_script``: the LAMMPS driver run when ``lammps`` is True (default
    :data:`DEFAULT_LAMMPS_SCRIPT`, the developers' checkout); a missing script is reported before
    anything is measured.  Repeats are interleaved (kernel 1, kernel 2, LAMMPS, then again), so
    every side sees the same machine load.  ``skin`` [m]: the Verlet skin (default the benchmark's
    0.45 m, LAMMPS's; None: the engine's default, what a user who sets nothing gets).  ``threads``:
    Numba thread counts of our runs (one, or several measured in turn); LAMMPS then runs on as many
    MPI ranks (``mpirun -np`` when more than one), and with several counts the summary gives each
    count's throughput against the first's, medians of the same run.
    """
    thread_counts = (threads,) if isinstance(threads, int) else tuple(threads)
    script = lammps_script_path(lammps_script) if lammps else None
    rows = []
    for side in sizes:
        configurations = [(kernel, count) for kernel in kernels for count in thread_counts]
        ours: dict[tuple[str, int], list[float]] = {c: [] for c in configurations}
        memory: dict[tuple[str, int], list[float]] = {c: [] for c in configurations}
        theirs: dict[int, list[float]] = {count: [] for count in thread_counts}
        names: dict[str, str] = {}
        for k in range(repeats):
            for kernel, count in configurations:
                result = _child(side, steps, track_energy, kernel, skin, count)
                names[kernel] = result["kernel"]
                ours[kernel, count].append(result["particle_steps_per_s"])
                memory[kernel, count].append(result["peak_rss_mib"])
                print(f"  pydem-edu ({result['kernel']}, {count} thread{'s' if count > 1 else ''}) N={result['N']} "
                      f"run {k + 1}: {result['particle_steps_per_s']:.4g} particle-steps/s, loop {result['loop_s']:.2f} s, "
                      f"peak RSS {result['peak_rss_mib']:.0f} MiB, skin {result['skin_m']:.3g} m, "
                      f"{result['rebuilds']} rebuilds, "
                      f"{result['contacts']} contacts at the end", flush=True)
            if script is not None:
                for count in thread_counts:
                    value = _lammps(script, side, steps, count)
                    if value is not None:
                        theirs[count].append(value)
                        print(f"  LAMMPS ({count} rank{'s' if count > 1 else ''}) N={side * side} run {k + 1}: "
                              f"{value:.4g} particle-steps/s", flush=True)
        for kernel, count in configurations:
            row = {"N": side * side, "steps": steps, "kernel": names[kernel], "threads": count,
                   "pydem_edu": statistics.median(ours[kernel, count]),
                   "peak_rss_mib": statistics.median(memory[kernel, count])}
            if theirs[count]:
                row["lammps"] = statistics.median(theirs[count])
                row["ratio"] = row["pydem_edu"] / row["lammps"]
            rows.append(row)
    print("\nmedians:")
    print(f"{'N':>7} {'kernel':>9} {'threads':>7} {'pydem-edu [p-steps/s]':>22} {'us/particle-step':>17} "
          f"{'peak RSS [MiB]':>15}" + (f" {'LAMMPS [p-steps/s]':>19} {'ratio':>6}" if lammps else ""))
    for row in rows:
        line = (f"{row['N']:>7} {row['kernel']:>9} {row['threads']:>7} {row['pydem_edu']:>22.4g} "
                f"{1e6 / row['pydem_edu']:>17.3f} {row['peak_rss_mib']:>15.0f}")
        if "lammps" in row:
            line += f" {row['lammps']:>19.4g} {row['ratio']:>6.3f}"
        print(line)
    for row in rows:
        base = next(r for r in rows if r["N"] == row["N"] and r["kernel"] == row["kernel"]
                    and r["threads"] == thread_counts[0])
        if row["threads"] != thread_counts[0]:
            print(f"N={row['N']} ({row['kernel']}): {row['threads']} threads {row['pydem_edu'] / base['pydem_edu']:.2f}x "
                  f"{thread_counts[0]} (medians of the same run)")
    for kernel in {row["kernel"] for row in rows}:
        for count in thread_counts:
            mine = [r for r in rows if r["kernel"] == kernel and r["threads"] == count]
            if len(mine) > 1:
                cost = [1.0 / r["pydem_edu"] for r in mine]
                print(f"cost per particle-step ({kernel}, {count} thread{'s' if count > 1 else ''}), "
                      f"N={mine[-1]['N']} vs N={mine[0]['N']}: {cost[-1] / cost[0]:.2f}x")
    return rows
