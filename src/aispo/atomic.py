"""Writing files and folders so that a reader sees the old version or the new one, never a half-written one.

    with atomic.writing(path) as tmp:      # any writer that takes a path (cv2.imwrite, safetensors, ...)
        cv2.imwrite(str(tmp), image)
    atomic.write_json(path, data)
    with atomic.output_set(folder) as tmp:  # a whole set of files, replaced in one step
        ...
    with atomic.file_group(folder, ".partial-0001", last="0001_frame.json") as stage:
        cv2.imwrite(str(stage("0001_color.png")), image)   # files added to a shared folder, `last` last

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
from collections.abc import Callable, Iterator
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


def staged_name(name: str) -> str:
    """`name` with `.part` before its extension ("0001_color.part.png"): no loader's suffix pattern matches it,
    although loaders walk every sub-folder, staging ones included."""
    stem, dot, suffix = name.rpartition(".")
    return f"{stem}.part.{suffix}" if dot else f"{name}.part"


@contextlib.contextmanager
def file_group(folder: str | Path, staging: str, last: str) -> Iterator[Callable[[str], Path]]:
    """Add several files (or folders) to the shared `folder` so that `last` appears only once all the others are
    in place: a reader takes `last` as the mark of a complete group.

    Yields `stage(name)`, the path to write entry `name` to: `folder/staging/<staged_name(name)>`. On success each
    staged entry replaces `folder/name`, `last` after the rest; the staging folder is always deleted. A staging
    folder a killed writer left behind is deleted when the next group of that name starts. A crash between the
    renames leaves some entries in place without `last`: the group counts as absent and is written again.
    """
    folder = Path(folder)
    staging_dir = folder / staging
    if staging_dir.exists():
        shutil.rmtree(staging_dir)
    staging_dir.mkdir(parents=True)
    names: list[str] = []

    def stage(name: str) -> Path:
        names.append(name)
        return staging_dir / staged_name(name)

    try:
        yield stage
        if last not in names:
            raise OSError(f"{folder}: the group's last file {last} was not written")
        for name in sorted(names, key=lambda n: n == last):
            final = folder / name
            if final.is_dir():
                shutil.rmtree(final)
            os.replace(staging_dir / staged_name(name), final)
    finally:
        shutil.rmtree(staging_dir, ignore_errors=True)
