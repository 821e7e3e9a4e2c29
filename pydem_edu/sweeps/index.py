"""The sweep's index: one SQLite file, written by the coordinating process only.

Table ``runs``: ``key`` (the run's identity, a hash of its scenario), ``position`` (its order in
the sweep file), ``params`` (JSON of the swept values), ``status`` (pending, running, done,
failed), ``metrics`` (JSON), ``wall_s``, ``error`` (the exception's text), ``attempts``,
``started`` and ``finished`` (UNIX times), ``directory`` (the run's outputs, relative to the sweep
directory).  Table ``sweep``: the sweep file's text at each start.
"""

from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path

from pydem_edu.errors import InputFileError

SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    key TEXT PRIMARY KEY, position INTEGER, params TEXT NOT NULL, status TEXT NOT NULL,
    metrics TEXT, wall_s REAL, error TEXT, attempts INTEGER NOT NULL DEFAULT 0,
    started REAL, finished REAL, directory TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS sweep (started REAL, source TEXT);
"""

STATUSES = ("pending", "running", "done", "failed")


class SweepIndex:
    """The SQLite index of one sweep directory (``index.sqlite``)."""

    def __init__(self, directory: str | Path) -> None:
        self.path = Path(directory) / "index.sqlite"
        self.connection = sqlite3.connect(self.path)
        self.connection.row_factory = sqlite3.Row
        try:
            self.connection.executescript(SCHEMA)
            self.connection.commit()
        except sqlite3.DatabaseError as error:  # the file is there but is not an SQLite database
            self.connection.close()
            raise InputFileError(f"sweep index {str(self.path)!r} cannot be opened: {error} "
                                 "(move it away and run the sweep again to rebuild it)") from None

    def close(self) -> None:
        self.connection.close()

    def record_start(self, source: str) -> None:
        with self.connection:
            self.connection.execute("INSERT INTO sweep VALUES (?, ?)", (time.time(), source))

    def add(self, key: str, position: int, params: dict, directory: str) -> None:
        """Register a run (pending) unless it is already known."""
        with self.connection:
            self.connection.execute(
                "INSERT OR IGNORE INTO runs (key, position, params, status, directory) VALUES (?, ?, ?, 'pending', ?)",
                (key, position, json.dumps(params), directory))
            self.connection.execute("UPDATE runs SET position = ? WHERE key = ?", (position, key))

    def set_running(self, key: str) -> None:
        with self.connection:
            self.connection.execute("UPDATE runs SET status = 'running', attempts = attempts + 1, started = ?, "
                                    "error = NULL WHERE key = ?", (time.time(), key))

    def set_done(self, key: str, metrics: dict, wall_s: float) -> None:
        with self.connection:
            self.connection.execute("UPDATE runs SET status = 'done', metrics = ?, wall_s = ?, error = NULL, "
                                    "finished = ? WHERE key = ?", (json.dumps(metrics), wall_s, time.time(), key))

    def set_failed(self, key: str, error: str, wall_s: float | None = None) -> None:
        with self.connection:
            self.connection.execute("UPDATE runs SET status = 'failed', error = ?, wall_s = ?, finished = ? "
                                    "WHERE key = ?", (error, wall_s, time.time(), key))

    def rows(self) -> list[dict]:
        """Every run, in the sweep file's order, with params and metrics decoded."""
        result = []
        for row in self.connection.execute("SELECT * FROM runs ORDER BY position"):
            item = dict(row)
            item["params"] = json.loads(item["params"])
            item["metrics"] = json.loads(item["metrics"]) if item["metrics"] else None
            result.append(item)
        return result

    def counts(self) -> dict[str, int]:
        counts = dict.fromkeys(STATUSES, 0)
        for row in self.connection.execute("SELECT status, COUNT(*) FROM runs GROUP BY status"):
            counts[row[0]] = row[1]
        return counts
