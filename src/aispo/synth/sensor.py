"""The simulated active-stereo depth camera (RealSense D415/D435-like).

Rig: the left IR camera sits at the RGB camera's pose, the right one `baseline_m` along its +x axis, the
dot projector midway. Both IR images are rendered at `ir_scale` x the output resolution (one disparity
pixel at 256 px and 0.8 m is ~6 cm), wider on the left by the matcher's disparity range (SGBM leaves that
band invalid), with sensor noise and 8-bit quantisation under a shared auto-exposure. OpenCV StereoSGBM
matches them; the disparity is filtered like camera firmware does (left-right consistency, local texture,
speckles, edges), converted to depth, and reduced to the output resolution by a median over valid pixels.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .scene import Camera


@dataclass(frozen=True)
class StereoConfig:
    baseline_m: float = 0.05
    ir_scale: int = 2  # IR resolution / output resolution
    ir_spp: int = 2
    min_depth_m: float = 0.2  # sets the largest disparity searched
    max_depth_m: float = 3.0  # sets the smallest
    block_size: int = 5
    uniqueness_ratio: int = 10
    disp12_max_diff: int = 1
    speckle_window: int = 50
    speckle_range: int = 2  # in disparity pixels (x16 internally)
    projector_fov_deg: float = 90.0
    pattern_per_ir_pixel: float = 2.0  # pattern width in pixels per IR image column
    dot_density: float = 0.038  # dots per pattern pixel: about one per 16 IR pixels, like a D415 at 640 px
    full_well: float = 900.0  # electrons at 255 DN: sets the shot noise
    refine_iterations: int = 1  # Lucas-Kanade sub-pixel steps after SGBM
    refine_window: int = 15
    score_window: int = 9
    min_score: float = 0.55  # normalised cross-correlation below which a match is dropped (calibrated)
    edge_jump: float = 2.0  # disparity step (IR pixels) that counts as a depth edge
    edge_px: int = 0  # holes of this width around depth edges (0 = off)
    min_valid_in_block: int = 1  # of the ir_scale^2 IR pixels behind an output pixel (calibrated)
    # Lambertian albedo of glass for the projector's light (ir_integrator), drawn per frame from this range
    glass_scatter: tuple[float, float] = (0.0, 0.0)
    # the same for glassware with clear plastic's thin walls; None: the glass's draw. Real PET bottles show no dots
    # on their bodies (docs/data-engine.md, Thin clear plastic), so a plastic-bottle recipe sets it to 0
    thin_plastic_scatter: tuple[float, float] | None = None
    # the same for the thick neck finishes of `varied-pet-finish` bottles; None: the glass's draw
    neck_scatter: tuple[float, float] | None = None
    sgbm_mode: str = "3way"  # OpenCV's 3-direction SGBM (~2.5x faster than "sgbm", the same failure statistics)


PAD_STEP = 32  # the IR images' left band (columns SGBM cannot match) is a multiple of this

SGBM_MODES = {"sgbm": cv2.STEREO_SGBM_MODE_SGBM, "3way": cv2.STEREO_SGBM_MODE_SGBM_3WAY}


def projector_pattern(seed: int, size: int, dots: int) -> np.ndarray:
    """A random dot pattern, (size, size) float32 irradiance in [0, 1] (Gaussian dots, ~1.2 px wide)."""
    rng = np.random.default_rng(seed)
    image = np.zeros((size, size), np.float32)
    y = rng.integers(0, size, dots)
    x = rng.integers(0, size, dots)
    np.add.at(image, (y, x), rng.uniform(0.6, 1.0, dots).astype(np.float32))
    image = cv2.GaussianBlur(image, (0, 0), 0.6)
    return np.clip(image / max(float(image.max()), 1e-6), 0, 1).astype(np.float32)


def pattern_for(width: int, config: StereoConfig, seed: int) -> np.ndarray:
    """The projector pattern for output images `width` pixels wide (its density follows the IR resolution)."""
    size = round(width * config.ir_scale * config.pattern_per_ir_pixel)
    return projector_pattern(seed, size, round(config.dot_density * size * size))


def disparity_range(fx_ir: float, config: StereoConfig) -> tuple[int, int]:
    """(minDisparity, numDisparities) of SGBM covering depths from min_depth_m to max_depth_m."""
    lo = int(np.floor(fx_ir * config.baseline_m / config.max_depth_m))
    hi = int(np.ceil(fx_ir * config.baseline_m / config.min_depth_m))
    count = int(np.ceil(max(hi - lo, 16) / 16) * 16)
    return max(lo, 1), count


@dataclass
class IRRig:
    """Geometry of the IR pair for one RGB camera: K and size of the padded IR images, the crop band."""

    K: np.ndarray  # (3, 3) of the padded IR image
    size: tuple[int, int]  # (H, W) of the padded IR image
    pad: int  # columns on the left that SGBM cannot match
    min_disparity: int
    num_disparities: int
    left_pose: np.ndarray
    right_pose: np.ndarray
    projector_pose: np.ndarray


def ir_rig(camera: Camera, config: StereoConfig) -> IRRig:
    s = config.ir_scale
    h, w = camera.size
    K = camera.K.copy()
    K[:2] *= s
    # Pixel centres: output pixel u covers IR pixels s*u .. s*u+s-1, so c_ir = s * c.
    lo, count = disparity_range(K[0, 0], config)
    # SGBM's invalid band, plus its half window and a margin, rounded up to 32 columns: the IR film's size
    # is compiled into the renderer's kernel, and a few sizes compile once where every camera's own would not.
    pad = -(-(lo + count + config.block_size) // PAD_STEP) * PAD_STEP
    K[0, 2] += pad
    right = camera.pose.copy()
    right[:3, 3] += camera.pose[:3, 0] * config.baseline_m
    projector = camera.pose.copy()
    projector[:3, 3] += camera.pose[:3, 0] * config.baseline_m / 2
    return IRRig(K, (h * s, w * s + pad), pad, lo, count, camera.pose, right, projector)


def expose(left: np.ndarray, right: np.ndarray, rng: np.random.Generator, gain: float, read_noise: float,
           config: StereoConfig, lamps: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Auto-exposure shared by both images (99.5th percentile of the left one at ~230 DN), shot and read
    noise, 8-bit quantisation. Inputs (H, W) float32 linear; outputs (H, W) uint8.

    lamps: (H, W) bool, pixels of the left image that see a lamp or the sky directly; the exposure is set on the
    rest (when at least 5 % of the image), so that a lamp in view saturates where a real sensor's would instead of
    darkening the projector's dots below the noise (frames without depth)."""
    metered = left if lamps is None or (~lamps).mean() < 0.05 else left[~lamps]
    level = float(np.percentile(metered, 99.5))
    scale = 230.0 * gain / max(level, 1e-9)
    out = []
    for image in (left, right):
        # float32 throughout: the noise of two padded 2x images costs 30 ms a frame in float64
        electrons = image.astype(np.float32) * np.float32(scale * config.full_well / 255.0)
        shot = rng.standard_normal(image.shape, dtype=np.float32) * np.sqrt(np.maximum(electrons, 0))
        read = np.float32(read_noise) * rng.standard_normal(image.shape, dtype=np.float32)
        dn = (electrons + shot) * np.float32(255.0 / config.full_well) + read
        out.append(np.clip(np.round(dn), 0, 255).astype(np.uint8))
    return out[0], out[1]


