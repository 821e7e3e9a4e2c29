"""Execute a sweep: the missing runs on a local process pool or an existing Dask cluster.

``run_sweep(path)`` (``pydem-edu sweep FILE.toml``):

* reads and validates the sweep file (:mod:`pydem_edu.sweeps.spec`) before anything runs;
* registers every run in ``DIR/index.sqlite`` (:mod:`pydem_edu.sweeps.index`) and runs the ones
  that are missing: not done, or done but without their ``metrics.json``; failed runs are run
  again only with ``retry_failed`` (once: not again after another coordinator has retried them);
* claims each run in the index just before running it, one at a time as its workers come free
  (a lease naming this process and host, :class:`_Claims`): coordinators started on one sweep
  directory share its runs and never run one twice.  One that finds nothing left to claim waits
  for the runs the others hold, and takes over those whose coordinator dies;
* each run writes its own directory ``DIR/runs/KEY`` as ``pydem-edu run`` does (without VTK and
  animation); a directory that already holds a ``metrics.json`` is never overwritten (its result
  is taken as it is), one without is an interrupted attempt and is cleared first;
* workers: ``workers`` local processes (default: the number of cores), which end with their
  coordinator however it dies (:mod:`pydem_edu.sweeps.processes`), or, with ``scheduler``, the
  workers of the Dask distributed cluster at that address (Dask's own ``Client``; Dask
  reschedules the run of a worker that dies, and reports ``KilledWorker`` after
  ``distributed.scheduler.allowed-failures`` deaths, 3 by default);
* a run that raises is recorded as failed with its error, the others go on; a local worker
  process that dies breaks the pool: the runs it lost that had not started go to a new pool, the
  ones that had started run once more, each alone, and one whose lone worker dies too is recorded
  as failed (``_run_locally``);
* one progress line: done / running / failed of the total, and the ETA.

Killed at any point and started again, a sweep runs only what is missing.
"""

from __future__ import annotations

import json
import os
import queue
import shutil
import sys
import time as wallclock
import traceback
from collections import deque
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor
from concurrent.futures import wait as local_wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict
from pathlib import Path

from contact_laws.law_files import loaded_law_files
from pydem_edu.errors import InputError
from pydem_edu.io.files import make_directory
from pydem_edu.sweeps.index import LEASE_S, Coordinator, SweepIndex
from pydem_edu.sweeps.processes import end_with_coordinator
from pydem_edu.sweeps.spec import SweepSpec, load_sweep
from pydem_edu.validation import require_count

#: how often a coordinator renews the leases of the runs it holds [s] (a sixth of the lease)
RENEW_INTERVAL_S = LEASE_S / 6

#: how often a coordinator with nothing left to claim looks whether the others' runs have ended [s]
WAIT_POLL_S = 1.0

#: a run to execute: its key and its scenario's fields
Run = tuple[str, dict]


def summarize(metrics: dict) -> dict:
    """The numbers of a run's metrics.json that the index keeps: its measurements and how it ended."""
    summary = {k: v for k, v in (metrics.get("ours") or {}).items() if isinstance(v, int | float | bool) or v is None}
    summary["at_rest"] = bool(metrics.get("at_rest"))
    summary["stop_reason"] = metrics.get("stop_reason", "")
    summary["simulated_s"] = metrics.get("simulated_time_after_release_s")
    return summary


def execute_run(kind: str, scenario_fields: dict, directory: str, cache_dir: str | None = None,
                law_files: tuple[str, ...] = ()) -> dict:
    """Run one scenario of ``kind`` (a registered kind's name, :mod:`pydem_edu.scenarios.kinds`) into
    ``directory`` (in a worker process); returns {"metrics", "wall_s", "reused"}.  ``law_files``: the
    coordinator's law files (:func:`contact_laws.law_files.loaded_law_files`), loaded first, so that a
    scenario naming a law of the user's own finds it in the worker too."""
    from contact_laws.law_files import load_law_files

    load_law_files(law_files)
    out = Path(directory)
    done = out / "metrics.json"
    if done.exists():  # finished earlier (the coordinator stopped before recording it): never redone
        metrics = json.loads(done.read_text())
        return {"metrics": summarize(metrics), "wall_s": metrics.get("wall_time_s", {}).get("total"), "reused": True}
    if out.exists():  # the remains of an interrupted attempt
        shutil.rmtree(out)
    out.mkdir(parents=True)
    started = wallclock.perf_counter()
    from pydem_edu.scenarios.kinds import scenario_kind

    scenario_type = scenario_kind(kind)
    scenario_type.run_function()(scenario_type.scenario_class(**scenario_fields), out, cache_dir=cache_dir,
                                 progress=False, vtk=False, animation=False)
    wall_s = wallclock.perf_counter() - started
    # summarised from the file, as a reused run is: the index then holds what metrics.json says (null, not NaN)
    return {"metrics": summarize(json.loads(done.read_text())), "wall_s": wall_s, "reused": False}


