"""One synthetic frame: RGB, ground truth, simulated raw depth and labels of one camera view of a scene."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import cv2
import numpy as np

from . import sensor
from .render import Renderer
from .scene import Camera, CameraLook, Scene

EXPOSURE_KEY = 0.18  # mean linear luminance the auto-exposure aims at (before a random factor)


@dataclass
class FrameData:
    """rgb (H, W, 3) uint8; gt_depth, raw_depth (H, W) float32 metres (0 = missing); instances (H, W) int32
    (0 = background); ir_left/ir_right: padded 8-bit IR images and their rig."""

    scene: Scene
    view: int
    seed: int
    rgb: np.ndarray
    gt_depth: np.ndarray
    raw_depth: np.ndarray
    instances: np.ndarray
    ir_left: np.ndarray
    ir_right: np.ndarray
    rig: sensor.IRRig
    timings: dict[str, float] = field(default_factory=dict)
    glass_scatter: float = 0.0  # the albedo drawn for the glass surfaces' scattering of the projector's dots
    thin_plastic_scatter: float | None = None  # that of the thin-walled plastic objects (None: glass's)
    neck_scatter: float | None = None  # that of plastic bottles' neck finishes (None: glass's)


def render_frame(renderer: Renderer, scene: Scene, view: int, seed: int,
                 config: sensor.StereoConfig) -> FrameData:
    """Render view `view` of `scene` (already loaded with `renderer.set_scene`): path-traced RGB denoised by
    OIDN, ray-cast ground truth, the IR pair and the stereo depth. `timings` holds seconds per stage."""
    camera = scene.cameras[view]
    rng = np.random.default_rng([seed, 7])
    times: dict[str, float] = {}
    t = time.perf_counter()
    rgb = render_rgb(renderer, camera, seed, rng, scene.look)
    times["rgb"] = time.perf_counter() - t
    t = time.perf_counter()
    gt_depth, instances = renderer.render_gt(camera)
    times["gt"] = time.perf_counter() - t
    t = time.perf_counter()
    rig = sensor.ir_rig(camera, config)
    scatter, thin_scatter = glass_scatter(config, seed), thin_plastic_scatter(config, seed)
    neck = neck_scatter(config, seed)
    ir = renderer.render_ir_pair(rig, scene.ir["projector_power"], scene.ir["ambient"], config.ir_spp, seed * 2 + 1,
                                 scene.ir.get("lamp_ir", 0.0), scatter, thin_scatter, neck)
    times["ir"] = time.perf_counter() - t
    t = time.perf_counter()
    ir_left, ir_right = sensor.expose(ir[0], ir[1], rng, scene.ir["gain"], scene.ir["read_noise"], config,
                                      renderer.lamp_pixels(rig))
    raw = sensor.stereo_depth(ir_left, ir_right, rig, config, camera.size)
    times["stereo"] = time.perf_counter() - t
    return FrameData(scene, view, seed, rgb, gt_depth, raw, instances, ir_left, ir_right, rig, times, scatter,
                     thin_scatter, neck)


def glass_scatter(config: sensor.StereoConfig, seed: int) -> float:
    """This frame's glass scattering albedo: uniform in `config.glass_scatter`, from its own generator so that a
    zero range leaves every other draw of the frame as it was."""
    return _draw(config.glass_scatter, seed, 13)


def thin_plastic_scatter(config: sensor.StereoConfig, seed: int) -> float | None:
    """The thin-walled plastic objects' albedo (`config.thin_plastic_scatter`; None: they scatter as glass)."""
    return _draw(config.thin_plastic_scatter, seed, 17)


def neck_scatter(config: sensor.StereoConfig, seed: int) -> float | None:
    """The neck finishes' albedo (`config.neck_scatter`; None: they scatter as glass does)."""
    return _draw(config.neck_scatter, seed, 19)


def _draw(bounds: tuple[float, float] | None, seed: int, stream: int) -> float | None:
    """Uniform in `bounds` from the frame's generator `stream` (each range its own), None for no range."""
    if bounds is None:
        return None
    lo, hi = bounds
    return float(np.random.default_rng([seed, stream]).uniform(lo, hi)) if hi > lo else float(lo)


