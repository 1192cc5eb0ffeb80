"""Writing files and folders so that a reader sees the old version or the new one, never a half-written one.

    with atomic.writing(path) as tmp:      # any writer that takes a path (cv2.imwrite, safetensors, ...)
        cv2.imwrite(str(tmp), image)
    atomic.write_json(path, data)
    with atomic.output_set(folder) as tmp:  # a whole set of files, replaced in one step
        ...

The temporary name sits in the target's own folder (a rename across file systems is not atomic), starts with
a dot and ends in `.tmp`, so no loader's pattern matches it, and is removed when the writer fails.
"""

from __future__ import annotations

import contextlib
import glob
import json
import os
import shutil
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

TMP_SUFFIX = ".tmp"


def temporary_sibling(path: Path) -> Path:
    """A unique temporary name next to `path` that keeps its extension (writers such as cv2 pick the format
    from it): `.name.<id>.tmp.ext`."""
    path = Path(path)
    return path.with_name(f".{path.stem}.{uuid.uuid4().hex[:8]}{TMP_SUFFIX}{path.suffix}")


@contextlib.contextmanager
def writing(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces `path` in one rename, on failure it is
    deleted and `path` is left as it was."""
    path = Path(path)
    tmp = temporary_sibling(path)
    try:
        yield tmp
        if not tmp.exists():
            raise OSError(f"nothing was written to {path}")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_bytes(path: str | Path, data: bytes) -> None:
    with writing(path) as tmp:
        tmp.write_bytes(data)


def write_text(path: str | Path, text: str) -> None:
    write_bytes(path, text.encode("utf-8"))


def write_json(path: str | Path, data: Any, indent: int | None = 1) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    write_text(path, json.dumps(data, indent=indent) + "\n")


@contextlib.contextmanager
def output_set(folder: str | Path) -> Iterator[Path]:
    """Yield an empty temporary folder beside `folder`; on success it takes `folder`'s place (a previous
    `folder` is moved aside first and deleted after), on failure it is deleted and `folder` is untouched.

    Between the two renames `folder` briefly does not exist; a reader then finds nothing, never a mix.
    """
    folder = Path(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    # What a writer killed with SIGKILL left beside `folder` (one writer per folder at a time).
    for stale in folder.parent.glob(f".{glob.escape(folder.name)}.*{TMP_SUFFIX}"):
        shutil.rmtree(stale, ignore_errors=True)
    tmp = folder.with_name(f".{folder.name}.{uuid.uuid4().hex[:8]}{TMP_SUFFIX}")
    tmp.mkdir()
    old = None
    try:
        yield tmp
        if folder.exists():
            old = folder.with_name(f".{folder.name}.{uuid.uuid4().hex[:8]}.old{TMP_SUFFIX}")
            os.replace(folder, old)
        os.replace(tmp, folder)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
