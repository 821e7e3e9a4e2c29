"""The package stands on its own: nothing it ships cites a file or an issue its users do not have.

Code, docs and tutorials cite the project's own notes on the paper, docs/paper-notes.md, by section
("docs/paper-notes.md, stiffness"), never the developers' private notes or shared folders, and say
what they mean instead of pointing at an issue number.  The raw benchmark outputs
(docs/bench-*.txt) are kept as they were printed and are not checked.
"""

import re
import unicodedata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CHECKED_DIRS = ("pydem_edu", "contact_laws", "docs", "tutorials")
CHECKED_FILES = ("README.md", "pyproject.toml", "mkdocs.yml")
BINARY_SUFFIXES = {".png", ".jpg", ".jpeg", ".gif", ".mp4", ".npz", ".npy", ".pkl", ".vtu", ".pyc", ".so"}

FORBIDDEN = {
    "the private notes, by section": re.compile(r"NOTES\s*(?:sections?|§)"),
    "the private notes file": re.compile(r"NOTES\.md"),
    "a folder outside the repository": re.compile(r"\.\./shared"),
    "an issue by number": re.compile(r"\bissue(?:'s)?\s*#?\s*\d", re.IGNORECASE),
}
CITATION = re.compile(r"docs/paper-notes\.md,\s+(.{0,80})", re.DOTALL)
ANCHOR = re.compile(r"paper-notes\.md#([\w-]+)")


def _shipped_text_files() -> list[Path]:
    files = {ROOT / name for name in CHECKED_FILES}
    for directory in CHECKED_DIRS:
        for path in (ROOT / directory).rglob("*"):
            if not path.is_file() or "__pycache__" in path.parts or path.suffix.lower() in BINARY_SUFFIXES:
                continue
            if path.parent == ROOT / "docs" and path.name.startswith("bench-") and path.suffix == ".txt":
                continue  # raw benchmark output, kept as printed
            files.add(path)
    unique = {path.resolve(): path for path in sorted(files, reverse=True)}  # docs/tutorials is a link
    return sorted(unique.values())


def _text(path: Path) -> str | None:
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        return None


def _slug(heading: str) -> str:
    ascii_heading = unicodedata.normalize("NFKD", heading).encode("ascii", "ignore").decode()
    return re.sub(r"[\s]+", "-", re.sub(r"[^\w\s-]", "", ascii_heading).strip().lower())


def _paper_notes_headings() -> list[str]:
    text = (ROOT / "docs" / "paper-notes.md").read_text(encoding="utf-8")
    return [line[3:].strip() for line in text.splitlines() if line.startswith("## ")]


def test_the_files_we_check_exist():
    files = _shipped_text_files()
    names = {path.relative_to(ROOT).as_posix() for path in files}
    assert {"README.md", "docs/paper-notes.md", "pydem_edu/simulation.py", "contact_laws/hysteretic_cr.py"} <= names
    assert any(name.startswith("tutorials/") for name in names)
    assert not any(name.startswith("docs/bench-") for name in names)


def test_no_citation_of_private_notes_shared_folders_or_issue_numbers():
    offending = []
    for path in _shipped_text_files():
        text = _text(path)
        if text is None:
            continue
        for number, line in enumerate(text.splitlines(), start=1):
            for what, pattern in FORBIDDEN.items():
                if pattern.search(line):
                    offending.append(f"{path.relative_to(ROOT)}:{number}: cites {what}: {line.strip()}")
    assert not offending, "\n".join(offending)


def test_citations_of_the_paper_notes_name_one_of_its_sections():
    headings = _paper_notes_headings()
    names = [" ".join(h.lower().split()) for h in headings]
    anchors = {_slug(h) for h in headings}
    assert {"stiffness", "section 3 geometry", "porosity and particle counts", "measurements", "rebound law",
            "cundall damping", "section 4 chute and calibration"} <= set(names)
    bad = []
    for path in _shipped_text_files():
        text = _text(path)
        if text is None:
            continue
        flat = " ".join(re.sub(r"\n\s*#?\s*", " ", text).split())  # docstrings and comments wrap lines
        flat = re.sub(r"""(["'])\s+\1""", "", flat)  # so do string literals joined across lines: "a, " "b"
        for match in CITATION.finditer(flat):
            cited = match.group(1).lower()
            if not any(cited.startswith(name) for name in names):
                bad.append(f"{path.relative_to(ROOT)}: docs/paper-notes.md, {match.group(1)[:40]}...")
        for match in ANCHOR.finditer(text):
            if match.group(1) not in anchors:
                bad.append(f"{path.relative_to(ROOT)}: no section with the anchor #{match.group(1)}")
    assert not bad, "\n".join(bad) + f"\nsections: {headings}"
