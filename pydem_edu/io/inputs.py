"""Input files read with errors that name the file: a scenario or sweep file (TOML), a results file (JSON).

A missing file raises FileNotFoundError; a directory, an unreadable file, text that is not UTF-8
or not valid TOML / JSON raise :class:`~pydem_edu.errors.InputFileError` (a ValueError).  Each
message is one line with the file's path, and the line and column of a syntax error.
"""

from __future__ import annotations

import json
import re
import tomllib
from pathlib import Path

from pydem_edu.errors import InputFileError

_TOML_WHERE = re.compile(r"^(?P<message>.*) \(at (?P<where>line \d+, column \d+|end of document)\)$")


def read_text(path: str | Path, what: str = "file") -> str:
    """The text of ``path`` (UTF-8); ``what`` names it in the error ("scenario file", "sweep file", ...)."""
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FileNotFoundError(f"{what} {str(path)!r} does not exist") from None
    except IsADirectoryError:
        raise InputFileError(f"{what} {str(path)!r} is a directory, not a file") from None
    except OSError as error:  # permission denied, a parent that is a file, ...
        raise InputFileError(f"{what} {str(path)!r} cannot be read: {error.strerror or error}") from None
    except UnicodeDecodeError as error:
        raise InputFileError(f"{what} {str(path)!r} is not a UTF-8 text file (byte {error.start}: {error.reason})") \
            from None


def read_toml(path: str | Path, what: str = "file") -> dict:
    """The TOML file ``path`` as a dict; a syntax error names the file, the line and the column."""
    return parse_toml(read_text(path, what), path, what)


def parse_toml(text: str, path: str | Path, what: str = "file") -> dict:
    """``text``, read from ``path``, as TOML; a syntax error names the file, the line and the column."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        match = _TOML_WHERE.match(str(error))
        detail = f"{match['message']} at {match['where']}" if match else str(error)
        raise InputFileError(f"{what} {str(path)!r} is not valid TOML: {detail}") from None


def read_json(path: str | Path, what: str = "file") -> object:
    """The JSON file ``path``; a syntax error names the file, the line and the column."""
    text = read_text(path, what)
    try:
        return json.loads(text)
    except json.JSONDecodeError as error:
        raise InputFileError(f"{what} {str(path)!r} is not valid JSON: {error.msg} at line {error.lineno}, "
                             f"column {error.colno}") from None