class _Progress:
    def __init__(self, total: int, concurrency: int, enabled: bool) -> None:
        self.total, self.concurrency, self.enabled = total, max(1, concurrency), enabled
        self.started = wallclock.perf_counter()
        self.finished_walls: list[float] = []
        self.last_counts: tuple[int, int, int] | None = None

    def show(self, counts: dict[str, int], running: int) -> None:
        if not self.enabled:
            return
        done, failed = counts.get("done", 0), counts.get("failed", 0)
        finished = done + failed
        width = 30
        filled = int(width * finished / max(self.total, 1))
        left = self.total - finished
        eta = ""
        if self.finished_walls and left:
            mean = sum(self.finished_walls) / len(self.finished_walls)
            seconds = mean * left / self.concurrency
            eta = f"  ETA {int(seconds // 60)}m{int(seconds % 60):02d}s"
        text = f"[{'#' * filled}{' ' * (width - filled)}] {done}/{self.total} done, {running} running, {failed} failed{eta}"
        if sys.stderr.isatty():  # redrawn in place on a terminal
            sys.stderr.write(f"\r{text}   ")
        elif (done, failed, running) != self.last_counts:  # a log file: a line when something changed
            sys.stderr.write(text + "\n")
        self.last_counts = (done, failed, running)
        sys.stderr.flush()

    def note(self, text: str) -> None:
        """A line of its own, under the progress line (only when progress is shown)."""
        if self.enabled:
            sys.stderr.write(f"\n{text}\n")

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write(f"\n{self.total} runs accounted for in {wallclock.perf_counter() - self.started:.0f} s\n")


def _error_text(error: BaseException) -> str:
    lines = traceback.format_exception_only(type(error), error)
    return "".join(lines).strip()


class _Claims:
    """This coordinator's side of the claims in the index (:mod:`pydem_edu.sweeps.index`).

    Built once per ``run_sweep``: it registers the sweep's runs, reopens those recorded done whose
    ``metrics.json`` is gone, and notes the failed runs' attempts (with ``retry_failed``).  Then
    :meth:`next` claims one run at a time, :meth:`keep_alive` renews the leases, and
    :meth:`next_or_wait` waits for the runs other coordinators hold.
    """

    def __init__(self, spec: SweepSpec, index: SweepIndex, out: Path, retry_failed: bool) -> None:
        self.spec, self.index = spec, index
        self.me = Coordinator.this_process()
        self.params: dict[str, dict] = {}  # key -> the run's swept values, in the sweep file's order
        for position, params in enumerate(spec.runs):
            key = spec.key(params)
            index.add(key, position, params, f"runs/{key}")
            self.params[key] = params
        self.position = {key: number for number, key in enumerate(self.params)}
        for row in index.rows():
            if row["key"] in self.params and row["status"] == "done" and not (out / row["directory"] / "metrics.json").exists():
                index.reopen(row["key"])
        self.retry = index.failed_attempts() if retry_failed else {}
        self.renewed = wallclock.monotonic()

    def next(self) -> Run | None:
        """Claim the next run to do (the first, in the sweep file's order); None when none is left unclaimed."""
        row = self.index.claim_next(self.me, self.params, self.retry)
        if row is None:
            return None
        return row["key"], asdict(self.spec.scenario(self.params[row["key"]]))

    def keep_alive(self) -> None:
        """Renew the leases of the runs this coordinator holds, once RENEW_INTERVAL_S has passed since the last time."""
        if wallclock.monotonic() - self.renewed >= RENEW_INTERVAL_S:
            self.index.renew(self.me)
            self.renewed = wallclock.monotonic()

    def next_or_wait(self, bar: _Progress) -> Run | None:
        """The next run to do; when other coordinators hold every run left, wait for them.

        Returns None once no other coordinator holds any of this sweep's runs (they ended, done or
        failed), or a run as soon as one comes free (its coordinator died: the claim is taken over).
        """
        told = False
        while (run := self.next()) is None:
            others = self.index.held_elsewhere(self.me, self.params)
            if not others:
                return None
            if not told:
                holders = ", ".join(sorted({f"pid {row['claim_pid']} on {row['claim_host']}" for row in others}))
                bar.note(f"{len(others)} run(s) are running in another coordinator ({holders}): waiting for them")
                told = True
            bar.show(self.index.counts(), len(others))
            wallclock.sleep(WAIT_POLL_S)
        return run

    def in_file_order(self, runs: list[Run]) -> list[Run]:
        return sorted(runs, key=lambda run: self.position[run[0]])


