"""One synthetic frame: RGB, ground truth, simulated raw depth and labels of one camera view of a scene."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pyoidn

from . import sensor
from .render import Renderer
from .scene import Camera, Scene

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


def render_frame(renderer: Renderer, scene: Scene, view: int, seed: int,
                 config: sensor.StereoConfig) -> FrameData:
    """Render view `view` of `scene` (already loaded with `renderer.set_scene`): path-traced RGB denoised by
    OIDN, ray-cast ground truth, the IR pair and the stereo depth. `timings` holds seconds per stage."""
    camera = scene.cameras[view]
    rng = np.random.default_rng([seed, 7])
    times: dict[str, float] = {}
    t = time.perf_counter()
    rgb = render_rgb(renderer, camera, seed, rng)
    times["rgb"] = time.perf_counter() - t
    t = time.perf_counter()
    gt_depth, instances = renderer.render_gt(camera)
    times["gt"] = time.perf_counter() - t
    t = time.perf_counter()
    rig = sensor.ir_rig(camera, config)
    ir = [renderer.render_ir(pose, rig.K, rig.size, rig.projector_pose, scene.ir["projector_power"],
                             scene.ir["ambient"], config.ir_spp, seed * 2 + k + 1, scene.ir.get("lamp_ir", 0.0))
          for k, pose in enumerate((rig.left_pose, rig.right_pose))]
    times["ir"] = time.perf_counter() - t
    t = time.perf_counter()
    ir_left, ir_right = sensor.expose(ir[0], ir[1], rng, scene.ir["gain"], scene.ir["read_noise"], config)
    raw = sensor.stereo_depth(ir_left, ir_right, rig, config, camera.size)
    times["stereo"] = time.perf_counter() - t
    return FrameData(scene, view, seed, rgb, gt_depth, raw, instances, ir_left, ir_right, rig, times)


def render_rgb(renderer: Renderer, camera: Camera, seed: int, rng: np.random.Generator) -> np.ndarray:
    """(H, W, 3) uint8: path tracing, OIDN with albedo and normal guides (box filter: OIDN needs
    uncorrelated pixels), auto-exposure and sRGB."""
    hdr = renderer.render_rgb(camera, seed)
    color = pyoidn.denoise(np.ascontiguousarray(hdr["color"]), np.ascontiguousarray(np.clip(hdr["albedo"], 0, 1)),
                           np.ascontiguousarray(np.clip(hdr["normal"], -1, 1)), hdr=True)
    return tonemap(color, rng)


def tonemap(color: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Linear HDR (H, W, 3) -> 8-bit sRGB with an auto-exposure on the mean luminance (random +-40 %)."""
    luminance = color @ np.array([0.2126, 0.7152, 0.0722], np.float32)
    exposure = EXPOSURE_KEY * rng.uniform(0.7, 1.4) / max(float(np.mean(np.clip(luminance, 0, 10))), 1e-6)
    x = np.clip(color * exposure, 0, 1)
    srgb = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return np.clip(np.round(srgb * 255), 0, 255).astype(np.uint8)
