"""Sections of a generated Markdown file that different scripts own.

docs/results.md holds the depth tables (benchmarks/results_tables.py) and the grasp table
(benchmarks/grasp_table.py). Each script rewrites only the text between its own markers
`<!-- begin NAME -->` and `<!-- end NAME -->`, so regenerating one table never drops the other.
"""

from __future__ import annotations

import os
import re
from datetime import UTC, datetime
from pathlib import Path

from aispo import atomic
from aispo.runtime import git_commit, machine_info

STATUS = Path(__file__).resolve().parents[1] / "docs" / "status.md"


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


def record(benchmark: str, load_before: tuple[float, ...], **fields) -> dict:
    """A benchmark's result as each is kept: its fields, the load average before and now, the machine, the
    commit and the UTC date."""
    return {"benchmark": benchmark, **fields, "load_before": list(load_before), "load_after": list(os.getloadavg()),
            "machine": machine_info(), "commit": git_commit(), "date": datetime.now(UTC).isoformat(timespec="seconds")}


def publish(result: dict, json_path: Path, section: str | None = None, text: str = "", doc: Path = STATUS,
            header: str = "") -> None:
    """Write `result` to `json_path` and, when `section` is named, `text` into that section of `doc` (created
    with `header` first when it does not exist)."""
    atomic.write_json(json_path, result, indent=2)
    if section is not None:
        replace_section(doc, section, text, header=header)
    print(f"-> {json_path}")
