"""The sweep's index: one SQLite file, shared by the coordinators working on one sweep directory.

Table ``runs``: ``key`` (the run's identity, a hash of its scenario), ``position`` (its order in
the sweep file), ``params`` (JSON of the swept values), ``status`` (pending, running, done,
failed), ``metrics`` (JSON), ``wall_s``, ``error`` (the exception's text), ``attempts``,
``started`` and ``finished`` (UNIX times), ``directory`` (the run's outputs, relative to the sweep
directory), and the run's claim: ``claim_token``, ``claim_pid``, ``claim_host`` and
``claim_until``.  Table ``sweep``: the sweep file's text at each start.

**Claims.**  A coordinator (a process running ``run_sweep``) runs a run only after claiming it
here: in one ``BEGIN IMMEDIATE`` transaction, which SQLite lets one connection at a time hold
(the others wait, up to ``BUSY_TIMEOUT_S``), it picks the first run to do that no live
coordinator holds and writes its own claim on it: a token unique to this coordinator, its
process id, its host name and the UNIX time until which the claim holds (a lease of
``LEASE_S`` seconds, renewed while the coordinator lives).  Two coordinators can therefore never
claim one run.  A claim ends when its run is recorded done or failed, or when its coordinator
releases it on the way out.  A claim is taken over when it is no longer held:

* its lease has lapsed (the coordinator stopped renewing it: it died, on any host), or
* its coordinator ran on this host and its process is gone (:func:`process_alive`): a
  coordinator killed and started again takes its runs back at once, without waiting for the lease.

Leases compare UNIX times written by different machines: their clocks must agree to well within
``LEASE_S``.  Several hosts may share one index on a network file system only if that file
system's locks work (SQLite's own caveat); one host is always safe.
"""

from __future__ import annotations

import json
import os
import socket
import sqlite3
import time
import uuid
from collections.abc import Collection, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from pydem_edu.errors import InputFileError
from pydem_edu.sweeps.processes import process_alive

SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    key TEXT PRIMARY KEY, position INTEGER, params TEXT NOT NULL, status TEXT NOT NULL,
    metrics TEXT, wall_s REAL, error TEXT, attempts INTEGER NOT NULL DEFAULT 0,
    started REAL, finished REAL, directory TEXT NOT NULL,
    claim_token TEXT, claim_pid INTEGER, claim_host TEXT, claim_until REAL);
CREATE TABLE IF NOT EXISTS sweep (started REAL, source TEXT);
"""

#: the claim's columns, added to an index written before runs were claimed
CLAIM_COLUMNS = {"claim_token": "TEXT", "claim_pid": "INTEGER", "claim_host": "TEXT", "claim_until": "REAL"}

STATUSES = ("pending", "running", "done", "failed")

#: how long a claim holds without being renewed [s]; a live coordinator renews it every LEASE_S / 6
LEASE_S = 120.0

#: how long a connection waits for another one's transaction to end before giving up [s]
BUSY_TIMEOUT_S = 60.0


@dataclass(frozen=True)
class Coordinator:
    """Who claims runs: a token unique to one ``run_sweep`` call, its process id and its host's name."""

    token: str
    pid: int
    host: str

    @classmethod
    def this_process(cls) -> Coordinator:
        """A new coordinator identity for this process (a new token at each call: one per sweep started)."""
        return cls(uuid.uuid4().hex, os.getpid(), socket.gethostname())


