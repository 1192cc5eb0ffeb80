"""ClearPose (real, RealSense L515, 640x480).

ROOT/set{n}/scene{k}/NNNNNN-color.png, NNNNNN-depth.png (raw, uint16), NNNNNN-depth_true.png (GT, uint16),
NNNNNN-label.png (object ids 1-63, 0 background), and one metadata.mat per scene holding, per frame id
("NNNNNN"), cls_indexes, camera_intrinsics (3x3), factor_depth (units per metre, 1000) and poses (3x4xN).
The test splits of ClearPose are sets/scenes, so `split` selects them: None (all), "set4", "set4/scene1", or
several joined by commas. The labelled objects are ClearPose's transparent objects: they form the mask.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..intrinsics import check_intrinsics
from ..io import FileFormatError, read_image, read_rgb
from ..record import Frame
from .base import FrameDataset, FrameFiles, list_dirs, pair_files, read_metres

ROLES = {"rgb": "-color.png", "raw": "-depth.png", "gt": "-depth_true.png", "label": "-label.png"}
METADATA_FILE = "metadata.mat"


class ClearPoseDataset(FrameDataset):
    """ROOT/set{n}/scene{k}/NNNNNN-color.png, -depth.png, -depth_true.png, -label.png, metadata.mat"""

    format = "clearpose"

    def __init__(self, root: str | Path, split: str | None = None, strict: bool = True) -> None:
        self._metadata: dict[Path, dict[str, Any]] = {}
        super().__init__(root, split, strict)

    def _scenes(self) -> list[Path]:
        if self.split is None:
            return [scene for s in list_dirs(self.root) if s.name.startswith("set")
                    for scene in list_dirs(s) if scene.name.startswith("scene")]
        scenes = []
        for part in (p.strip() for p in self.split.split(",") if p.strip()):
            folder = self.root / part
            if not folder.is_dir():
                raise FileNotFoundError(f"ClearPose split {part!r}: folder not found: {folder}")
            scenes += [folder] if folder.name.startswith("scene") else \
                [s for s in list_dirs(folder) if s.name.startswith("scene")]
        return scenes

    def _index(self) -> list[FrameFiles]:
        entries = []
        for scene in self._scenes():
            found, problems = pair_files(scene, ROLES, tuple(ROLES), f"{scene.relative_to(self.root).as_posix()}/")
            self.problems += problems
            if found and not (scene / METADATA_FILE).is_file():
                self.problems.append(FileNotFoundError(f"ClearPose scene {scene} has no {METADATA_FILE}"))
                continue
            entries += [FrameFiles(e.id, {**e.files, "meta": scene / METADATA_FILE}) for e in found]
        return entries

    def _scene_metadata(self, path: Path) -> dict[str, Any]:
        """metadata.mat of one scene, kept for the scene's next frames (a worker reads scenes in runs)."""
        if path not in self._metadata:
            self._metadata = {path: read_metadata(path)}
        return self._metadata[path]

    def _load(self, entry: FrameFiles) -> Frame:
        files = entry.files
        frame_id = files["rgb"].name[: -len(ROLES["rgb"])]
        meta = self._scene_metadata(files["meta"])
        record = meta.get(frame_id, meta.get(str(int(frame_id)) if frame_id.isdigit() else frame_id))
        if record is None:
            raise FileFormatError(f"{files['meta']}: no entry for frame {frame_id!r}")
        K, factor, poses = _frame_fields(record, files["meta"], frame_id)
        rgb = read_rgb(files["rgb"])
        label = read_image(files["label"])
        label = (label[..., 0] if label.ndim == 3 else label).astype(np.int32)
        extra = {"mask_material": "transparent", "object_poses": poses, "factor_depth": factor}
        return Frame(rgb=rgb, raw_depth=read_metres(files["raw"], 1.0 / factor),
                     gt_depth=read_metres(files["gt"], 1.0 / factor), mask=label > 0, K=K, instances=label,
                     category={i: f"clearpose_{i}" for i in poses}, extra=extra)


def read_metadata(path: Path) -> dict[str, Any]:
    """A ClearPose metadata.mat as {frame id: {field: value}} (a MATLAB file, not a pickle)."""
    try:
        from scipy.io import loadmat
    except ImportError:
        raise ImportError("reading ClearPose metadata.mat needs scipy: pip install 'scipy>=1.11,<2'") from None
    if not path.is_file():
        raise FileNotFoundError(f"ClearPose metadata not found: {path}")
    try:
        data = loadmat(str(path), simplify_cells=True)
    except Exception as err:  # noqa: BLE001 - scipy raises MatReadError, IndexError, ValueError ... on a damaged file
        raise FileFormatError(f"{path}: cannot read MATLAB file: {type(err).__name__}: {err}") from None
    return {key: value for key, value in data.items() if not key.startswith("__")}


def _frame_fields(record: Any, path: Path, frame_id: str) -> tuple[np.ndarray, float, dict[int, np.ndarray]]:
    """K (3, 3), depth units per metre and {object id: (4, 4) object-to-camera} from one frame's record."""
    if not isinstance(record, dict) or "camera_intrinsics" not in record:
        raise FileFormatError(f"{path}: frame {frame_id} lacks camera_intrinsics")
    K = np.asarray(record["camera_intrinsics"], dtype=np.float64)
    if K.shape != (3, 3):
        raise FileFormatError(f"{path}: frame {frame_id} camera_intrinsics has shape {K.shape}, expected 3x3")
    check_intrinsics(K, None, path)
    factor = float(np.asarray(record.get("factor_depth", 1000)).reshape(-1)[0])
    if factor <= 0:
        raise FileFormatError(f"{path}: frame {frame_id} factor_depth must be > 0, got {factor}")
    ids = np.atleast_1d(np.asarray(record.get("cls_indexes", []))).astype(int).tolist()
    poses: dict[int, np.ndarray] = {}
    raw = record.get("poses")
    if raw is not None and ids:
        raw = np.asarray(raw, dtype=np.float64)
        raw = raw[..., None] if raw.ndim == 2 else raw  # one object: MATLAB drops the last axis
        if raw.shape[:2] != (3, 4) or raw.shape[2] != len(ids):
            raise FileFormatError(f"{path}: frame {frame_id} poses have shape {raw.shape}, expected (3, 4, {len(ids)})")
        for n, obj in enumerate(ids):
            poses[obj] = np.vstack([raw[:, :, n], [0.0, 0.0, 0.0, 1.0]])
    else:
        poses = dict.fromkeys(ids)
    return K, factor, poses
