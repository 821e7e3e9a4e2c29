"""The ``pydem-edu`` command line.

``run`` (a section 3 avalanche: a Table 2 preset or a scenario file; or a section 4 chute
experiment exp87, exp97, exp117), ``scenario`` (print a preset as an editable TOML file),
``table2`` (several models side by side with the paper), ``repose`` (the angle of repose of a lab
material, or the calibration of phi_m), ``section4`` (the repose tests and the three chutes
beside the paper), ``sweep`` and ``sweep-report`` (parameter studies, locally or on a Dask
cluster), ``table2-ensemble`` (Table 2 as means and spreads over a sweep's packing seeds), ``demo``
(a small clump avalanche), ``bench`` (throughput beside LAMMPS) and ``laws`` (the registered
contact laws and their parameters).  ``run``, ``scenario``, ``sweep`` and ``laws`` take
``--law-file PATH`` (repeatable): a Python file of the user's own that registers contact laws
(:mod:`contact_laws.law_files`), loaded before anything else, so that a scenario can name them.

A mistake in the input (a missing, unreadable or malformed file, a bad value, an unknown name, an
existing file given as an output directory) is one line on stderr naming it, exit status 2; a run
that fails (a SimulationError, a failed model or sweep run) is one line too, saying where its
records are, exit status 1, as is a write the machine refuses (a full disk, a read-only folder:
an OutputError naming the files kept).  Ctrl-C ends a command with status 130, SIGTERM with 143;
a run after release first writes its checkpoint (``--resume`` continues it).  Anything else is
a bug and shows its traceback.  "The input" means the project's own error types
(:mod:`pydem_edu.errors`: InputError, InputFileError, PreflightError, UnknownNameError) and
FileNotFoundError / FileExistsError naming a path; a bare ValueError or KeyError is not one of
them, so a bug that raises one is not disguised as a mistake of the user's.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import textwrap
import time
from pathlib import Path

from pydem_edu.errors import InputError, OutputError, PydemError, SimulationError, UnknownNameError

#: when this command started (the module is the entry point's first import): the wall time a user
#: waited, the interpreter's imports and the outputs included
COMMAND_STARTED = time.monotonic()

#: the contact kernels of ``Simulation(kernel=...)``
KERNELS = ("auto", "numpy", "compiled")


def _demo(args: argparse.Namespace) -> int:
    from pydem_edu.io import prepare_output_directory
    from pydem_edu.runs.demo import run_demo

    out = prepare_output_directory(args.out, args.overwrite)
    metrics = run_demo(out, quick=args.quick, max_time=args.max_time, log=print)
    print(f"front at x = {metrics['front_x_m']:.2f} m after {metrics['simulated_time_s']:.2f} s "
          f"({'at rest' if metrics['at_rest'] else 'still moving'}); wall time {metrics['wall_time_s']:.1f} s")
    print(f"energy balance residual = {100 * metrics['balance_residual_over_dissipated']:.3f} % of the energy dissipated")
    print(f"wrote {out / 'avalanche.png'}, {out / 'timeseries.csv'}, {out / 'metrics.json'}")
    return 0


def _bench(args: argparse.Namespace) -> int:
    from pydem_edu.benchmarks.throughput import run

    try:  # int() of the user's text, nothing else: its ValueError is the user's
        sizes = [int(s) for s in args.sizes.split(",")]
    except ValueError:
        raise InputError(f"--sizes {args.sizes!r} must be column sides separated by commas, e.g. 30,60,120") from None
    if min(sizes) < 1:
        raise InputError(f"--sizes {args.sizes!r}: every column side must be >= 1")
    kernels = tuple(args.kernel.split(","))
    for kernel in kernels:
        if kernel not in KERNELS:
            raise UnknownNameError(f"--kernel {kernel!r} is not a contact kernel; allowed: {', '.join(KERNELS)}")
    try:
        threads = tuple(int(t) for t in str(args.threads).split(","))
    except ValueError:
        raise InputError(f"--threads {args.threads!r} must be thread counts separated by commas, e.g. 1,2") from None
    for name, value in (("--steps", args.steps), ("--repeats", args.repeats), ("--threads", min(threads))):
        if value < 1:
            raise InputError(f"{name} {value} must be >= 1")
    try:  # float() of the user's text, nothing else: not a number is refused just below, as is <= 0
        skin = None if args.skin == "engine" else float(args.skin)
    except ValueError:
        skin = math.nan
    if skin is not None and not skin > 0.0:
        raise InputError(f"--skin {args.skin!r} must be a length > 0 [m] or 'engine' (the engine's default)")
    run(sizes, args.steps, args.repeats, args.lammps, Path(args.lammps_script) if args.lammps_script else None,
        track_energy=args.track_energy, kernels=kernels, skin=skin, threads=threads)
    return 0


def _run(args: argparse.Namespace) -> int:
    """``pydem-edu run``: a scenario of any kind through its kind's driver (pydem_edu.scenarios.kinds)."""
    from pydem_edu.io.files import prepare_output_directory, require_directory_path
    from pydem_edu.runs.driver import checkpoint_path
    from pydem_edu.runs.outputs import log_line
    from pydem_edu.scenarios.kinds import load_scenario, scenario_kind, scenario_kinds

    scenario = load_scenario(args.scenario, quick=args.quick)
    kind = scenario_kind(scenario.kind)
    options = {"cache_dir": args.cache, "progress": True, "vtk": not args.no_vtk, "animation": not args.no_animation}
    if kind.resumable:
        options["resume"] = args.resume
    elif args.resume:
        resumable = ", ".join(name for name, other in scenario_kinds().items() if other.resumable)
        raise InputError(f"--resume: a {kind.name} run keeps no checkpoint (the kinds that do: {resumable}); "
                         "run it again")
    out = require_directory_path(args.out) if args.resume else prepare_output_directory(args.out, args.overwrite)
    try:
        metrics = kind.run_function()(scenario, out, **options)
    except KeyboardInterrupt:
        if kind.resumable and checkpoint_path(out).exists():
            quick = " --quick" if args.quick else ""
            cache = f" --cache {args.cache}" if args.cache else ""
            log_line(f"resume with: pydem-edu run {args.scenario}{quick}{cache} --out {out} --resume")
        raise
    _print_metrics(scenario.name, metrics)
    print(f"outputs in {out}/ ({time.monotonic() - COMMAND_STARTED:.0f} s in all since the command started, "
          "the imports, compilation and the outputs included)")
    return 0


