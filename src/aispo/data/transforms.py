"""Frame -> Frame transforms for training and evaluation, keeping `K` consistent with every image.

Geometry: RGB is resampled with area (shrinking) or bilinear (enlarging) filtering, depth, masks and instance
ids with nearest-neighbour sampling at pixel centres (so no depth is invented between an object and the table
behind it). `K` follows the convention of `aispo.data.intrinsics` (pixel centres at integer coordinates).
`FrameTransform(train=False)` is the evaluation path: the same resize and clipping, no random parts.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np

from ..config import ColourJitterConfig, GlassReturnsConfig, OpaqueHolesConfig, TrueReturnsConfig
from .glass_returns import randomise_glass_returns
from .intrinsics import crop_intrinsics, flip_intrinsics, scale_intrinsics
from .opaque_holes import punch_opaque_holes
from .record import Frame
from .true_returns import return_true_depth

Size = tuple[int, int]  # (H, W)


def nearest_indices(src: int, dst: int) -> np.ndarray:
    """Source index of each destination pixel centre when `src` pixels are resampled to `dst`."""
    return np.minimum(((np.arange(dst) + 0.5) * (src / dst)).astype(np.int64), src - 1)


def resize_colour(rgb: np.ndarray, size: Size) -> np.ndarray:
    """(H, W, C) image to size (H', W'): area filter when shrinking (no aliasing), bilinear when enlarging."""
    h, w = rgb.shape[:2]
    th, tw = size
    if (h, w) == (th, tw):
        return rgb
    shrink = th <= h and tw <= w
    return cv2.resize(rgb, (tw, th), interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)


def resize_nearest(image: np.ndarray, size: Size) -> np.ndarray:
    """(H, W, ...) depth, mask or label image to size (H', W') by the nearest source pixel centre."""
    h, w = image.shape[:2]
    if (h, w) == tuple(size):
        return image
    rows, cols = nearest_indices(h, size[0]), nearest_indices(w, size[1])
    return image[rows[:, None], cols[None, :]]


def resize(frame: Frame, size: Size) -> Frame:
    """Resize every image of `frame` to size (H, W) and rescale K."""
    h, w = frame.size
    if (h, w) == tuple(size):
        return frame

    def pick(image: np.ndarray | None) -> np.ndarray | None:
        return None if image is None else resize_nearest(image, size)

    return replace(frame, rgb=resize_colour(frame.rgb, size), raw_depth=pick(frame.raw_depth),
                   gt_depth=pick(frame.gt_depth), mask=pick(frame.mask), instances=pick(frame.instances),
                   K=scale_intrinsics(frame.K, (h, w), tuple(size)))


def crop(frame: Frame, top: int, left: int, height: int, width: int) -> Frame:
    """Cut the window [top, top + height) x [left, left + width) out of every image; K shifts with it."""
    h, w = frame.size
    if top < 0 or left < 0 or height <= 0 or width <= 0 or top + height > h or left + width > w:
        raise ValueError(f"crop {height}x{width} at ({top}, {left}) does not fit a {h}x{w} frame")
    window = (slice(top, top + height), slice(left, left + width))

    def cut(image: np.ndarray | None) -> np.ndarray | None:
        return None if image is None else np.ascontiguousarray(image[window])

    return replace(frame, rgb=cut(frame.rgb), raw_depth=cut(frame.raw_depth), gt_depth=cut(frame.gt_depth),
                   mask=cut(frame.mask), instances=cut(frame.instances), K=crop_intrinsics(frame.K, top, left))


def hflip(frame: Frame) -> Frame:
    """Mirror left-right: cx' = W - 1 - cx. The scene is mirrored too, so camera and object poses in
    `extra` no longer match the images; `extra["hflip"]` says so."""

    def flip(image: np.ndarray | None) -> np.ndarray | None:
        return None if image is None else np.ascontiguousarray(image[:, ::-1])

    return replace(frame, rgb=flip(frame.rgb), raw_depth=flip(frame.raw_depth), gt_depth=flip(frame.gt_depth),
                   mask=flip(frame.mask), instances=flip(frame.instances), K=flip_intrinsics(frame.K, frame.size[1]),
                   extra={**frame.extra, "hflip": not frame.extra.get("hflip", False)})


def clip_depth(frame: Frame, min_m: float, max_m: float) -> Frame:
    """Depth outside [min_m, max_m] becomes 0 (missing) in raw and GT: clamping would invent measurements."""
    if not 0 <= min_m < max_m:
        raise ValueError(f"depth range must satisfy 0 <= min < max, got [{min_m}, {max_m}]")

    def clip(depth: np.ndarray | None) -> np.ndarray | None:
        if depth is None:
            return None
        return np.where((depth >= min_m) & (depth <= max_m), depth, np.float32(0.0)).astype(np.float32)

    return replace(frame, raw_depth=clip(frame.raw_depth), gt_depth=clip(frame.gt_depth))


def jitter_colour(frame: Frame, rng: np.random.Generator, brightness: float = ColourJitterConfig.brightness,
                  contrast: float = ColourJitterConfig.contrast, saturation: float = ColourJitterConfig.saturation,
                  hue: float = ColourJitterConfig.hue) -> Frame:
    """Random brightness, contrast and saturation factors in [1 - s, 1 + s] and a hue shift of up to `hue`
    turns, drawn from `rng`; only the RGB changes."""
    rgb = frame.rgb.astype(np.float32)
    rgb *= rng.uniform(1 - brightness, 1 + brightness)
    mean = rgb.mean()
    rgb = (rgb - mean) * rng.uniform(1 - contrast, 1 + contrast) + mean
    grey = rgb @ np.array([0.299, 0.587, 0.114], dtype=np.float32)
    rgb = grey[..., None] + (rgb - grey[..., None]) * rng.uniform(1 - saturation, 1 + saturation)
    out = np.clip(rgb + 0.5, 0, 255).astype(np.uint8)
    if hue > 0:
        hsv = cv2.cvtColor(out, cv2.COLOR_RGB2HSV)  # OpenCV hue is 0..179 for 8-bit images
        shift = round(rng.uniform(-hue, hue) * 180)
        hsv[..., 0] = ((hsv[..., 0].astype(np.int16) + shift) % 180).astype(np.uint8)
        out = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)
    return replace(frame, rgb=out)


def random_crop(frame: Frame, rng: np.random.Generator, min_fraction: float) -> Frame:
    """A crop keeping the frame's aspect ratio, each side a uniform fraction in [min_fraction, 1], placed
    uniformly at random."""
    if not 0 < min_fraction <= 1:
        raise ValueError(f"min_fraction must be in (0, 1], got {min_fraction}")
    h, w = frame.size
    s = rng.uniform(min_fraction, 1.0)
    ch, cw = max(1, round(h * s)), max(1, round(w * s))
    return crop(frame, int(rng.integers(0, h - ch + 1)), int(rng.integers(0, w - cw + 1)), ch, cw)


def crop_to_aspect(frame: Frame, aspect: float, rng: np.random.Generator | None = None) -> Frame:
    """The largest window of `frame` with width / height = `aspect`: centred, or at a random place with `rng`
    (a 16:9 frame gives a 4:3 window at its own pixel scale, with its principal point moved)."""
    h, w = frame.size
    if abs(w / h - aspect) < 0.01:
        return frame
    if w / h > aspect:
        cw, ch = max(1, round(h * aspect)), h
    else:
        cw, ch = w, max(1, round(w / aspect))
    top = (h - ch) // 2 if rng is None else int(rng.integers(0, h - ch + 1))
    left = (w - cw) // 2 if rng is None else int(rng.integers(0, w - cw + 1))
    return crop(frame, top, left, ch, cw)


@dataclass
class FrameTransform:
    """The training / evaluation pipeline: [glass returns] -> [crop to the aspect of `size`] -> [random crop] ->
    resize to `size` (H, W) -> [flip] -> [colour jitter] -> depth clipping to `depth_range`. With train=False only the
    aspect crop (centred), the resize and the clipping run. `fit` is the model's `input.fit`: "aspect" never
    changes a frame's aspect; "squeeze" resizes whatever the aspect (the first bundled models). `glass_returns`
    (training only) redraws the sensor's returns on glass first, at the frame's own resolution and pose, and
    `opaque_holes` (training only) then removes some of the raw depth on opaque objects, and `true_returns`
    (training only) gives some of the transparent and specular objects' pixels their true depth; with chance
    `depth_dropout` (training only) the raw depth is then dropped whole."""

    size: Size | None = (256, 256)
    fit: str = "aspect"
    train: bool = False
    flip_p: float = 0.5
    crop_min: float = 0.7  # smallest crop side as a fraction of the frame's; 1.0 disables cropping
    brightness: float = ColourJitterConfig.brightness
    contrast: float = ColourJitterConfig.contrast
    saturation: float = ColourJitterConfig.saturation
    hue: float = ColourJitterConfig.hue
    depth_range: tuple[float, float] | None = None
    glass_returns: GlassReturnsConfig | None = None
    opaque_holes: OpaqueHolesConfig | None = None
    true_returns: TrueReturnsConfig | None = None
    depth_dropout: float = 0.0

    def __call__(self, frame: Frame, rng: np.random.Generator | None = None) -> Frame:
        if self.train and rng is None:
            raise ValueError("a training FrameTransform needs a numpy Generator (rng) for its random parts")
        if self.train and self.glass_returns is not None:
            frame = randomise_glass_returns(frame, rng, self.glass_returns)
        if self.train and self.opaque_holes is not None:
            frame = punch_opaque_holes(frame, rng, self.opaque_holes)
        if self.train and self.true_returns is not None:
            frame = return_true_depth(frame, rng, self.true_returns)
        # Drawn only when enabled, so that runs without it keep their random stream frame for frame.
        if self.train and self.depth_dropout > 0 and rng.random() < self.depth_dropout:
            frame = replace(frame, raw_depth=np.zeros_like(frame.raw_depth))
        if self.size is not None and self.fit == "aspect":
            frame = crop_to_aspect(frame, self.size[1] / self.size[0], rng if self.train else None)
        if self.train and self.crop_min < 1.0:
            frame = random_crop(frame, rng, self.crop_min)
        if self.size is not None:
            frame = resize(frame, self.size)
        if self.train and rng.random() < self.flip_p:
            frame = hflip(frame)
        if self.train and max(self.brightness, self.contrast, self.saturation, self.hue) > 0:
            frame = jitter_colour(frame, rng, self.brightness, self.contrast, self.saturation, self.hue)
        if self.depth_range is not None:
            frame = clip_depth(frame, *self.depth_range)
        return frame