def run_sweep(path: str | Path, out: str | Path | None = None, workers: int | None = None,
              scheduler: str | None = None, retry_failed: bool = False, progress: bool = True) -> dict[str, int]:
    """Run the missing runs of the sweep file ``path`` into ``out`` (default: the file's name without .toml).

    Another coordinator may work on the same ``out`` at the same time: the two share the runs
    (module docstring).  Returns the index's final counts by status, once no run of the sweep is
    running anywhere.
    """
    if workers is not None:
        require_count("workers", workers)
    spec = load_sweep(path)
    out = Path(out) if out is not None else Path(path).with_suffix("")
    make_directory(out, "sweep directory")
    (out / "runs").mkdir(exist_ok=True)
    index = SweepIndex(out)
    claims = None
    try:
        index.record_start(spec.source)
        claims = _Claims(spec, index, out, retry_failed)
        if scheduler:
            _run_on_dask(spec, index, claims, out, scheduler, progress)
        else:
            _run_locally(spec, index, claims, out, workers or os.cpu_count() or 1, progress)
        return index.counts()
    finally:
        if claims is not None:  # stopped by an error or Ctrl-C: the runs it held are free for the next coordinator
            index.release(claims.me)
        index.close()


def _record(index: SweepIndex, key: str, result: dict, bar: _Progress) -> None:
    index.set_done(key, result["metrics"], result["wall_s"] if result["wall_s"] is not None else float("nan"))
    if result["wall_s"] is not None and not result.get("reused"):
        bar.finished_walls.append(result["wall_s"])


def _clear_interrupted_attempt(directory: Path) -> None:
    """Remove a run directory without a metrics.json (then a run directory means "started in this pool")."""
    if directory.exists() and not (directory / "metrics.json").exists():
        shutil.rmtree(directory)


def _run_locally(spec: SweepSpec, index: SweepIndex, claims: _Claims, out: Path, workers: int, progress: bool) -> None:
    """Run the runs this coordinator claims on pools of ``workers`` local processes, and go on when a worker dies.

    A worker that dies (a crash in compiled code, the out-of-memory killer) breaks its whole pool:
    every run not finished there reports BrokenProcessPool, without saying which run killed it.
    The lost runs that had not started (no run directory yet) go to a new pool as they are; the
    ones that had started are suspects, and each runs once more alone, in a pool of one worker.
    A suspect whose lone worker dies too is recorded as failed; the others of the sweep go on.
    The lost runs stay claimed by this coordinator throughout.  Once nothing is left to claim,
    the coordinator waits for the runs other coordinators hold (:meth:`_Claims.next_or_wait`).
    """
    bar = _Progress(len(spec.runs), workers, progress)
    cache = str(out / "packings")
    held: list[Run] = []  # claimed here, to be run first by the next pool
    while True:
        lost = _run_pool(spec, index, claims, out, held, workers, cache, bar, claim_more=True)
        started = [run for run in lost if (out / "runs" / run[0]).exists()]
        suspects = started or lost  # none had started (a worker died between runs): each is tried alone
        if lost:
            bar.note(f"a worker process died: {len(suspects)} run(s) that had started run again one at a time, "
                     f"{len(lost) - len(suspects)} go to a new pool")
        for run in suspects:
            if _run_pool(spec, index, claims, out, [run], 1, cache, bar, claim_more=False):
                index.set_failed(run[0], "its worker process died during the run, also when it ran alone "
                                         "(BrokenProcessPool)")
        held = [run for run in lost if run not in suspects]
        if not held:
            run = claims.next_or_wait(bar)
            if run is None:
                break
            held = [run]
    bar.close()