def render_rgb(renderer: Renderer, camera: Camera, seed: int, rng: np.random.Generator,
               look: CameraLook | None = None) -> np.ndarray:
    """(H, W, 3) uint8: path tracing, OIDN with albedo and normal guides (box filter: OIDN needs
    uncorrelated pixels), then auto-exposure and sRGB, or the sampled camera pipeline `look`."""
    import pyoidn  # here, not at the top: pyoidn imports PyTorch, which `aispo complete` must not wait for

    hdr = renderer.render_rgb(camera, seed)
    color = pyoidn.denoise(np.ascontiguousarray(hdr["color"]), np.ascontiguousarray(np.clip(hdr["albedo"], 0, 1)),
                           np.ascontiguousarray(np.clip(hdr["normal"], -1, 1)), hdr=True,
                           quality=renderer.denoise)
    return camera_look(color, rng, look) if look is not None else tonemap(color, rng)


def camera_look(color: np.ndarray, rng: np.random.Generator, look: CameraLook) -> np.ndarray:
    """Linear HDR (H, W, 3) -> 8-bit sRGB through a sampled colour-camera pipeline.

    Renders are flat, soft and evenly exposed next to real RealSense colour frames (docs/data-engine.md has
    the measured numbers); a real camera adds an exposure that misses its target, a white-balance error, a
    contrast curve, sharpening, sensor noise, sometimes motion blur, and JPEG compression.
    """
    luminance = color @ np.array([0.2126, 0.7152, 0.0722], np.float32)
    key = EXPOSURE_KEY * float(np.exp(rng.normal(0.0, look.exposure_log_sigma)))
    exposure = key / max(float(np.mean(np.clip(luminance, 0, 10))), 1e-6)
    white_balance = np.exp(rng.normal(0.0, look.white_balance_sigma, size=3)).astype(np.float32)
    x = np.clip(color * exposure * white_balance, 0, 1)
    srgb = to_srgb(x).astype(np.float32)
    # Contrast about the image mean, then saturation about the pixel's grey.
    srgb = srgb.mean() + (srgb - srgb.mean()) * rng.uniform(*look.contrast)
    grey = srgb @ np.array([0.299, 0.587, 0.114], np.float32)
    srgb = grey[..., None] + (srgb - grey[..., None]) * rng.uniform(*look.saturation)
    if rng.uniform() < look.motion_blur_p:  # motion blur along a random direction, 2-5 px
        srgb = _motion_blur(srgb, rng)
    sigma = rng.uniform(0.6, 1.4)
    srgb = srgb + rng.uniform(*look.sharpen) * (srgb - cv2.GaussianBlur(srgb, (0, 0), sigma))  # in-camera sharpening
    srgb = srgb + rng.normal(0.0, rng.uniform(*look.noise_sigma), size=srgb.shape).astype(np.float32)
    out = np.clip(np.round(srgb * 255), 0, 255).astype(np.uint8)
    if rng.uniform() < look.jpeg_p:
        quality = int(rng.integers(look.jpeg_quality[0], look.jpeg_quality[1] + 1))
        ok, data = cv2.imencode(".jpg", out[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, quality])
        out = np.ascontiguousarray(cv2.imdecode(data, cv2.IMREAD_COLOR)[..., ::-1])
    return out


def _motion_blur(image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    length = int(rng.integers(2, 6))
    kernel = np.zeros((length * 2 + 1,) * 2, np.float32)
    angle = rng.uniform(0, np.pi)
    for t in np.linspace(-length, length, 4 * length + 1):
        kernel[int(round(length + t * np.sin(angle))), int(round(length + t * np.cos(angle)))] = 1.0
    return cv2.filter2D(image, -1, kernel / kernel.sum(), borderType=cv2.BORDER_REFLECT)


def tonemap(color: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Linear HDR (H, W, 3) -> 8-bit sRGB with an auto-exposure on the mean luminance (random +-40 %)."""
    luminance = color @ np.array([0.2126, 0.7152, 0.0722], np.float32)
    exposure = EXPOSURE_KEY * rng.uniform(0.7, 1.4) / max(float(np.mean(np.clip(luminance, 0, 10))), 1e-6)
    x = np.clip(color * exposure, 0, 1)
    srgb = to_srgb(x)
    return np.clip(np.round(srgb * 255), 0, 255).astype(np.uint8)


def to_srgb(linear: np.ndarray) -> np.ndarray:
    """Linear [0, 1] -> the sRGB transfer curve, [0, 1]."""
    return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * np.power(linear, 1 / 2.4) - 0.055)
