"""Where the bundled models are: `bundled("aispo-tiny-synth")` -> its folder.

Looked up in `$AISPO_CHECKPOINTS` (a folder of model folders) if set, then in the package's own
`aispo/checkpoints/` (installed with it as package data; the source checkout's `checkpoints/` links there).
"""

from __future__ import annotations

import os
from pathlib import Path

PACKAGE_CHECKPOINTS = Path(__file__).resolve().parent / "checkpoints"


def search_path() -> list[Path]:
    folders = [Path(p) for p in os.environ.get("AISPO_CHECKPOINTS", "").split(os.pathsep) if p]
    return folders + [PACKAGE_CHECKPOINTS]


def names() -> list[str]:
    """The names of the bundled models on the search path ("aispo-tiny-synth", ...)."""
    return sorted({model.name for folder in search_path() if folder.is_dir()
                   for model in folder.iterdir() if (model / "config.json").is_file()})


def bundled(name: str) -> Path:
    """The folder of bundled model `name` (the first one on the search path that holds a config.json)."""
    for folder in search_path():
        if (folder / name / "config.json").is_file():
            return folder / name
    searched = ", ".join(str(p) for p in search_path())
    raise FileNotFoundError(f"bundled model {name!r} not found (looked in {searched}); pass --checkpoint DIR or "
                            f"set AISPO_CHECKPOINTS")
