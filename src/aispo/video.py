"""A colour video and a depth video as one RGB-D stream (`aispo complete --rgb color.mp4 --depth depth.mkv`).

    with VideoPairSource("color.mp4", "depth.mkv", K=K) as source:
        for frame in source:          # CapturedFrame: rgb (H, W, 3) uint8, depth (H, W) float32 metres, K
            ...

Depth must survive the video codec exactly: a lossless 16-bit single-channel video (FFV1 `gray16le` in
Matroska), in millimetres unless `depth_scale` says otherwise. `write_depth_video` writes one from (H, W)
uint16 frames; from a folder of 16-bit PNGs, ffmpeg does the same:
`ffmpeg -i depth_%06d.png -c:v ffv1 -pix_fmt gray16le depth.mkv`. The colour video may use any codec OpenCV
reads. The n-th colour frame pairs with the n-th depth frame; the two videos must have the same size and
frame count (checked before the first frame, from the containers' frame counts, and again at the end).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from . import atomic
from .inputs import InputError, check_depth
from .streams import CapturedFrame

VIDEO_SUFFIXES = (".mp4", ".mkv", ".avi", ".mov", ".webm")
DEPTH_FOURCC = "FFV1"


def is_video(path: str | Path | None) -> bool:
    return path is not None and Path(path).suffix.lower() in VIDEO_SUFFIXES


def _open(path: Path, what: str, raw: bool) -> cv2.VideoCapture:
    if not path.is_file():
        raise InputError(f"{path}: no such {what} video")
    # CONVERT_RGB off returns the decoded frame in its own pixel format: 16-bit grey stays uint16.
    params = [cv2.CAP_PROP_CONVERT_RGB, 0] if raw else []
    capture = cv2.VideoCapture(str(path), cv2.CAP_FFMPEG, params)
    if not capture.isOpened():
        raise InputError(f"{path}: OpenCV cannot open this {what} video")
    return capture


def _frame_count(capture: cv2.VideoCapture) -> int | None:
    count = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
    return count if count > 0 else None


class VideoPairSource:
    """Iterates (colour, depth) frame pairs of two videos as `aispo.streams.CapturedFrame`s (K may be None:
    no point cloud). Use as a context manager; `max_frames` stops early. Each depth frame gets the checks of a
    depth file (`aispo.inputs.check_depth`: finite, a plausible median unless `unit_stated`)."""

    def __init__(self, rgb: str | Path, depth: str | Path, K: np.ndarray | None = None,
                 depth_scale: float = 0.001, max_frames: int | None = None, fps: float | None = None,
                 unit_stated: bool = False):
        self.rgb_path, self.depth_path = Path(rgb), Path(depth)
        if not (np.isfinite(depth_scale) and depth_scale > 0):
            raise InputError(f"depth scale {depth_scale}: expected a positive number of metres per unit")
        self.K, self.depth_scale, self.max_frames, self.fps = K, float(depth_scale), max_frames, fps
        self.unit_stated = unit_stated  # the user named the unit: skip the plausibility check of the values
        self.size: tuple[int, int] | None = None  # (H, W) of the colour video, once open
        self._rgb: cv2.VideoCapture | None = None
        self._depth: cv2.VideoCapture | None = None

    def __enter__(self) -> VideoPairSource:
        self._rgb = _open(self.rgb_path, "colour", raw=False)
        self._depth = _open(self.depth_path, "depth", raw=True)
        counts = (_frame_count(self._rgb), _frame_count(self._depth))
        if None not in counts and counts[0] != counts[1]:
            self.__exit__()
            raise InputError(f"{self.rgb_path} has {counts[0]} frames but {self.depth_path} has {counts[1]}; "
                             f"expected one depth frame per colour frame")
        self.fps = self.fps or (self._rgb.get(cv2.CAP_PROP_FPS) or None)
        self.size = (int(self._rgb.get(cv2.CAP_PROP_FRAME_HEIGHT)), int(self._rgb.get(cv2.CAP_PROP_FRAME_WIDTH)))
        return self

    def __exit__(self, *exc) -> None:
        for capture in (self._rgb, self._depth):
            if capture is not None:
                capture.release()
        self._rgb = self._depth = None

    def __iter__(self) -> Iterator[CapturedFrame]:
        if self._rgb is None or self._depth is None:
            raise RuntimeError("use VideoPairSource as a context manager: `with VideoPairSource(...) as s:`")
        index = 0
        while self.max_frames is None or index < self.max_frames:
            got_rgb, bgr = self._rgb.read()
            got_depth, stored = self._depth.read()
            if not got_rgb and not got_depth:
                return
            if got_rgb != got_depth:
                ended, other = (self.rgb_path, self.depth_path) if got_depth else (self.depth_path, self.rgb_path)
                raise InputError(f"{ended} ended after {index} frames but {other} goes on; expected one depth "
                                 f"frame per colour frame")
            yield self._frame(bgr, stored, index)
            index += 1

    def _frame(self, bgr: np.ndarray, stored: np.ndarray, index: int) -> CapturedFrame:
        where = f"{self.depth_path} frame {index}"
        if stored.dtype != np.uint16 or stored.ndim != 2:
            raise InputError(f"{where}: decodes as {stored.dtype} {stored.shape}; depth needs a lossless 16-bit "
                             f"single-channel video (FFV1 gray16le in .mkv: ffmpeg -i depth_%06d.png -c:v ffv1 "
                             f"-pix_fmt gray16le depth.mkv)")
        if stored.shape != bgr.shape[:2]:
            raise InputError(f"{where} is {stored.shape[1]}x{stored.shape[0]} but {self.rgb_path} is "
                             f"{bgr.shape[1]}x{bgr.shape[0]}; align the depth to the colour image first")
        metres = check_depth(stored.astype(np.float32) * np.float32(self.depth_scale), where,
                             unit_stated=self.unit_stated, assumed_scale=self.depth_scale)
        rgb = np.ascontiguousarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
        timestamp = 1000.0 * index / self.fps if self.fps else float(index)
        return CapturedFrame(rgb=rgb, depth=metres, K=self.K, index=index, timestamp_ms=timestamp)


def write_depth_video(path: str | Path, frames: list[np.ndarray] | np.ndarray, fps: float = 30.0) -> Path:
    """(H, W) uint16 depth frames -> a lossless FFV1 16-bit grey video (Matroska, `.mkv`)."""
    path = Path(path)
    if path.suffix.lower() != ".mkv":
        raise ValueError(f"{path}: name the depth video *.mkv (FFV1 in Matroska)")
    frames = [np.asarray(f) for f in frames]
    if not frames or any(f.dtype != np.uint16 or f.ndim != 2 or f.shape != frames[0].shape for f in frames):
        raise ValueError("expected one or more (H, W) uint16 depth frames of one size")
    height, width = frames[0].shape
    with atomic.writing(path) as tmp:
        writer = cv2.VideoWriter(str(tmp), cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*DEPTH_FOURCC), fps,
                                 (width, height), [cv2.VIDEOWRITER_PROP_DEPTH, cv2.CV_16U,
                                                   cv2.VIDEOWRITER_PROP_IS_COLOR, 0])
        if not writer.isOpened():
            raise RuntimeError(f"{path}: OpenCV's FFmpeg backend cannot write 16-bit FFV1 here")
        for frame in frames:
            writer.write(frame)
        writer.release()
    return path