def stereo_depth(ir_left: np.ndarray, ir_right: np.ndarray, rig: IRRig, config: StereoConfig,
                 out_size: tuple[int, int]) -> np.ndarray:
    """Raw depth (H, W) float32 metres at the output size, 0 = missing, from the padded 8-bit IR pair."""
    matcher = cv2.StereoSGBM_create(
        minDisparity=rig.min_disparity, numDisparities=rig.num_disparities, blockSize=config.block_size,
        P1=8 * config.block_size ** 2, P2=32 * config.block_size ** 2, disp12MaxDiff=config.disp12_max_diff,
        uniquenessRatio=config.uniqueness_ratio, speckleWindowSize=config.speckle_window,
        speckleRange=config.speckle_range * 16, mode=SGBM_MODES[config.sgbm_mode])
    disparity = matcher.compute(ir_left, ir_right).astype(np.float32) / 16.0
    valid = disparity > rig.min_disparity
    left, right = ir_left.astype(np.float32), ir_right.astype(np.float32)
    for _ in range(config.refine_iterations):
        disparity = refine_disparity(left, right, disparity, valid, config.refine_window)
    score = match_score(left, right, disparity, config.score_window)
    valid &= (score >= config.min_score) & (disparity > rig.min_disparity)
    if config.edge_px > 0:
        valid &= ~discontinuity(disparity, valid, config.edge_jump, config.edge_px)
    valid = valid[:, rig.pad:]
    disparity = disparity[:, rig.pad:]
    depth = np.where(valid, rig.K[0, 0] * config.baseline_m / np.maximum(disparity, 1e-6), 0.0)
    return block_median(depth.astype(np.float32), config.ir_scale, config.min_valid_in_block, out_size)


