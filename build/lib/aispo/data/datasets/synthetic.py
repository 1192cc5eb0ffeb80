"""Frames written by our own data engine (`aispo synth`): the DREDS layout plus one JSON per frame.

ROOT/<split>/<5-digit scene>/NNNN_color.png, NNNN_simDepthImage.exr (raw, float32 metres, 0 = missing),
NNNN_depth_120.exr (GT), NNNN_mask.exr (R = instance id / 255, background 1.0), NNNN_meta.txt (short DREDS
form), NNNN_frame.json, optional NNNN_ir_l.png / NNNN_ir_r.png. The JSON holds what DREDS cannot:
{"format": "aispo-synth", "version": 1, "K": 3x3, "resolution": [H, W], "camera_pose": 4x4 camera-to-world
(OpenCV axes), "baseline_m", "seed", "split", "instances": [{"id", "material", "category", "family", "mesh"
(relative to the scene folder), "pose": 4x4 object-to-world, "params"}]}. K, materials and categories come
from the JSON; poses, meshes and parameters go to `Frame.extra`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ..io import FileFormatError, read_image
from ..record import Frame
from .base import FrameFiles
from .dreds import DredsDataset, non_lambertian_mask

FORMAT_NAME, FORMAT_VERSION = "aispo-synth", 1
JSON_MATERIALS = ("diffuse", "transparent", "specular")


class SyntheticDataset(DredsDataset):
    """ROOT/<split>/<scene>/NNNN_color.png, _simDepthImage.exr, _depth_120.exr, _mask.exr, _meta.txt, _frame.json"""

    format = "synthetic"
    roles: ClassVar[dict[str, str]] = {**DredsDataset.roles, "json": "_frame.json", "ir_l": "_ir_l.png",
                                       "ir_r": "_ir_r.png"}
    required = ("rgb", "raw", "gt", "mask", "meta", "json")

    def __init__(self, root: str | Path, split: str | None = None, strict: bool = True,
                 load_ir: bool = False) -> None:
        self.load_ir = load_ir
        super().__init__(root, split, strict)

    def _load(self, entry: FrameFiles) -> Frame:
        frame = super()._load(entry)
        path = entry.files["json"]
        meta = read_frame_json(path)
        size = frame.rgb.shape[:2]
        if tuple(meta["resolution"]) != size:
            raise FileFormatError(f"{path}: resolution {meta['resolution']} but {entry.files['rgb']} is "
                                  f"{size[0]}x{size[1]} (H x W)")
        if self.split is not None and meta["split"] != self.split:
            raise FileFormatError(f"{path}: frame says split {meta['split']!r} but lies in split folder {self.split!r}")
        by_id = {int(inst["id"]): inst for inst in meta["instances"]}
        for inst_id, name in frame.material.items():
            if inst_id in by_id and _dreds_name(name) != by_id[inst_id]["material"]:
                raise FileFormatError(f"{path}: instance {inst_id} is {by_id[inst_id]['material']!r} but "
                                      f"{entry.files['meta']} says {name!r}")
        frame.K = meta["K"]
        frame.material = {i: inst["material"] for i, inst in by_id.items()}
        frame.category = {i: str(inst.get("category", "")) for i, inst in by_id.items()}
        frame.mask = non_lambertian_mask(frame.instances, frame.material)
        scene = path.parent
        frame.extra.update({
            "camera_pose": meta["camera_pose"], "baseline_m": float(meta.get("baseline_m", 0.0)),
            "seed": meta.get("seed"), "split": meta["split"],
            "object_poses": {i: _matrix(inst, "pose", (4, 4), path) for i, inst in by_id.items()},
            "meshes": {i: str(scene / inst["mesh"]) for i, inst in by_id.items() if inst.get("mesh")},
            "family": {i: inst.get("family") for i, inst in by_id.items()},
            "params": {i: inst.get("params", {}) for i, inst in by_id.items()},
        })
        for role, key in (("ir_l", "ir_left"), ("ir_r", "ir_right")):
            if role in entry.files:
                frame.extra[f"{key}_path"] = str(entry.files[role])
                if self.load_ir:
                    ir = read_image(entry.files[role])
                    frame.extra[key] = ir[..., 0] if ir.ndim == 3 else ir
        return frame


def read_frame_json(path: Path) -> dict[str, Any]:
    """Parse and check one `NNNN_frame.json`; K and camera_pose come back as float64 arrays."""
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FileNotFoundError(f"frame metadata not found: {path}") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise FileFormatError(f"{path}: not valid JSON: {err}") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT_NAME:
        found = meta.get("format") if isinstance(meta, dict) else type(meta).__name__
        raise FileFormatError(f"{path}: expected \"format\": \"{FORMAT_NAME}\", got {found!r}")
    if meta.get("version") != FORMAT_VERSION:
        raise FileFormatError(f"{path}: version {meta.get('version')!r} not supported (this reader knows "
                              f"{FORMAT_VERSION})")
    for key in ("K", "resolution", "camera_pose", "split", "instances"):
        if key not in meta:
            raise FileFormatError(f"{path}: missing key {key!r}")
    meta["K"] = _matrix(meta, "K", (3, 3), path)
    meta["camera_pose"] = _matrix(meta, "camera_pose", (4, 4), path)
    for inst in meta["instances"]:
        if not isinstance(inst, dict) or "id" not in inst or inst.get("material") not in JSON_MATERIALS:
            raise FileFormatError(f"{path}: each instance needs an \"id\" and a \"material\" in {JSON_MATERIALS}, "
                                  f"got {inst!r:.120}")
    return meta


def _matrix(data: dict, key: str, shape: tuple[int, int], path: Path) -> np.ndarray:
    try:
        value = np.asarray(data[key], dtype=np.float64)
    except (KeyError, TypeError, ValueError):
        raise FileFormatError(f"{path}: {key!r} must be a {shape[0]}x{shape[1]} list of numbers") from None
    if value.shape != shape or not np.all(np.isfinite(value)):
        raise FileFormatError(f"{path}: {key!r} must be a finite {shape[0]}x{shape[1]} matrix, got shape {value.shape}")
    return value


def _dreds_name(name: str) -> str:
    """DREDS code 0 ("raw", kept texture) is a diffuse surface for our engine."""
    return "diffuse" if name == "raw" else name