def _print_metrics(name: str, metrics: dict) -> None:
    """A run's stop reason and wall time, then each of its metrics ("ours") with the paper's beside it."""
    wall = (metrics.get("wall_time_s") or {}).get("total")
    print(f"{name}: {metrics.get('stop_reason', 'done')}"
          + (f" ({wall:.0f} s of wall time to prepare and run it)" if wall is not None else ""))
    paper = metrics.get("paper") or {}
    units = metrics.get("units") or {}
    for key, value in (metrics.get("ours") or {}).items():
        unit = units.get(key, "")
        unit = "" if unit in ("", "1") else f" {unit}"
        text = "-" if value is None else f"{value:.4g}{unit}"
        paper_unit = unit if units.get(key) not in ("particles",) else ""  # the paper's count may be of discs
        print(f"  {key:>22} = {text}" + (f"   (paper {paper[key]:.4g}{paper_unit})" if key in paper else ""))
    if paper and (metrics.get("scenario") or {}).get("particle_scale", 1.0) != 1.0:
        scale = metrics["scenario"]["particle_scale"]
        print(f"  (particles {scale:g} times the paper's size: a coarse version, not expected to match the paper's "
              "column values, which are for its own particle size)")
    if metrics.get("runout_limited_by_end_stop"):
        from pydem_edu.runs.avalanche import END_STOP_WARNING

        print(f"  warning: {END_STOP_WARNING.format(count=metrics['particles_at_end_stop'])}")


