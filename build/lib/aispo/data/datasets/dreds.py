"""DREDS (simulated, CatKnown / CatNovel) and STD (real D415), which share one per-frame layout.

DREDS: ROOT/<split>/<5-digit scene>/NNNN_color.png (8-bit RGB), NNNN_simDepthImage.exr (raw, float metres),
NNNN_depth_120.exr (GT, float metres), NNNN_mask.exr (R channel = instance id / 255, background 1.0 = 255),
NNNN_meta.txt (one line per instance: "inst_id class_label material" or the long form
"inst_id class_label synset instance scale material q0 q1 q2 q3 tx ty tz"; material 0 raw, 1 diffuse,
2 transparent, 3 specular). Intrinsics fx = fy = 446.31 at 640x360, principal point centred.
STD: ROOT/<scene>/NNNN_color.png, NNNN_depth_415.exr (raw), NNNN_gt_depth.exr or NNNN_depth_0.exr (GT),
NNNN_mask.png (instance ids, same background rule), optional NNNN_meta.txt; fx 918.295, fy 917.544 at 1280x720.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from ..intrinsics import centred_intrinsics, scale_intrinsics
from ..io import FileFormatError, read_image, read_rgb, write_image
from ..record import MATERIALS, Frame
from .base import FrameDataset, FrameFiles, pair_files, read_metres

DREDS_CLASSES = {0: "other", 1: "bottle", 2: "bowl", 3: "camera", 4: "can", 5: "car", 6: "mug", 7: "aeroplane"}
NON_LAMBERTIAN = ("transparent", "specular")
MASK_BACKGROUND = 255  # DREDS writes the background as 1.0 in a channel that holds id / 255

DREDS_K = centred_intrinsics(446.31, 446.31, (360, 640))
STD_K = centred_intrinsics(918.295, 917.544, (720, 1280))


@dataclass(frozen=True)
class MetaRow:
    """One line of a DREDS `_meta.txt`: the instance id as written in the mask, its class code and material
    code, and what the long form adds (synset, instance name, scale, quaternion, translation)."""

    inst_id: int
    class_label: int
    material: int
    details: dict = field(default_factory=dict)


def read_meta(path: Path) -> list[MetaRow]:
    """Parse a DREDS `_meta.txt` (short 3-field or long 13-field lines); errors name the file and line."""
    if not path.is_file():
        raise FileNotFoundError(f"metadata file not found: {path}")
    rows = []
    for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), start=1):
        fields = line.split()
        if not fields:
            continue
        try:
            if len(fields) == 3:
                rows.append(MetaRow(int(fields[0]), int(fields[1]), int(fields[2])))
            elif len(fields) == 13:
                details = {"synset": fields[2], "instance": fields[3], "scale": float(fields[4]),
                           "quaternion": [float(v) for v in fields[6:10]],
                           "translation": [float(v) for v in fields[10:13]]}
                rows.append(MetaRow(int(fields[0]), int(fields[1]), int(fields[5]), details))
            else:
                raise ValueError(f"expected 3 or 13 fields, got {len(fields)}")
        except ValueError as err:
            raise FileFormatError(f"{path}:{number}: cannot parse {line.strip()!r}: {err}") from None
        if rows[-1].material not in MATERIALS:
            raise FileFormatError(f"{path}:{number}: material code {rows[-1].material} is not one of {MATERIALS}")
    return rows


def read_instance_ids(path: Path) -> np.ndarray:
    """(H, W) int32 instance ids as written: an EXR's R channel holds id / 255, a PNG holds the id itself;
    the background is 255 (1.0 in an EXR)."""
    image = read_image(path)
    if image.ndim == 3:
        image = image[..., 0]  # R
    if np.issubdtype(image.dtype, np.floating):
        image = np.nan_to_num(image, nan=1.0)
        if image.max(initial=0) > 1.0 + 1e-3 or image.min(initial=0) < -1e-3:
            raise FileFormatError(f"{path}: mask values in [{image.min():.4g}, {image.max():.4g}]; expected "
                                  f"R = instance_id / 255 in [0, 1] with background 1.0")
        return np.rint(image * 255.0).astype(np.int32)
    return image.astype(np.int32)


def write_instance_mask(path: Path, instances: np.ndarray) -> None:
    """The writer for `read_instance_ids`: 3 equal float32 EXR channels, id / 255 on objects, 1.0 on the
    background. instances: (H, W) int, 0 = background, ids 1..254."""
    import cv2  # aispo.data.io has set OPENCV_IO_ENABLE_OPENEXR

    if instances.ndim != 2:
        raise ValueError(f"{path}: instances must be (H, W), got {instances.shape}")
    if instances.max(initial=0) >= MASK_BACKGROUND:
        raise ValueError(f"{path}: instance ids must be < {MASK_BACKGROUND} (it is the background code)")
    value = np.where(instances > 0, instances / 255.0, 1.0).astype(np.float32)
    write_image(path, np.repeat(value[..., None], 3, axis=2), [cv2.IMWRITE_EXR_TYPE, cv2.IMWRITE_EXR_TYPE_FLOAT])


def instances_from_ids(ids: np.ndarray, rows: list[MetaRow]) -> tuple[np.ndarray, dict[int, str], dict[int, str], int]:
    """Turn file ids into the Frame's ids (0 = background) with material and category per instance.

    255 is always background; 0 is background unless the metadata lists an instance 0, in which case every
    id is shifted by one (returned as the offset) so that 0 can keep meaning background.
    """
    offset = 1 if any(r.inst_id == 0 for r in rows) else 0
    background = ids == MASK_BACKGROUND
    if offset == 0:
        background |= ids == 0
    instances = np.where(background, 0, ids + offset).astype(np.int32)
    material = {r.inst_id + offset: MATERIALS[r.material] for r in rows}
    category = {r.inst_id + offset: DREDS_CLASSES.get(r.class_label, f"class_{r.class_label}") for r in rows}
    return instances, material, category, offset


def non_lambertian_mask(instances: np.ndarray, material: dict[int, str]) -> np.ndarray:
    """(H, W) bool: pixels of instances whose material is transparent or specular."""
    ids = [i for i, m in material.items() if m in NON_LAMBERTIAN]
    return np.isin(instances, ids)


def walk_frames(folder: Path, roles: dict[str, str], required: tuple[str, ...],
                root: Path) -> tuple[list[FrameFiles], list[Exception]]:
    """Pair the files of every folder below `folder` that holds at least one file of a role; ids are the
    folder relative to `root` plus the frame prefix."""
    entries: list[FrameFiles] = []
    problems: list[Exception] = []
    for dirpath, dirnames, filenames in os.walk(folder):
        dirnames.sort()
        if not any(name.endswith(suffix) for name in filenames for suffix in roles.values()):
            continue
        here = Path(dirpath)
        rel = here.relative_to(root).as_posix()
        found, bad = pair_files(here, roles, required, id_prefix="" if rel == "." else f"{rel}/", names=filenames)
        entries += found
        problems += bad
    return entries, problems


class DredsDataset(FrameDataset):
    """ROOT/<split>/<scene>/NNNN_color.png, _simDepthImage.exr, _depth_120.exr, _mask.exr, _meta.txt"""

    format = "dreds"
    roles: ClassVar[dict[str, str]] = {"rgb": "_color.png", "raw": "_simDepthImage.exr", "gt": "_depth_120.exr",
                                       "mask": "_mask.exr", "meta": "_meta.txt"}
    required: ClassVar[tuple[str, ...]] = ("rgb", "raw", "gt", "mask", "meta")
    base_K, base_size = DREDS_K, (360, 640)

    def _index(self) -> list[FrameFiles]:
        entries, problems = walk_frames(self.split_folder(), self.roles, self.required, self.root)
        self.problems += problems
        return entries

    def _load(self, entry: FrameFiles) -> Frame:
        files = entry.files
        rgb = read_rgb(files["rgb"])
        raw = read_metres(files["raw"])
        gt = read_metres(files["gt"])
        rows = read_meta(files["meta"]) if "meta" in files else []
        instances, material, category, offset = instances_from_ids(read_instance_ids(files["mask"]), rows)
        mask = non_lambertian_mask(instances, material) if rows else instances > 0
        extra = {"instance_id_offset": offset, "meta": {r.inst_id + offset: r.details for r in rows if r.details}}
        if not rows:
            extra["mask_material"] = "non-lambertian"  # no materials known: every object counts
        K = scale_intrinsics(self.base_K, self.base_size, rgb.shape[:2])
        return Frame(rgb=rgb, raw_depth=raw, gt_depth=gt, mask=mask, K=K, instances=instances,
                     material=material, category=category, extra=extra)


class StdDataset(DredsDataset):
    """ROOT/<scene>/NNNN_color.png, _depth_415.exr, _gt_depth.exr (or _depth_0.exr), _mask.png [, _meta.txt]"""

    format = "std"
    roles: ClassVar[dict[str, str]] = {"rgb": "_color.png", "raw": "_depth_415.exr", "gt": "_gt_depth.exr",
                                       "gt0": "_depth_0.exr", "mask": "_mask.png", "meta": "_meta.txt"}
    required = ("rgb", "raw", "mask")
    base_K, base_size = STD_K, (720, 1280)

    def _index(self) -> list[FrameFiles]:
        entries = []
        for entry in super()._index():
            files = dict(entry.files)
            if "gt" not in files and "gt0" not in files:
                prefix = files["rgb"].name[: -len(self.roles["rgb"])]
                self.problems.append(FileNotFoundError(
                    f"frame {prefix} in {files['rgb'].parent}: missing its ground truth "
                    f"{prefix}{self.roles['gt']} (or {prefix}{self.roles['gt0']})"))
                continue
            gt0 = files.pop("gt0", None)
            files.setdefault("gt", gt0)
            entries.append(FrameFiles(entry.id, files))
        return entries