class SweepIndex:
    """The SQLite index of one sweep directory (``index.sqlite``).

    The connection is in autocommit mode: every write below is one explicit ``BEGIN IMMEDIATE``
    transaction (:meth:`_transaction`), so that claims are decided by one coordinator at a time.
    """

    def __init__(self, directory: str | Path) -> None:
        self.path = Path(directory) / "index.sqlite"
        self.connection = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT_S, isolation_level=None)
        self.connection.row_factory = sqlite3.Row
        try:
            self.connection.executescript(SCHEMA)
            if not self._has_claim_columns():  # an index written before the claims: they are added, once, under the lock
                with self._transaction():
                    present = self._column_names()
                    for name, sql_type in CLAIM_COLUMNS.items():
                        if name not in present:
                            self.connection.execute(f"ALTER TABLE runs ADD COLUMN {name} {sql_type}")
        except sqlite3.DatabaseError as error:  # the file is there but is not an SQLite database
            self.connection.close()
            raise InputFileError(f"sweep index {str(self.path)!r} cannot be opened: {error} "
                                 "(move it away and run the sweep again to rebuild it)") from None

    def close(self) -> None:
        self.connection.close()

    def _column_names(self) -> set[str]:
        return {row["name"] for row in self.connection.execute("PRAGMA table_info(runs)")}

    def _has_claim_columns(self) -> bool:
        return set(CLAIM_COLUMNS) <= self._column_names()

    @contextmanager
    def _transaction(self) -> Iterator[sqlite3.Connection]:
        """One write transaction, taken at once (``BEGIN IMMEDIATE``): committed, or rolled back on an error."""
        self.connection.execute("BEGIN IMMEDIATE")
        try:
            yield self.connection
        except BaseException:
            self.connection.execute("ROLLBACK")
            raise
        self.connection.execute("COMMIT")

    def record_start(self, source: str) -> None:
        with self._transaction():
            self.connection.execute("INSERT INTO sweep VALUES (?, ?)", (time.time(), source))

    def add(self, key: str, position: int, params: dict, directory: str) -> None:
        """Register a run (pending) unless it is already known."""
        with self._transaction():
            self.connection.execute(
                "INSERT OR IGNORE INTO runs (key, position, params, status, directory) VALUES (?, ?, ?, 'pending', ?)",
                (key, position, json.dumps(params), directory))
            self.connection.execute("UPDATE runs SET position = ? WHERE key = ?", (position, key))

    def reopen(self, key: str) -> None:
        """A run recorded done whose outputs are gone is pending again (to be run again)."""
        with self._transaction():
            self.connection.execute("UPDATE runs SET status = 'pending' WHERE key = ? AND status = 'done'", (key,))

    def set_running(self, key: str) -> None:
        with self._transaction():
            self.connection.execute("UPDATE runs SET status = 'running', attempts = attempts + 1, started = ?, "
                                    "error = NULL WHERE key = ?", (time.time(), key))

    def set_done(self, key: str, metrics: dict, wall_s: float) -> None:
        """Record the run done with its metrics; its claim ends."""
        with self._transaction():
            self.connection.execute("UPDATE runs SET status = 'done', metrics = ?, wall_s = ?, error = NULL, "
                                    f"finished = ?, {_NO_CLAIM} WHERE key = ?",
                                    (json.dumps(metrics), wall_s, time.time(), key))

    def set_failed(self, key: str, error: str, wall_s: float | None = None) -> None:
        """Record the run failed with its error's text; its claim ends."""
        with self._transaction():
            self.connection.execute(f"UPDATE runs SET status = 'failed', error = ?, wall_s = ?, finished = ?, {_NO_CLAIM} "
                                    "WHERE key = ?", (error, wall_s, time.time(), key))

    # --- claims (module docstring) -------------------------------------------------------------

    def claim_next(self, me: Coordinator, keys: Collection[str], retry: Mapping[str, int] | None = None) -> dict | None:
        """Claim for ``me`` the first run to do, in the sweep file's order, among ``keys``; None if there is none.

        A run to do is one no other live coordinator holds (:meth:`_held_by_another`) and that
        ``me`` does not hold already, and that is pending, running (an interrupted attempt, its
        claim lapsed), or failed with ``retry[key]`` attempts: ``retry`` is the failed runs'
        attempts when the coordinator started, so a failed run is retried once, and not again after
        another coordinator has retried it.  Returns the claimed row (params decoded).
        """
        retry = retry or {}
        wanted = set(keys)
        with self._transaction():
            now = time.time()
            for row in self.connection.execute("SELECT * FROM runs WHERE status != 'done' ORDER BY position").fetchall():
                if row["key"] not in wanted or row["claim_token"] == me.token or self._held_by_another(row, me, now):
                    continue
                if row["status"] == "failed" and retry.get(row["key"]) != row["attempts"]:
                    continue
                self.connection.execute("UPDATE runs SET claim_token = ?, claim_pid = ?, claim_host = ?, claim_until = ? "
                                        "WHERE key = ?", (me.token, me.pid, me.host, now + LEASE_S, row["key"]))
                return _decoded(row)
        return None

    def held_elsewhere(self, me: Coordinator, keys: Collection[str]) -> list[dict]:
        """The runs among ``keys`` that other live coordinators hold (running there), in the sweep file's order."""
        wanted, now = set(keys), time.time()
        rows = self.connection.execute("SELECT * FROM runs WHERE claim_token IS NOT NULL ORDER BY position").fetchall()
        return [_decoded(row) for row in rows if row["key"] in wanted and self._held_by_another(row, me, now)]

    def renew(self, me: Coordinator) -> None:
        """Extend the lease of every claim ``me`` holds to LEASE_S seconds from now."""
        with self._transaction():
            self.connection.execute("UPDATE runs SET claim_until = ? WHERE claim_token = ?", (time.time() + LEASE_S, me.token))

    def release(self, me: Coordinator) -> None:
        """End every claim ``me`` still holds (a coordinator on its way out: its unfinished runs are free again)."""
        with self._transaction():
            self.connection.execute(f"UPDATE runs SET {_NO_CLAIM} WHERE claim_token = ?", (me.token,))

    @staticmethod
    def _held_by_another(row: sqlite3.Row, me: Coordinator, now: float) -> bool:
        """Whether ``row`` is claimed by a coordinator other than ``me`` that still holds it (module docstring)."""
        if row["claim_token"] is None or row["claim_token"] == me.token:
            return False
        if row["claim_until"] is None or row["claim_until"] < now:  # its lease lapsed
            return False
        if row["claim_host"] == me.host and row["claim_pid"] and not process_alive(row["claim_pid"]):
            return False  # its coordinator ran here and is gone
        return True

    # --- reading ---------------------------------------------------------------------------------

    def rows(self) -> list[dict]:
        """Every run, in the sweep file's order, with params and metrics decoded."""
        return [_decoded(row) for row in self.connection.execute("SELECT * FROM runs ORDER BY position")]

    def failed_attempts(self) -> dict[str, int]:
        """The failed runs' attempts, by key (what ``retry`` of :meth:`claim_next` expects)."""
        return {row["key"]: row["attempts"] for row in self.connection.execute("SELECT key, attempts FROM runs "
                                                                              "WHERE status = 'failed'")}

    def counts(self) -> dict[str, int]:
        counts = dict.fromkeys(STATUSES, 0)
        for row in self.connection.execute("SELECT status, COUNT(*) FROM runs GROUP BY status"):
            counts[row[0]] = row[1]
        return counts


#: the SET clause that ends a run's claim
_NO_CLAIM = "claim_token = NULL, claim_pid = NULL, claim_host = NULL, claim_until = NULL"


def _decoded(row: sqlite3.Row) -> dict:
    item = dict(row)
    item["params"] = json.loads(item["params"])
    item["metrics"] = json.loads(item["metrics"]) if item["metrics"] else None
    return item
