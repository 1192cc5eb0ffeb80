"""ClearGrasp, real and synthetic.

Real (RealSense D415/D435, 1280x720): <split>/<camera>/NNNNNNNNN-transparent-rgb-img.jpg,
-transparent-depth-img.exr (raw, float metres), -opaque-depth-img.exr (GT with the objects replaced by painted
replicas; NaN = missing), -mask.png (transparent objects, 0/255), one camera_intrinsics.yaml per folder.
Synthetic (1920x1080): <object>/rgb-imgs/NNNNNNNNN-rgb.jpg, depth-imgs-rectified/NNNNNNNNN-depth-rectified.exr
(GT), segmentation-masks/NNNNNNNNN-segmentation-mask.png (transparent objects), json-files/NNNNNNNNN-masks.json
(camera.field_of_view.{x,y}_axis_rads; principal point centred). Synthetic frames have no sensor depth: the raw
depth is the GT with the object pixels deleted (set to 0), as the field does.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from ..intrinsics import intrinsics_from_fov, read_cleargrasp_yaml, scale_intrinsics
from ..io import FileFormatError, read_mask, read_rgb
from ..record import Frame
from .base import FrameDataset, FrameFiles, pair_files, read_metres

REAL_ROLES = {"rgb": "-transparent-rgb-img.jpg", "raw": "-transparent-depth-img.exr",
              "gt": "-opaque-depth-img.exr", "mask": "-mask.png"}
SYNTHETIC_FOLDERS = {"rgb": ("rgb-imgs", "-rgb.jpg"), "gt": ("depth-imgs-rectified", "-depth-rectified.exr"),
                     "mask": ("segmentation-masks", "-segmentation-mask.png"), "json": ("json-files", "-masks.json")}
INTRINSICS_FILE = "camera_intrinsics.yaml"
KINDS = ("real", "synthetic")


class ClearGraspDataset(FrameDataset):
    """<split>/<camera>/NNNNNNNNN-transparent-rgb-img.jpg ... + camera_intrinsics.yaml (real), or
    <object>/rgb-imgs/, depth-imgs-rectified/, segmentation-masks/, json-files/ (synthetic)"""

    format = "cleargrasp"

    def __init__(self, root: str | Path, split: str | None = None, strict: bool = True,
                 kind: str | None = None) -> None:
        if kind is not None and kind not in KINDS:
            raise ValueError(f"ClearGrasp kind must be one of {KINDS} or None (both), got {kind!r}")
        self.kinds = (kind,) if kind else KINDS
        super().__init__(root, split, strict)

    def _index(self) -> list[FrameFiles]:
        entries: list[FrameFiles] = []
        for dirpath, dirnames, filenames in os.walk(self.split_folder()):
            dirnames.sort()
            here = Path(dirpath)
            if "real" in self.kinds and any(n.endswith(REAL_ROLES["rgb"]) for n in filenames):
                entries += self._real_folder(here, filenames)
            if "synthetic" in self.kinds and SYNTHETIC_FOLDERS["rgb"][0] in dirnames:
                entries += self._synthetic_folder(here)
        return entries

    def _id(self, folder: Path) -> str:
        rel = folder.relative_to(self.root).as_posix()
        return "" if rel == "." else f"{rel}/"

    def _real_folder(self, folder: Path, names: list[str]) -> list[FrameFiles]:
        entries, problems = pair_files(folder, REAL_ROLES, tuple(REAL_ROLES), self._id(folder), names)
        self.problems += problems
        if entries and INTRINSICS_FILE not in names:
            self.problems.append(FileNotFoundError(f"ClearGrasp real folder {folder} has no {INTRINSICS_FILE}"))
            return []
        return [FrameFiles(e.id, {**e.files, "intrinsics": folder / INTRINSICS_FILE}, {"kind": "real"})
                for e in entries]

    def _synthetic_folder(self, folder: Path) -> list[FrameFiles]:
        per_role: dict[str, dict[str, Path]] = {}
        for role, (sub, suffix) in SYNTHETIC_FOLDERS.items():
            names = os.listdir(folder / sub) if (folder / sub).is_dir() else []
            for name in names:
                if name.endswith(suffix):
                    per_role.setdefault(name[: -len(suffix)], {})[role] = folder / sub / name
        entries = []
        for prefix, files in sorted(per_role.items()):
            absent = [folder / sub / f"{prefix}{suffix}" for role, (sub, suffix) in SYNTHETIC_FOLDERS.items()
                      if role not in files]
            if absent:
                self.problems.append(FileNotFoundError(
                    f"ClearGrasp synthetic frame {prefix} in {folder}: missing {', '.join(map(str, absent))}"))
                continue
            entries.append(FrameFiles(f"{self._id(folder)}{prefix}", files, {"kind": "synthetic"}))
        return entries

    def _load(self, entry: FrameFiles) -> Frame:
        return _load_real(entry) if entry.info["kind"] == "real" else _load_synthetic(entry)


def _load_real(entry: FrameFiles) -> Frame:
    files = entry.files
    rgb = read_rgb(files["rgb"])
    K, size = read_cleargrasp_yaml(files["intrinsics"])
    return Frame(rgb=rgb, raw_depth=read_metres(files["raw"]), gt_depth=read_metres(files["gt"]),
                 mask=read_mask(files["mask"]), K=scale_intrinsics(K, size, rgb.shape[:2]),
                 extra={"mask_material": "transparent", "kind": "real"})


def _load_synthetic(entry: FrameFiles) -> Frame:
    files = entry.files
    rgb = read_rgb(files["rgb"])
    gt = read_metres(files["gt"])
    mask = read_mask(files["mask"])
    camera = _camera(files["json"])
    K = intrinsics_from_fov(camera["x_axis_rads"], camera["y_axis_rads"], rgb.shape[:2])
    raw = np.where(mask, np.float32(0.0), gt).astype(np.float32) if mask.shape == gt.shape else gt
    extra = {"mask_material": "transparent", "kind": "synthetic", "raw_depth_from": "gt with mask deleted"}
    if camera.get("world_pose") is not None:
        extra["camera_pose"] = camera["world_pose"]
    return Frame(rgb=rgb, raw_depth=raw, gt_depth=gt, mask=mask, K=K, extra=extra)


def _camera(path: Path) -> dict:
    """Field of view (radians) and world pose of the camera from a ClearGrasp `-masks.json`."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        fov = data["camera"]["field_of_view"]
        out = {"x_axis_rads": float(fov["x_axis_rads"]), "y_axis_rads": float(fov["y_axis_rads"])}
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise FileFormatError(f"{path}: not valid JSON: {err}") from None
    except (KeyError, TypeError, ValueError):
        raise FileFormatError(f"{path}: no camera.field_of_view.x_axis_rads / y_axis_rads") from None
    pose = data["camera"].get("world_pose", {}).get("matrix_4x4")
    out["world_pose"] = np.asarray(pose, dtype=np.float64) if pose is not None else None
    return out
