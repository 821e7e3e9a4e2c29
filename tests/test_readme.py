"""The README's numbers come from the README's code: its first example prints the rebounds the text quotes
(and the documentation site's first page, docs/index.md, quotes the same)."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).parents[1] / "README.md"


def test_the_first_examples_rebounds_are_the_ones_the_readme_quotes():
    text = README.read_text()
    example = text.split("## A first example", 1)[1].split("```python", 1)[1].split("```", 1)[0]
    drops = example.split("sim = column_collapse", 1)[0]  # the four drops, not the column and its figure
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile(drops, str(README), "exec"), {})
    measured = [float(m) for m in re.findall(r"rebound (\d\.\d{3}) m of 1 m", printed.getvalue())]
    quoted = re.search(r"measured (\d\.\d{3}), (\d\.\d{3}), (\d\.\d{3}) and (\d\.\d{3})", text)
    assert quoted is not None and len(measured) == 4, printed.getvalue()
    assert measured == [float(v) for v in quoted.groups()], (measured, quoted.group(0))


def test_the_sites_first_page_quotes_the_readmes_rebounds():
    pattern = r"measured (\d\.\d{3}), (\d\.\d{3}), (\d\.\d{3}) and (\d\.\d{3})"
    index = README.parent / "docs" / "index.md"
    assert re.search(pattern, index.read_text()).groups() == re.search(pattern, README.read_text()).groups()