def _laws(args: argparse.Namespace) -> int:
    """Print every registered contact law: its kind, parameters (defaults), history and kernel."""
    from contact_laws import registry
    from contact_laws.base import NormalLaw, TangentialLaw, own_scalar_twin
    from contact_laws.bond import Bond

    for name in registry.available():
        law = registry.get(name)
        kind = ("normal" if issubclass(law, NormalLaw) else "tangential" if issubclass(law, TangentialLaw)
                else "bond" if issubclass(law, Bond) else "law")
        try:
            instance = law()
        except Exception as error:  # a law without defaults: say what its constructor needs
            print(f"{name} ({kind}, {law.__module__}.{law.__qualname__}): needs arguments ({error})")
            continue
        params = ", ".join(f"{key}={value!r}" for key, value in instance.get_params().items()) or "none"
        history = ", ".join(law.history_fields) or "none"
        engine = "compiled" if kind in ("normal", "tangential") and own_scalar_twin(instance) is not None else "numpy"
        rebound = getattr(law, "rebound_parameter", None)
        extra = f"; CRd/CRs set {rebound}" if rebound else ""
        print(f"{name} ({kind}, {law.__module__}.{law.__qualname__}): parameters {params}; history {history}; "
              f"runs {engine}{extra}")
    return 0


def _scenario(args: argparse.Namespace) -> int:
    from pydem_edu.scenarios.kinds import load_scenario

    sys.stdout.write(load_scenario(args.scenario, quick=args.quick).to_toml())
    return 0


def _table2(args: argparse.Namespace) -> int:
    from pydem_edu.runs.table2 import run_table2

    models = None if args.models is None else [m if m.startswith("model") else f"model{m}" for m in args.models.split(",")]
    results = run_table2(Path(args.out), models=models, quick=args.quick, workers=args.workers,
                         overwrite=args.overwrite, runs_dir=Path(args.runs_dir) if args.runs_dir else None,
                         cache_dir=args.cache, reuse=args.reuse, animation=args.animation)
    failed = [r for r in results if r["error"]]
    if failed:  # the table is written, with the errors; the command failed
        runs_dir = Path(args.runs_dir) if args.runs_dir else Path(args.out) / "runs"
        _print_error("table2", f"{len(failed)} of {len(results)} models failed: "
                     + "; ".join(f"{r['name']} ({r['error']})" for r in failed)
                     + f". The table ({Path(args.out) / 'table2.md'}) lists them; their records are in {runs_dir}/")
        return 1
    return 0


def _repose(args: argparse.Namespace) -> int:
    from pydem_edu.io import prepare_output_directory
    from pydem_edu.runs.outputs import log_line
    from pydem_edu.runs.repose import write_calibration, write_repose_study
    from pydem_edu.scenarios.repose import PAPER_REPOSE, QUICK, ReposeScenario

    given = {key: getattr(args, key) for key in ("count", "pour_damping", "base_disc_factor", "pour_procedure")
             if getattr(args, key) is not None}  # the rest: the scenario's (calibrated) defaults
    scenario = ReposeScenario(material=args.material, phi_m=args.phi_m, **({**QUICK, **given} if args.quick else given))
    _require_seeds(args.seeds)
    if args.calibrate is not None and not 0.0 < args.calibrate < 90.0:
        raise InputError(f"--calibrate {args.calibrate:g} deg: the target repose angle must lie in (0, 90) deg")
    seeds = tuple(range(args.seeds))
    out = prepare_output_directory(args.out, args.overwrite)
    paper = PAPER_REPOSE[args.material]
    if args.calibrate is not None:
        result = write_calibration(scenario, args.calibrate, seeds, out, log=log_line)
        print(f"{args.material}: {result['message']}. Best: phi_m = {result['phi_m']:.2f} deg gives "
              f"{result['angle_deg']:.2f} deg (target {args.calibrate:g}; paper: phi_m = {paper['phi_m']:g} -> "
              f"{paper['angle_deg']:g} deg)")
        return 0 if result["converged"] else 1
    study = write_repose_study(scenario, seeds, out, log=log_line)
    print(f"{args.material}, phi_m = {scenario.friction_deg:g} deg: repose angle {study['mean_deg']:.2f} "
          f"+- {study['std_deg']:.2f} deg over {len(seeds)} packings (paper: {paper['angle_deg']:g} deg at "
          f"phi_m = {paper['phi_m']:g}); figure {out / 'repose.png'}")
    return 0


