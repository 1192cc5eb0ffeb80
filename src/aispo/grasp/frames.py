"""The frames the grasp benchmark reads and the scene geometry it rebuilds from them.

Frames come from the data engine's `synthetic` layout through `aispo.data.open_dataset(root, "synthetic")`,
which puts camera_pose (4, 4, camera-to-world, OpenCV axes, world z up, table top z = 0), object_poses
{id: (4, 4) object-to-world}, meshes {id: absolute OBJ path, object frame, metres} and params {id: dict} in
`Frame.extra`. `scene_objects` turns those into `SceneObject`s, or says precisely what is missing.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from aispo.data import Frame, open_dataset


class GeometryMissingError(ValueError):
    """A frame lacks the saved meshes/poses needed to rebuild its scene in the simulator."""


@dataclass(frozen=True)
class SceneObject:
    """One object as the renderer placed it.

    mesh: absolute path of the mesh in its object frame, metres
    pose: (4, 4) float64 object-to-world
    """

    id: int
    material: str
    category: str
    mesh: Path
    pose: np.ndarray
    params: dict[str, Any] = field(default_factory=dict)


def parse_data_spec(spec: str) -> Path:
    """`synthetic:DIR` -> DIR; other formats are refused (only ours saves scene geometry)."""
    fmt, sep, path = spec.partition(":")
    if not sep or not path:
        raise ValueError(f"--data must look like synthetic:DIR, got {spec!r}")
    if fmt != "synthetic":
        raise ValueError(f"--data {spec!r}: the grasp benchmark needs scene geometry, which only the "
                         f"'synthetic' format saves (got format {fmt!r})")
    root = Path(path)
    if not root.is_dir():
        raise FileNotFoundError(f"--data {spec!r}: {root} is not a directory")
    return root


def open_frames(root: Path):
    """The engine frames under `root` (`aispo.data.open_dataset(root, "synthetic")`): `.entries[i].id` is the
    frame id such as 'test/00012/0003', `[i]` the `Frame`, in the loader's sorted order."""
    return open_dataset(root, "synthetic")


def frame_count(dataset, limit: int | None = None) -> int:
    """How many frames of `dataset` (`open_frames`) a run plans: all of them, or the first `limit`."""
    return len(dataset) if limit is None else min(limit, len(dataset))


def iter_frames(root: Path, limit: int | None = None) -> tuple[int, Iterator[tuple[str, Frame]]]:
    """(count, iterator of (frame id, Frame)) for the first `limit` frames, in the loader's sorted order."""
    dataset = open_frames(root)
    count = frame_count(dataset, limit)
    return count, ((dataset.entries[i].id, dataset[i]) for i in range(count))


def mesh_paths(root: Path, limit: int | None = None) -> list[Path]:
    """The distinct existing mesh files the first `limit` frames name (read from their JSON only)."""
    from aispo.data.datasets.synthetic import read_frame_json

    dataset = open_frames(root)
    found = set()
    for entry in dataset.entries[:limit]:
        path = entry.files["json"]
        for inst in read_frame_json(path)["instances"]:
            if inst.get("mesh") and (path.parent / inst["mesh"]).is_file():
                found.add((path.parent / inst["mesh"]).resolve())
    return sorted(found)


def scene_objects(frame: Frame) -> list[SceneObject]:
    """The objects to rebuild, with their meshes; GeometryMissingError names the frame and what is absent."""
    where = frame.source.get("files", {}).get("json", frame.source.get("path", "<frame>"))
    extra = frame.extra
    if "camera_pose" not in extra:
        raise GeometryMissingError(f"{where}: no camera_pose; the grasp benchmark needs the camera-to-world pose")
    poses, meshes = extra.get("object_poses", {}), extra.get("meshes", {})
    if not frame.material:
        raise GeometryMissingError(f"{where}: no instances; nothing to rebuild or grasp")
    objects = []
    for ident, material in sorted(frame.material.items()):
        if ident not in meshes:
            raise GeometryMissingError(f"{where}: instance {ident} has no 'mesh' (an OBJ in the object frame, "
                                       f"metres, relative to the scene folder); cannot rebuild the scene")
        mesh = Path(meshes[ident])
        if not mesh.is_file():
            raise GeometryMissingError(f"{where}: instance {ident}: mesh file {mesh} does not exist")
        if ident not in poses:
            raise GeometryMissingError(f"{where}: instance {ident} has no 'pose' (4x4 object-to-world)")
        objects.append(SceneObject(ident, material, frame.category.get(ident, "object"), mesh,
                                   np.asarray(poses[ident], dtype=np.float64),
                                   dict(extra.get("params", {}).get(ident) or {})))
    return objects