def _run_pool(spec: SweepSpec, index: SweepIndex, claims: _Claims, out: Path, runs: list[Run], workers: int,
              cache: str, bar: _Progress, claim_more: bool) -> list[Run]:
    """Run ``runs`` (claimed already) and, with ``claim_more``, the runs claimed next, on one new pool.

    The pool has ``workers`` processes, each tied to this coordinator (:func:`end_with_coordinator`),
    and holds at most ``workers`` runs at a time: a run is claimed only when a worker is free for
    it, so another coordinator on the same sweep gets the rest.  Each result is recorded in the
    index; the leases are renewed while the runs go on.  Returns the runs lost because the pool
    broke (a worker process died), in the sweep file's order.
    """
    waiting = deque(runs)  # claimed, not submitted yet
    in_flight: dict[Future, Run] = {}
    lost: list[Run] = []
    broken = False
    # the pool is created, used and shut down by this one thread: the parent whose exit the workers watch
    with ProcessPoolExecutor(max_workers=workers, initializer=end_with_coordinator, initargs=(os.getpid(),)) as pool:
        while True:
            while not broken and len(in_flight) < workers:
                if waiting:
                    run = waiting.popleft()
                else:
                    run = claims.next() if claim_more else None
                if run is None:
                    break
                key, fields = run
                _clear_interrupted_attempt(out / "runs" / key)
                try:
                    future = pool.submit(execute_run, spec.kind, fields, str(out / "runs" / key), cache,
                                         loaded_law_files())
                except BrokenProcessPool:  # a worker died while runs were still being submitted
                    lost.append(run)
                    broken = True
                    break
                index.set_running(key)
                in_flight[future] = run
            if not in_flight:
                break
            bar.show(index.counts(), len(in_flight))
            finished, _ = local_wait(in_flight, timeout=RENEW_INTERVAL_S, return_when=FIRST_COMPLETED)
            claims.keep_alive()
            for future in finished:
                run = in_flight.pop(future)
                try:
                    _record(index, run[0], future.result(), bar)
                except BrokenProcessPool:
                    lost.append(run)
                    broken = True
                except Exception as error:  # the run's own error: recorded, the others go on
                    index.set_failed(run[0], _error_text(error))
            bar.show(index.counts(), len(in_flight))
    return claims.in_file_order(lost + list(waiting))  # with the runs never submitted


def _run_on_dask(spec: SweepSpec, index: SweepIndex, claims: _Claims, out: Path, scheduler: str, progress: bool) -> None:
    """Run the runs this coordinator claims on the Dask cluster at ``scheduler``, as many at a time as it has threads."""
    from distributed import Client

    try:
        client = Client(scheduler, timeout="30s")
    except (OSError, ValueError) as error:  # no scheduler there, or not an address
        raise InputError(f"scheduler = {scheduler!r}: cannot connect to a Dask scheduler there ({error})") from None
    with client:
        def threads() -> int:  # asked again at each step: a cluster may grow or shrink
            return max(1, sum(client.nthreads().values()))

        bar = _Progress(len(spec.runs), threads(), progress)
        cache = str((out / "packings").resolve())
        in_flight: dict = {}
        finished: queue.SimpleQueue = queue.SimpleQueue()  # the futures, as they end (put there by Dask's thread)

        def submit(run: Run) -> None:
            key, fields = run
            index.set_running(key)
            # no retries=: those rerun a run that raised, and a run's own error comes back the same.  A run
            # whose worker dies is rescheduled by the scheduler itself, up to its allowed-failures (3 by
            # default) deaths, after which the future raises KilledWorker and the run is recorded as failed.
            future = client.submit(execute_run, spec.kind, fields, str((out / "runs" / key).resolve()), cache,
                                   loaded_law_files(), key=f"pydem-run-{key}-{wallclock.time_ns()}", pure=False)
            in_flight[future] = key
            future.add_done_callback(finished.put)

        while True:
            while len(in_flight) < threads() and (run := claims.next()) is not None:
                submit(run)
            if not in_flight:
                run = claims.next_or_wait(bar)
                if run is None:
                    break
                submit(run)
            bar.show(index.counts(), len(in_flight))
            try:
                future = finished.get(timeout=RENEW_INTERVAL_S)
            except queue.Empty:  # nothing ended yet: time to renew the leases
                claims.keep_alive()
                continue
            claims.keep_alive()
            key = in_flight.pop(future)
            try:
                _record(index, key, future.result(), bar)
            except Exception as error:  # the run's error, or KilledWorker after repeated worker deaths
                index.set_failed(key, _error_text(error))
            bar.show(index.counts(), len(in_flight))
        bar.close()
