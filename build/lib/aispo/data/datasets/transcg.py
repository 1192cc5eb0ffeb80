"""TransCG (real, RealSense D435 and L515, 1280x720).

ROOT = the `data` folder (or the folder holding it): metadata.json ({"train": [scene ids], "test": [...]}),
camera_intrinsics/1-camIntrinsics-D435.npy and 2-camIntrinsics-L515.npy (3x3 at 1280x720; the names without
the "1-"/"2-" prefix are accepted too), scene{k}/metadata.json ({"D435_valid_perspective_list": [...],
"L515_valid_perspective_list": [...], "type": ...}), scene{k}/{pid}/rgb{c}.png, depth{c}.png (raw),
depth{c}-gt.png (GT), depth{c}-gt-mask.png (transparent objects, 0/1 or 0/255) for camera c = 1 (D435, uint16
at 1 mm) and c = 2 (L515, uint16 at 0.25 mm: divide by 4000).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..intrinsics import read_npy_intrinsics, scale_intrinsics
from ..io import FileFormatError, read_mask, read_rgb
from ..record import Frame
from .base import FrameDataset, FrameFiles, read_metres

# camera index in the file names -> (name, metres per depth unit, intrinsics file stem)
CAMERAS = {1: ("D435", 0.001, "camIntrinsics-D435"), 2: ("L515", 0.00025, "camIntrinsics-L515")}
NATIVE_SIZE = (720, 1280)
SPLITS = ("train", "test")


class TransCGDataset(FrameDataset):
    """data/metadata.json, data/camera_intrinsics/*.npy, data/scene{k}/{pid}/rgb{1,2}.png, depth{c}.png, ..."""

    format = "transcg"

    def __init__(self, root: str | Path, split: str | None = None, strict: bool = True,
                 camera: str = "both") -> None:
        names = {"both": (1, 2), "d435": (1,), "l515": (2,)}
        if camera.lower() not in names:
            raise ValueError(f"TransCG camera must be one of {sorted(names)}, got {camera!r}")
        if split is not None and split not in SPLITS:
            raise ValueError(f"TransCG split must be one of {SPLITS} or None, got {split!r}")
        self.cameras = names[camera.lower()]
        root = Path(root)
        super().__init__(root / "data" if (root / "data" / "metadata.json").is_file() else root, split, strict)

    def _index(self) -> list[FrameFiles]:
        meta = _read_json(self.root / "metadata.json")
        self.intrinsics = {c: self._intrinsics(c) for c in self.cameras}
        entries = []
        for split in (self.split,) if self.split else SPLITS:
            if split not in meta:
                raise FileFormatError(f"{self.root / 'metadata.json'}: no {split!r} scene list")
            for scene_id in meta[split]:
                entries += self._scene_entries(int(scene_id), split)
        return entries

    def _intrinsics(self, camera: int) -> np.ndarray:
        folder = self.root / "camera_intrinsics"
        stem = CAMERAS[camera][2]
        for name in (f"{camera}-{stem}.npy", f"{stem}.npy"):
            if (folder / name).is_file():
                return read_npy_intrinsics(folder / name)
        raise FileNotFoundError(f"TransCG intrinsics not found: {folder / f'{camera}-{stem}.npy'}")

    def _scene_entries(self, scene_id: int, split: str) -> list[FrameFiles]:
        scene = self.root / f"scene{scene_id}"
        try:
            meta = _read_json(scene / "metadata.json")
        except (FileNotFoundError, FileFormatError) as err:
            self.problems.append(err)
            return []
        entries = []
        for camera in self.cameras:
            name, scale, _ = CAMERAS[camera]
            for pid in meta.get(f"{name}_valid_perspective_list", []):
                folder = scene / str(pid)
                files = {"rgb": folder / f"rgb{camera}.png", "raw": folder / f"depth{camera}.png",
                         "gt": folder / f"depth{camera}-gt.png", "mask": folder / f"depth{camera}-gt-mask.png"}
                absent = [str(p) for p in files.values() if not p.is_file()]
                if absent:
                    self.problems.append(FileNotFoundError(f"TransCG frame scene{scene_id}/{pid} ({name}): "
                                                           f"missing {', '.join(absent)}"))
                    continue
                info = {"camera": name, "camera_index": camera, "scale": scale, "scene_type": meta.get("type"),
                        "split": split}
                entries.append(FrameFiles(f"scene{scene_id}/{pid}/{name}", files, info))
        return entries

    def _load(self, entry: FrameFiles) -> Frame:
        files, info = entry.files, entry.info
        rgb = read_rgb(files["rgb"])
        raw = read_metres(files["raw"], info["scale"])
        gt = read_metres(files["gt"], info["scale"])
        mask = read_mask(files["mask"])
        K = scale_intrinsics(self.intrinsics[info["camera_index"]], NATIVE_SIZE, rgb.shape[:2])
        extra = {"mask_material": "transparent", "camera": info["camera"], "scene_type": info["scene_type"],
                 "split": info["split"], "depth_scale_m": info["scale"]}
        return Frame(rgb=rgb, raw_depth=raw, gt_depth=gt, mask=mask, K=K, extra=extra)


def _read_json(path: Path) -> Any:
    if not path.is_file():
        raise FileNotFoundError(f"TransCG metadata not found: {path}")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise FileFormatError(f"{path}: not valid JSON: {err}") from None
