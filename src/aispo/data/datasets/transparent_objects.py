"""wg-perception/transparent_objects samples: Kinect v1 frames of drinking glasses, without ground truth or mask.

Per folder: image.png (RGB), depth.xml.gz (an OpenCV FileStorage node `depth_image`, float32 metres,
NaN = missing), camera.yml (node camera/K). Every folder under the root holding the three is one frame.
"""

from __future__ import annotations

import gzip
import os
from pathlib import Path

import cv2
import numpy as np

from ..io import FileFormatError, read_rgb
from ..record import Frame
from .base import FrameDataset, FrameFiles

FILES = {"rgb": "image.png", "raw": "depth.xml.gz", "camera": "camera.yml"}


def _node(path: Path, text: str, *keys: str) -> np.ndarray:
    storage = cv2.FileStorage(text, cv2.FILE_STORAGE_READ | cv2.FILE_STORAGE_MEMORY)
    node = storage.root()
    for key in keys:
        node = node.getNode(key)
    value = node.mat()
    if value is None:
        raise FileFormatError(f"{path}: no OpenCV matrix at {'/'.join(keys)}")
    return value


class TransparentObjectsDataset(FrameDataset):
    """<folder>/image.png, depth.xml.gz, camera.yml (wg-perception/transparent_objects sample layout)"""

    format = "transparent_objects"

    def _index(self) -> list[FrameFiles]:
        entries = []
        for dirpath, dirnames, filenames in os.walk(self.split_folder()):
            dirnames.sort()
            if all(name in filenames for name in FILES.values()):
                folder = Path(dirpath)
                rel = folder.relative_to(self.root).as_posix()
                entries.append(FrameFiles(id=rel if rel != "." else folder.name,
                                          files={role: folder / name for role, name in FILES.items()}))
        return entries

    def _load(self, entry: FrameFiles) -> Frame:
        depth_path, camera_path = entry.files["raw"], entry.files["camera"]
        try:
            with gzip.open(depth_path, "rt") as f:
                text = f.read()
        except (OSError, EOFError) as err:
            raise FileFormatError(f"{depth_path}: not a readable gzip file: {err}") from None
        depth = np.nan_to_num(_node(depth_path, text, "depth_image").astype(np.float32), nan=0.0)
        K = _node(camera_path, camera_path.read_text(), "camera", "K").astype(np.float64)
        return Frame(rgb=read_rgb(entry.files["rgb"]), raw_depth=depth, gt_depth=None,
                     mask=np.zeros(depth.shape, bool), K=K)