def _repose_fit(args: argparse.Namespace) -> int:
    from pydem_edu.measure.calibration import calibration_markdown, heap_curves
    from pydem_edu.scenarios.repose import PAPER_REPOSE

    where, defaults = {}, {}
    for option, items, target in (("--where", args.where, where), ("--default", args.default, defaults)):
        for item in items:
            key, separator, value = item.partition("=")
            if not separator or not key:
                form = "[BASE:]COLUMN=VALUE (an empty VALUE: the column's default)" if option == "--where" \
                    else "COLUMN=VALUE"
                raise InputError(f"{option} {item!r}: write {form}")
            target[key] = value
    curves = heap_curves(args.tables, args.x, where, defaults)
    if len(curves) < 2:
        raise InputError(f"the tables hold {len(curves)} material(s) at rest ({', '.join(curves) or 'none'}): a fit "
                         "and a prediction need two")
    targets = {f"heap-{material}": paper["angle_deg"] for material, paper in PAPER_REPOSE.items()}
    text = calibration_markdown(curves, args.x, targets, tolerance_deg=args.tolerance, draws=args.draws,
                                seed=args.seed)
    if args.out:
        Path(args.out).write_text(text)
    print(text, end="")
    return 0


def _section4(args: argparse.Namespace) -> int:
    from pydem_edu.runs.section4 import run_section4

    _require_seeds(args.seeds)
    run_section4(Path(args.out), quick=args.quick, workers=args.workers, overwrite=args.overwrite,
                 seeds=tuple(range(args.seeds)), runs_dir=Path(args.runs_dir) if args.runs_dir else None,
                 rerender=args.rerender)
    print(f"wrote {Path(args.out) / 'section4.md'} and section4.csv")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from pydem_edu.sweeps import run_sweep

    counts = run_sweep(args.file, out=args.out, workers=args.workers, scheduler=args.scheduler,
                       retry_failed=args.retry_failed)
    out = args.out or str(Path(args.file).with_suffix(""))
    print(f"sweep {args.file}: " + ", ".join(f"{n} {status}" for status, n in counts.items())
          + f"; index {out}/index.sqlite; report: pydem-edu sweep-report {out}")
    failed = counts.get("failed", 0)
    if failed:
        _print_error("sweep", f"{failed} of {sum(counts.values())} runs failed: their errors are in "
                     f"`pydem-edu sweep-report {out}` (report.md), their records in {out}/runs/")
        return 1
    return 0


def _sweep_report(args: argparse.Namespace) -> int:
    from pydem_edu.sweeps import sweep_report

    metrics = args.metrics.split(",") if args.metrics else None
    for path in sweep_report(args.directory, x=args.x, metrics=metrics):
        print(f"wrote {path}")
    return 0


def _table2_ensemble(args: argparse.Namespace) -> int:
    from pydem_edu.runs.table2_ensemble import read_ensemble, write_ensemble_files

    ensemble = read_ensemble(args.directory)
    for path in write_ensemble_files(ensemble, args.out if args.out is not None else args.directory):
        print(f"wrote {path}")
    missing = ensemble.missing()
    print(f"table2-ensemble: {len(ensemble.models) - len(missing)} of {len(ensemble.models)} models with finished runs"
          + (f"; missing: {', '.join(m.removeprefix('model') for m in missing)}" if missing else ""))
    return 0


#: what ``pydem-edu --help`` says (the module docstring is for readers of the code)
DESCRIPTION = ("Discrete element runs of Banton et al. (2009): the section 3 avalanches (Table 2), the section 4 "
               "chutes and heaps, your own slopes, contact laws and parameter sweeps, each beside the paper.")
EPILOG = """examples:
  pydem-edu run model3 --quick --out avalanche     the main job: a quick avalanche to rest, with its figures
  pydem-edu scenario model3 > mine.toml            a preset as a file to edit, then: pydem-edu run mine.toml --out mine
  pydem-edu COMMAND --help                         what a command does, its options and an example

A mistake in the input is one line on stderr, exit status 2; a run that fails, exit 1; Ctrl-C 130, SIGTERM 143."""

