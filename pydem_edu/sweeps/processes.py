"""The processes of a sweep: whether a coordinator is alive, and pool workers that end with theirs.

A local pool worker waits on a pipe for its next run.  When its coordinator is killed (SIGKILL,
the out-of-memory killer), nothing ends the worker: it finishes the run it has, then blocks on
that pipe for ever (the pipe's other end is also held open by its sibling workers), holding its
memory and, worse, writing into a run directory that a restarted coordinator has already taken
over and cleared.  :func:`end_with_coordinator`, the pool's initializer, ties each worker to its
coordinator with two guards:

1. **Linux**: ``prctl(PR_SET_PDEATHSIG, SIGKILL)``, called through ``ctypes`` from the C
   library.  The kernel then sends the worker SIGKILL the moment its parent exits, however it
   exits.  It needs no thread, so it also works while the worker is deep in a compiled kernel.
   Its one caveat: the "parent" is the *thread* that started the worker, so the pool must be
   created and used by one thread that outlives it (the runner does so).
2. **Everywhere on POSIX**: a daemon watchdog thread in the worker looks every
   ``WATCH_INTERVAL_S`` seconds whether its parent process has changed (an orphan is adopted by
   init or a subreaper) or the coordinator is gone, and then ends the worker with ``os._exit``
   (no clean-up handlers, no flushing into a pipe nobody reads).  This covers systems without
   ``prctl`` and the ``forkserver`` start method, where the worker's parent is the fork server,
   which itself exits with the coordinator.

Either way the run the worker had is left as an interrupted attempt (a run directory without a
``metrics.json``), which the next coordinator clears and runs again.  On Windows neither guard
exists (no ``prctl``; an orphan keeps its parent's pid): a worker there may outlive its coordinator.

:func:`process_alive` is what the claims in the index (:mod:`pydem_edu.sweeps.index`) use to see
that a coordinator on this host is gone, without waiting for its lease to lapse.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys
import threading
import time
from pathlib import Path

#: how often a worker's watchdog thread looks for its coordinator [s]
WATCH_INTERVAL_S = 0.5

#: the prctl option that asks for a signal when the parent exits (linux/prctl.h)
PR_SET_PDEATHSIG = 1

#: the exit status of a worker that ended because its coordinator had died (128 + SIGKILL, as the kernel's)
ORPHAN_EXIT_STATUS = 137


def process_alive(pid: int) -> bool:
    """Whether process ``pid`` runs on this host: it exists and is not a zombie (dead, waiting to be reaped).

    ``os.kill(pid, 0)`` sends no signal, it only checks that the process exists; a zombie passes
    that check, so on Linux its state is read from ``/proc/PID/stat`` too.  On Windows
    ``os.kill`` would terminate the process, so there the answer is always True (unknown: the
    lease decides).
    """
    if pid <= 0:
        raise ValueError(f"pid = {pid} must be a positive process id")
    if os.name == "nt":
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # it exists, but belongs to another user
        return True
    stat = Path(f"/proc/{pid}/stat")
    if not stat.parent.parent.is_dir():  # no /proc (not Linux): os.kill's answer stands
        return True
    try:  # the state is the field after the command name in parentheses (which may hold spaces)
        state = stat.read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):  # it ended between the two looks
        return False
    return state not in ("Z", "X")  # zombie, or dead


def _kill_me_when_parent_exits() -> bool:
    """Ask the Linux kernel for SIGKILL when this process's parent exits; False where it cannot be asked."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0
    except (OSError, AttributeError):  # no C library found, or one without prctl
        return False


def _watch(coordinator_pid: int, parent_pid: int) -> None:
    """The watchdog thread's loop: end this worker once its parent changes or its coordinator is gone."""
    while os.getppid() == parent_pid and process_alive(coordinator_pid):
        time.sleep(WATCH_INTERVAL_S)
    os._exit(ORPHAN_EXIT_STATUS)


def end_with_coordinator(coordinator_pid: int) -> None:
    """Tie this pool worker to ``coordinator_pid`` (the initializer of the runner's pools; module docstring).

    Runs in the worker before its first run.  The parent is read first, then the kernel is asked
    for SIGKILL on the parent's exit, then the watchdog starts: a coordinator that died before
    any of this (the worker already adopted by init) is seen by the watchdog's first look.
    """
    if os.name == "nt":
        return
    parent_pid = os.getppid()
    _kill_me_when_parent_exits()
    threading.Thread(target=_watch, args=(coordinator_pid, parent_pid), name="end-with-coordinator",
                     daemon=True).start()
