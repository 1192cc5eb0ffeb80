"""A frame's one way into the network and back out, as the checkpoint's `model.input` says.

    inputs = to_network(rgb, raw_depth, mask, spec)      # numpy frame -> (1, C, h, w) arrays + layout
    depth = from_network(network_output, inputs.layout)  # (1, 1, h, w) -> (H, W) numpy at the frame's size

Plain numpy and OpenCV, so that a backend without PyTorch (`aispo.backends.OnnxNetwork`) runs without
importing it.

With fit "aspect" the frame is scaled (one resize) so that its short side is the short side of the training
size, keeping its aspect, then padded at the bottom and right up to a multiple of `spec.multiple` (RGB by
repeating the edge, depth and mask with 0 = missing); the output is cropped back and resized once to the
frame's size. Training frames take the same resize (`data.transforms.FrameTransform`, which first crops them
to the training aspect), so a 240 x 320 synthetic frame reaches the network exactly as in validation.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .baselines.inpaint import pipeline_fill
from .config import InputConfig
from .data.transforms import resize_colour, resize_nearest

Size = tuple[int, int]


@dataclass(frozen=True)
class Layout:
    """Where a frame sits in the network input: its own size, its size after scaling, the padded size."""

    frame: Size
    scaled: Size
    padded: Size


@dataclass
class NetworkInputs:
    rgb: np.ndarray  # (1, 3, h, w) float32 in [0, 1]
    raw_depth: np.ndarray  # (1, 1, h, w) float32 metres, 0 = missing
    mask: np.ndarray  # (1, 1, h, w) float32 {0, 1}
    layout: Layout
    fill: np.ndarray | None = None  # (1, 1, h, w) float32 metres, where `spec.takes_fill`

    def arrays(self) -> dict[str, np.ndarray]:
        """The network's inputs by argument name (`fill` only when the model takes one)."""
        named = {"rgb": self.rgb, "raw_depth": self.raw_depth, "mask": self.mask}
        return named if self.fill is None else {**named, "fill": self.fill}


def plan(frame: Size, spec: InputConfig) -> Layout:
    """The scaled and padded sizes for a frame of size (H, W)."""
    h, w = frame
    if spec.fit == "squeeze":
        return Layout(frame, tuple(spec.size), tuple(spec.size))
    scale = min(spec.size) / min(h, w)
    scaled = (max(1, round(h * scale)), max(1, round(w * scale)))
    m = spec.multiple
    padded = (-(-scaled[0] // m) * m, -(-scaled[1] // m) * m)
    return Layout(frame, scaled, padded)


def _pad(image: np.ndarray, padded: Size, mode: str) -> np.ndarray:
    extra = ((0, padded[0] - image.shape[0]), (0, padded[1] - image.shape[1])) + ((0, 0),) * (image.ndim - 2)
    if not any(after for _, after in extra):
        return image
    return np.pad(image, extra, mode=mode)


def _as_input(image: np.ndarray) -> np.ndarray:
    """(h, w) or (h, w, C) -> (1, C, h, w) float32, contiguous."""
    image = image[..., None] if image.ndim == 2 else image
    return np.ascontiguousarray(image.transpose(2, 0, 1)[None], dtype=np.float32)


def to_network(rgb: np.ndarray, raw_depth: np.ndarray, mask: np.ndarray, spec: InputConfig) -> NetworkInputs:
    """rgb (H, W, 3) uint8, raw_depth (H, W) float32 metres, mask (H, W) bool, already checked
    (`aispo.inputs`) -> the network's batch-1 arrays and the layout to undo. The hole fill of a model that takes
    one (`spec.takes_fill`) is computed on the scaled frame, as the training loader computes it on the
    training-size frame."""
    layout = plan(raw_depth.shape, spec)
    raw, mask = resize_nearest(raw_depth, layout.scaled), resize_nearest(mask, layout.scaled)
    fill = None
    if spec.takes_fill:
        fill = _as_input(_pad(pipeline_fill(spec.fill, raw, mask), layout.padded, "edge"))
    rgb = _pad(resize_colour(rgb, layout.scaled), layout.padded, "edge")
    return NetworkInputs(
        rgb=_as_input(rgb) / np.float32(255),
        raw_depth=_as_input(_pad(raw, layout.padded, "constant")),
        mask=_as_input(_pad(mask, layout.padded, "constant")),
        layout=layout,
        fill=fill,
    )


def from_network(depth: np.ndarray, layout: Layout) -> np.ndarray:
    """The network's (1, 1, h, w) depth -> (H, W) float32 metres at the frame's size (crop, one bilinear
    resize with pixel centres aligned, as torch's align_corners=False)."""
    depth = np.asarray(depth, dtype=np.float32)[0, 0, : layout.scaled[0], : layout.scaled[1]]
    if depth.shape != tuple(layout.frame):
        depth = cv2.resize(depth, (layout.frame[1], layout.frame[0]), interpolation=cv2.INTER_LINEAR)
    return np.ascontiguousarray(depth, dtype=np.float32)


def mirrored(*images: np.ndarray) -> tuple[np.ndarray, ...]:
    """Left-right mirrored, contiguous copies of (H, W[, C]) images: the second pass of test-time flip averaging
    (`DepthCompleter`, `aispo.segment.MaskPredictor`); its (H, W) outputs are mirrored back with `[:, ::-1]`."""
    return tuple(np.ascontiguousarray(image[:, ::-1]) for image in images)