#: each command's description (its --help) and an example; the one-line help of the command list is beside it
COMMAND_HELP = {
    "laws": ("The registered contact laws (built-in, from installed packages, from --law-file): each one's kind, "
             "parameters with their defaults, history fields, and whether it runs in the compiled engine.",
             "pydem-edu laws --law-file my_law.py"),
    "run": ("Run one scenario to its end and write its outputs (figures, animation, VTK frames, metrics.json beside "
            "the paper). SCENARIO is a preset or a .toml file; --quick takes the kind's reduced version (an "
            "avalanche: particles three times the paper's size; a chute or a heap: fewer particles).",
            "pydem-edu run model3 --quick --out avalanche\n  pydem-edu run mine.toml --out mine --law-file my_law.py"),
    "scenario": ("Print a preset (or normalise a scenario file) as a complete TOML scenario file, every key with its "
                 "unit: the way to start a scenario of your own.",
                 "pydem-edu scenario model3 --quick > mine.toml"),
    "table2": ("Run Table 2's models (all 16 by default) and write table2.md, table2.csv and figure7.png beside "
               "the paper's values.",
               "pydem-edu table2 --quick --models 1,3,13 --out table2"),
    "repose": ("The angle of repose of a laboratory material (section 4.2) over a few random packings, or, with "
               "--calibrate, the interparticle friction phi_m that gives a measured angle.",
               "pydem-edu repose --material glass --quick --out repose-glass"),
    "repose-fit": ("Does one heap procedure calibrate both materials? Fits a quantity of the repose tables against "
                   "the two materials' angles and predicts each from the other.",
                   "pydem-edu repose-fit glass/report.csv vestolen/report.csv --x pour_damping"),
    "section4": ("Run the repose tests and the chute experiments 87, 97 and 117, and write section4.md and "
                 "section4.csv beside the paper.",
                 "pydem-edu section4 --quick --out section4"),
    "sweep": ("Run a parameter study: a sweep file names a base scenario ([sweep] base = a preset or a file) and "
              "the values to vary ([grid]: every combination; [zip]: side by side; [[runs]]: one run each). Runs "
              "already done are kept; locally on --workers processes, or on a Dask cluster. docs/sweeps.md has "
              "the format.",
              "pydem-edu sweep study.toml --workers 2"),
    "sweep-report": ("Tables (report.csv, report.md) and plots of a sweep's metrics against its parameters.",
                     "pydem-edu sweep-report study --x phi_m --metrics L,G"),
    "table2-ensemble": ("Table 2 as the mean and spread over a sweep's packing seeds (e.g. the sweep "
                        "docs/results/table2_ensemble.toml), beside the paper.",
                        "pydem-edu table2-ensemble ensemble --out ensemble-report"),
    "demo": ("A small clump avalanche run to rest and drawn: a first look, a few seconds with --quick.",
             "pydem-edu demo --quick"),
    "bench": ("Throughput of the benchmark's column collapse (particle-steps per second), optionally beside "
              "LAMMPS on the same problem; docs/performance.md has the figures.",
              "pydem-edu bench --sizes 60 --kernel compiled --lammps"),
}


def _describe_commands(commands: argparse._SubParsersAction) -> None:
    """Give every command its description and example (:data:`COMMAND_HELP`)."""
    for name, command in commands.choices.items():
        description, example = COMMAND_HELP[name]
        command.description = textwrap.fill(description, 100)
        command.epilog = f"example:\n  {example}"
        command.formatter_class = argparse.RawDescriptionHelpFormatter