def _warp(right: np.ndarray, disparity: np.ndarray) -> np.ndarray:
    """right(x - d(x), y): the right image resampled onto the left one, (H, W) float32 (bilinear)."""
    h, w = right.shape
    xs = np.arange(w, dtype=np.float32)[None, :] - disparity
    ys = np.broadcast_to(np.arange(h, dtype=np.float32)[:, None], (h, w))
    return cv2.remap(right, xs.astype(np.float32), np.ascontiguousarray(ys), cv2.INTER_LINEAR,
                     borderMode=cv2.BORDER_REPLICATE)


def refine_disparity(left: np.ndarray, right: np.ndarray, disparity: np.ndarray, valid: np.ndarray,
                     window: int) -> np.ndarray:
    """One Lucas-Kanade step on the disparity over a `window` x `window` neighbourhood.

    SGBM's parabola fit pulls disparities towards integers ("pixel locking", ~0.15 px here, ~5 mm at
    1 m at this resolution); the gradient step removes most of it, as a camera ASIC's sub-pixel stage
    does. Inputs (H, W) float32; returns the refined (H, W) float32 disparity (unchanged where invalid).
    """
    warped = _warp(right, disparity)
    gradient = _warp(cv2.Sobel(right, cv2.CV_32F, 1, 0, ksize=3) / 8.0, disparity)
    residual = left - warped
    k = (window, window)
    num = cv2.boxFilter(gradient * residual, -1, k, normalize=False)
    den = cv2.boxFilter(gradient * gradient, -1, k, normalize=False)
    # L(x) = R(x - d - delta) ~ warped - delta * gradient  =>  delta = -sum(g r) / sum(g^2)
    step = np.clip(-num / np.maximum(den, 1e-3), -1.0, 1.0)
    return np.where(valid, disparity + step, disparity).astype(np.float32)


def match_score(left: np.ndarray, right: np.ndarray, disparity: np.ndarray, window: int) -> np.ndarray:
    """Zero-mean normalised cross-correlation of each left window with the right image at its disparity,
    (H, W) float32 in [-1, 1]; low where the two views disagree (glass, occlusions, glints)."""
    warped = _warp(right, disparity)
    k = (window, window)
    mean_l, mean_r = cv2.blur(left, k), cv2.blur(warped, k)
    var_l = cv2.blur(left * left, k) - mean_l ** 2
    var_r = cv2.blur(warped * warped, k) - mean_r ** 2
    cov = cv2.blur(left * warped, k) - mean_l * mean_r
    return (cov / np.sqrt(np.maximum(var_l * var_r, 1e-6))).astype(np.float32)


def discontinuity(disparity: np.ndarray, valid: np.ndarray, jump: float, radius: int) -> np.ndarray:
    """Pixels within `radius` of a disparity jump larger than `jump` pixels (depth edges), (H, W) bool:
    the matcher's windows straddle two surfaces there and cameras leave holes."""
    d = np.where(valid, disparity, 0).astype(np.float32)
    kernel = np.ones((3, 3), np.uint8)
    spread = cv2.dilate(d, kernel) - cv2.erode(np.where(valid, d, d.max() + 1).astype(np.float32), kernel)
    edges = (spread > jump) & valid
    if radius > 1:
        edges = cv2.dilate(edges.astype(np.uint8), np.ones((radius, radius), np.uint8)) > 0
    return edges


def block_median(depth: np.ndarray, scale: int, min_valid: int, out_size: tuple[int, int]) -> np.ndarray:
    """Median of the valid (> 0) depths in each `scale` x `scale` block, 0 where fewer than `min_valid`."""
    h, w = out_size
    blocks = depth[: h * scale, : w * scale].reshape(h, scale, w, scale).transpose(0, 2, 1, 3)
    blocks = blocks.reshape(h, w, scale * scale)
    # Sorting with the missing ones as +inf puts the `count` valid depths first; the median of those is the
    # mean of its two middle entries (the same one for an odd count). ~5x faster than np.nanmedian.
    ordered = np.sort(np.where(blocks > 0, blocks, np.inf), axis=2)
    count = np.sum(blocks > 0, axis=2)
    low = np.maximum(count - 1, 0) // 2
    high = count // 2
    pick = np.take_along_axis
    high = np.minimum(high, scale * scale - 1)
    median = 0.5 * (pick(ordered, low[..., None], 2)[..., 0] + pick(ordered, high[..., None], 2)[..., 0])
    median = np.where(count > 0, median, 0.0)
    return np.where(count >= min_valid, median, 0.0).astype(np.float32)
