"""Sections of a generated Markdown file that different scripts own.

docs/results.md holds the depth tables (benchmarks/results_tables.py) and the grasp table
(benchmarks/grasp_table.py). Each script rewrites only the text between its own markers
`<!-- begin NAME -->` and `<!-- end NAME -->`, so regenerating one table never drops the other.
"""

from __future__ import annotations

import re
from pathlib import Path

from aispo import atomic


def replace_section(path: Path, name: str, body: str, header: str = "") -> None:
    """Put `body` between NAME's markers in `path` (appended when the markers are absent; the file is created
    with `header` first when it does not exist). Written to a temporary name, then renamed."""
    begin, end = f"<!-- begin {name} -->", f"<!-- end {name} -->"
    block = f"{begin}\n{body.rstrip()}\n{end}"
    text = path.read_text() if path.is_file() else header
    pattern = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.S)
    if pattern.search(text):
        text = pattern.sub(lambda _: block, text, count=1)
    else:
        text = text.rstrip() + ("\n\n" if text.strip() else "") + block + "\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic.write_text(path, text)