def build_parser() -> argparse.ArgumentParser:
    from pydem_edu import __version__

    parser = argparse.ArgumentParser(prog="pydem-edu", description=textwrap.fill(DESCRIPTION, 100), epilog=EPILOG,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"pydem-edu {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    from pydem_edu.scenarios.kinds import scenario_kinds

    presets = "; ".join(f"{kind.name}: {', '.join(kind.presets())}" for kind in scenario_kinds().values())
    law_files = argparse.ArgumentParser(add_help=False)
    law_files.add_argument("--law-file", action="append", default=[], metavar="PATH",
                           help="a Python file that registers contact laws of your own, loaded first so that a "
                           "scenario can name them (repeatable; it runs as an import does)")
    laws = commands.add_parser("laws", parents=[law_files], help="list the registered contact laws, their parameters "
                               "and history, and which run compiled")
    laws.set_defaults(handler=_laws)
    run = commands.add_parser("run", parents=[law_files], help="run a scenario of any kind (" + ", ".join(scenario_kinds())
                              + "): a preset or a scenario .toml, to rest")
    run.add_argument("scenario", help=f"a preset ({presets}) or a scenario file (see `pydem-edu scenario`)")
    run.add_argument("--out", required=True, help="output directory")
    run.add_argument("--quick", action="store_true", help="the reduced version: avalanches with 3 times larger "
                     "particles (9 times fewer), chutes with 2 times larger (4 times fewer)")
    run.add_argument("--overwrite", action="store_true", help="replace the files of an existing output directory")
    run.add_argument("--resume", action="store_true", help="continue a run interrupted by Ctrl-C or SIGTERM from "
                     "OUT/checkpoint.npz (give the same scenario and options)")
    run.add_argument("--no-vtk", action="store_true", help="skip the VTK frames")
    run.add_argument("--no-animation", action="store_true", help="skip the animation")
    run.add_argument("--cache", default=None, help="directory of reusable REDF packings (default: none)")
    run.set_defaults(handler=_run)

    scenario = commands.add_parser("scenario", parents=[law_files],
                                   help="print a preset of any kind (" + ", ".join(scenario_kinds())
                                   + ") as a TOML scenario file to copy and edit")
    scenario.add_argument("scenario", help=f"a preset ({presets}), or a .toml file to normalise")
    scenario.add_argument("--quick", action="store_true", help="the preset's quick version")
    scenario.set_defaults(handler=_scenario)

    table2 = commands.add_parser("table2", help="run Table 2 models and write table2.md / table2.csv beside the paper")
    table2.add_argument("--out", required=True, help="directory for table2.md, table2.csv, figure7.png")
    table2.add_argument("--models", default=None, help="comma-separated, e.g. 1,2,3 or model8b (default: all 16)")
    table2.add_argument("--quick", action="store_true", help="the reduced version of every model")
    table2.add_argument("--animation", action="store_true", help="each model's run also writes its animation")
    table2.add_argument("--workers", type=int, default=None, help="parallel processes (default: the number of cores)")
    table2.add_argument("--runs-dir", default=None, help="where each model's run goes (default: OUT/runs)")
    table2.add_argument("--cache", default=None, help="REDF packing cache (default: RUNS_DIR/packings)")
    table2.add_argument("--overwrite", action="store_true", help="replace the files of an existing output directory")
    table2.add_argument("--reuse", action="store_true", help="keep the models already finished in RUNS_DIR, run the rest")
    table2.set_defaults(handler=_table2)

    repose = commands.add_parser("repose", help="angle of repose of a lab material (section 4.2), or calibrate phi_m")
    from pydem_edu.scenarios.chute import LAB_MATERIALS
    from pydem_edu.scenarios.repose import POUR_PROCEDURES, QUICK, ReposeScenario

    repose.add_argument("--material", required=True, choices=tuple(LAB_MATERIALS),
                        help="a laboratory material of Table 4")
    repose.add_argument("--phi-m", type=float, default=None, help="interparticle friction [deg] (default: Table 5)")
    repose.add_argument("--seeds", type=int, default=3, help="random packings (default 3)")
    repose.add_argument("--calibrate", type=float, default=None, metavar="ANGLE",
                        help="find phi_m in [5, 45] deg giving this repose angle [deg] by bisection; exit status 1 "
                             "if no phi_m gets within 0.5 deg (calibration.json and .png say why)")
    defaults = ReposeScenario()
    repose.add_argument("--count", type=int, default=None, metavar="N",
                        help=f"particles in the pile (default {defaults.count}; {QUICK['count']} with --quick)")
    repose.add_argument("--pour-damping", type=float, default=None, metavar="CHI",
                        help="Cundall's local damping while the heap forms, in [0, 1) "
                             f"(default {defaults.pour_damping:g}, the calibrated value: docs/section4.md)")
    repose.add_argument("--base-disc-factor", type=float, default=None,
                        help="radius of the fixed base discs over the material's disc radius "
                             f"(default {defaults.base_disc_factor:g})")
    repose.add_argument("--pour-procedure", choices=POUR_PROCEDURES, default=None,
                        help="how the pile is made: the wedge left behind a gate, or poured from a hopper "
                             f"(default {defaults.pour_procedure})")
    repose.add_argument("--quick", action="store_true", help=f"a smaller heap ({QUICK['count']} particles)")
    repose.add_argument("--out", default="repose", help="output directory (default: ./repose)")
    repose.add_argument("--overwrite", action="store_true", help="replace the files of an existing output directory")
    repose.set_defaults(handler=_repose)

    fit = commands.add_parser("repose-fit", help="does one heap procedure calibrate both materials? fit a quantity on "
                                            "one material's heaps, predict the other's angle (docs/section4.md)")
    fit.add_argument("tables", nargs="+", help="report.csv tables of `pydem-edu sweep-report` over heaps")
    fit.add_argument("--x", default="pour_damping", help="the fitted quantity: a column of the tables "
                                                         "(default pour_damping)")
    fit.add_argument("--where", action="append", default=[], metavar="[BASE:]COLUMN=VALUE",
                     help="only the rows with this value, in the tables that have the column; BASE: only that "
                          "material's rows, a table without the column counting as the default (empty) value "
                          "(repeatable)")
    fit.add_argument("--default", action="append", default=[], metavar="COLUMN=VALUE",
                     help="the column's value in the tables without it (their sweep fixed it in [scenario]; "
                          "repeatable)")
    fit.add_argument("--tolerance", type=float, default=1.5, help="of the target angles [deg] (default 1.5)")
    fit.add_argument("--draws", type=int, default=4000, help="resamplings of the packings (default 4000)")
    fit.add_argument("--seed", type=int, default=0, help="of the resampling (default 0)")
    fit.add_argument("--out", default=None, help="also write the Markdown to this file")
    fit.set_defaults(handler=_repose_fit)

    section4 = commands.add_parser("section4", help="run the repose tests and chutes 87, 97, 117; write section4.md/.csv")
    section4.add_argument("--out", required=True, help="directory for section4.md, section4.csv and the figures")
    section4.add_argument("--quick", action="store_true", help="fewer, larger particles")
    section4.add_argument("--workers", type=int, default=None, help="parallel processes (default: the number of cores)")
    section4.add_argument("--seeds", type=int, default=3, help="random packings per repose test (default 3)")
    section4.add_argument("--runs-dir", default=None, help="where each chute run goes (default: OUT/runs)")
    section4.add_argument("--overwrite", action="store_true", help="replace the files of an existing output directory")
    section4.add_argument("--rerender", action="store_true",
                          help="run nothing: rewrite the tables and figures of OUT from its section4.json")
    section4.set_defaults(handler=_section4)

    sweep = commands.add_parser("sweep", parents=[law_files],
                                help="run a parameter study (a sweep file: docs/sweeps.md)")
    sweep.add_argument("file", help="the sweep file (.toml)")
    sweep.add_argument("--out", default=None, help="sweep directory (default: the file's name without .toml)")
    sweep.add_argument("--workers", type=int, default=None, help="local worker processes (default: the cores)")
    sweep.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run on this Dask distributed scheduler (e.g. tcp://10.0.0.5:8786) instead")
    sweep.add_argument("--retry-failed", action="store_true", help="run the failed runs again")
    sweep.set_defaults(handler=_sweep)

    report = commands.add_parser("sweep-report", help="tables and plots of a sweep's metrics against its parameters")
    report.add_argument("directory", help="the sweep directory (holding index.sqlite)")
    report.add_argument("--x", default=None, help="the parameter on the x axis (default: the first swept)")
    report.add_argument("--metrics", default=None, help="comma-separated metrics (default: L,F,G,sigma,V_m,zeta)")
    report.set_defaults(handler=_sweep_report)

    ensemble = commands.add_parser("table2-ensemble", help="Table 2 as means and spreads over a sweep's packing seeds "
                                   "(e.g. of docs/results/table2_ensemble.toml), beside the paper")
    ensemble.add_argument("directory", help="the sweep directory (holding index.sqlite and runs/)")
    ensemble.add_argument("--out", default=None, help="where table2_ensemble.csv, .md and figure7_ensemble.png go "
                          "(default: the sweep directory)")
    ensemble.set_defaults(handler=_table2_ensemble)

    demo = commands.add_parser("demo", help="run a small avalanche to rest and draw it")
    demo.add_argument("--out", default="demo", help="output directory (default: ./demo)")
    demo.add_argument("--overwrite", action="store_true", help="replace the files of an existing output directory")
    demo.add_argument("--quick", action="store_true", help="a smaller avalanche (a few seconds)")
    demo.add_argument("--max-time", type=float, default=30.0, help="simulated seconds at most (default 30)")
    demo.set_defaults(handler=_demo)

    bench = commands.add_parser("bench", help="throughput of the column collapse (optionally beside LAMMPS)")
    bench.add_argument("--sizes", default="30,60,120", help="column sides, comma-separated (N = side^2)")
    bench.add_argument("--steps", type=int, default=20000, help="time steps of each timed run (default 20000)")
    bench.add_argument("--kernel", default="auto",
                       help="contact kernel(s), comma-separated: auto, numpy, compiled (default auto)")
    bench.add_argument("--repeats", type=int, default=3, help="runs of each size and kernel; the median is "
                       "reported (default 3)")
    bench.add_argument("--lammps", action="store_true", help="also run LAMMPS on the same problem (see --lammps-script)")
    bench.add_argument("--lammps-script", default=None, help="path of lammps_throughput.sh")
    bench.add_argument("--threads", default="1", help="Numba threads of our runs, comma-separated (e.g. 1,2: "
                       "both, interleaved, and their ratio); LAMMPS then on as many MPI ranks")
    bench.add_argument("--skin", default="0.45", help="Verlet skin [m] (default 0.45, LAMMPS's), or 'engine': "
                       "the engine's default, what a user who sets nothing gets")
    bench.add_argument("--track-energy", action="store_true", help="keep the energy ledger during the run")
    bench.set_defaults(handler=_bench)
    _describe_commands(commands)
    return parser


def _require_seeds(seeds: int) -> None:
    if seeds < 1:
        raise InputError(f"--seeds {seeds} must be >= 1 (the number of random packings)")


def _print_error(command: str, error: BaseException | str) -> None:
    """One line on stderr: the error's message and its notes (where a failed run's records are)."""
    parts = [str(error), *getattr(error, "__notes__", ())]
    text = "; ".join(" ".join(line.strip() for line in str(part).splitlines() if line.strip()) for part in parts)
    print(f"pydem-edu {command}: error: {text}", file=sys.stderr)


def _say_what_the_engine_does() -> None:
    """The engine's INFO messages (a contact loop being compiled) on stderr, one line each, as the
    drivers' progress lines are; a library user sees them by configuring ``logging`` themselves."""
    import logging

    class CurrentStderr(logging.StreamHandler):
        """Writes to whatever ``sys.stderr`` is when a message comes (a caller may have replaced it)."""

        pydem_edu_cli = True

        @property
        def stream(self):
            return sys.stderr

        @stream.setter
        def stream(self, value: object) -> None:
            pass

    logger = logging.getLogger("pydem_edu")
    if not any(getattr(handler, "pydem_edu_cli", False) for handler in logger.handlers):
        handler = CurrentStderr()
        handler.setFormatter(logging.Formatter("pydem-edu: %(message)s"))
        logger.addHandler(handler)
        logger.setLevel(logging.INFO)


def main(argv: list[str] | None = None) -> int:
    from pydem_edu.io.files import is_write_refusal
    from pydem_edu.runs.interrupts import exit_status, sigterm_raises

    os.environ.setdefault("MPLBACKEND", "Agg")  # the commands write figures to files, never to a window
    args = build_parser().parse_args(argv)
    _say_what_the_engine_does()
    try:
        with sigterm_raises():  # SIGTERM (a scheduler's stop) ends a command as Ctrl-C does: cleanly
            if getattr(args, "law_file", None):
                from contact_laws.law_files import load_law_file

                for path in args.law_file:
                    load_law_file(path)
            return args.handler(args)
    except KeyboardInterrupt as interrupt:  # Ctrl-C: 130; SIGTERM: 143
        return exit_status(interrupt)
    except (SimulationError, OutputError) as error:  # a run that failed, or whose files could not all be written
        _print_error(args.command, error)
        return 1
    except (PydemError, FileNotFoundError, FileExistsError) as error:  # the user's input (module docstring)
        # PydemError: InputError (a bad value, with InputFileError and PreflightError) and UnknownNameError.
        # Not ValueError nor KeyError: those the library raises only for a bug, which shows its traceback.
        _print_error(args.command, error)
        return 2
    except OSError as error:  # the machine refused a write (a full disk, a read-only folder): one line
        if not is_write_refusal(error):
            raise  # another OSError is a bug, with its traceback
        _print_error(args.command, f"{error.filename or 'a file'}: {error.strerror or error}")
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
