"""Losses of both training stages.

Stage 1 (shape prior): the target `D_shape` is the GT depth of each object instance normalised on its own
(minus the instance median, divided by its mean absolute deviation), background 0. The prediction is aligned
to it by a least-squares scale and shift (as MiDaS does) fitted on each instance's pixels, then
    L_shape = 1.0 * L_full + 0.8 * L_masked + 0.5 * L_Sobel.
Because both the target and the alignment remove each object's scale and shift, the loss does not change when
an object's GT depth is scaled or shifted. The alignment is per instance, like the target: with one (s, t) for
the whole image the tiny network of our training study collapsed to a flat output (the object loss stayed at
the constant prediction's 0.88 for 60 steps on 8 frames; per instance it fell to 0.68).

Stage 2 (completion): L = 1.0 * L1(all valid GT pixels) + 0.8 * L1(object pixels with valid GT).
Each L1 is a per-image mean, averaged over the batch, as the paper's (1/N) sum_i writes it. An optional third
term (weight `beta_silhouette`, 0 in the paper's presets) is the L1 on a band of pixels either side of the
mask's outline: there the ground truth steps from the object to what lies behind it, and a network that smooths
the step puts depth between the two, which a grasp planner reads as a wider object. Another (weight
`beta_gradient`, 0 in the paper's presets) compares the object's shape rather than its depth: the L1 of the
gradient of the error (prediction minus truth) over the object pixels at four scales, as MiDaS's gradient
matching term does. An object predicted tilted (a bottle's top 5 cm nearer than its base where the truth is
upright) pays for it there even when its mean depth is right.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from .validation import as_float_mask, check_image

_EPS = 1e-6


def _valid_gt(gt: torch.Tensor) -> torch.Tensor:
    return torch.isfinite(gt) & (gt > 0)


def affine_invariant_target(gt_depth: torch.Tensor, instances: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """`D_shape` of paper Sec. "Affine-Invariant Shape Prior".

    gt_depth:  (B, 1, H, W) metres; 0 or NaN = missing.
    instances: (B, 1, H, W) integer instance ids (0 = background) or a bool/{0,1} mask (one instance).
    Returns (target, valid), both (B, 1, H, W): target is 0 on the background and (d - median) / MAD on each
    instance; valid is False on instance pixels whose GT is missing (they carry no target).
    """
    if not isinstance(gt_depth, torch.Tensor) or gt_depth.ndim != 4 or gt_depth.shape[1] != 1:
        raise ValueError(f"gt_depth: expected shape (B, 1, H, W), got {getattr(gt_depth, 'shape', None)}")
    if not isinstance(instances, torch.Tensor) or instances.shape != gt_depth.shape:
        raise ValueError(f"instances: expected shape {tuple(gt_depth.shape)}, "
                         f"got {tuple(getattr(instances, 'shape', ()))}")
    ids = instances.long()
    gt_ok = _valid_gt(gt_depth)
    target = torch.zeros_like(gt_depth, dtype=torch.float32)
    valid = ids == 0
    for b in range(gt_depth.shape[0]):
        for k in torch.unique(ids[b]).tolist():
            if k == 0:
                continue
            pixels = (ids[b] == k) & gt_ok[b]
            if not pixels.any():
                continue
            values = gt_depth[b][pixels].float()
            median = values.median()
            mad = (values - median).abs().mean().clamp_min(_EPS)
            target[b][pixels] = (values - median) / mad
            valid[b] |= pixels
    return target, valid


def _least_squares_scale_shift(n, sp, st, spp, spt) -> tuple[torch.Tensor, torch.Tensor]:
    """(s, t) minimising sum (s * p + t - y)^2 from the sums n, sum p, sum y, sum p^2, sum p*y. Where there
    are fewer than two pixels or p is constant there, (1, 0)."""
    det = n * spp - sp * sp
    ok = (n >= 2) & (det.abs() > _EPS * n.clamp_min(1) ** 2)
    safe = torch.where(ok, det, torch.ones_like(det))
    scale = torch.where(ok, (n * spt - sp * st) / safe, torch.ones_like(det))
    shift = torch.where(ok, (st - scale * sp) / n.clamp_min(1), torch.zeros_like(det))
    return scale, shift


def align_scale_shift(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """`s * pred + t` with (s, t) minimising sum over `mask` of (s * pred + t - target)^2, per image.

    All (B, 1, H, W). Images with fewer than two mask pixels (or a constant prediction there) are returned
    unchanged (s = 1, t = 0).
    """
    m = mask.float()
    sums = [(m * x).sum(dim=(1, 2, 3)) for x in (torch.ones_like(pred), pred, target, pred * pred, pred * target)]
    scale, shift = _least_squares_scale_shift(*sums)
    return scale.view(-1, 1, 1, 1) * pred + shift.view(-1, 1, 1, 1)


def align_scale_shift_per_instance(pred: torch.Tensor, target: torch.Tensor, instances: torch.Tensor,
                                   valid: torch.Tensor) -> torch.Tensor:
    """Like `align_scale_shift`, with one (s, t) per instance of each image, fitted on its `valid` pixels.

    pred, target: (B, 1, H, W) float; instances: (B, 1, H, W) integer ids, 0 = background (left unchanged);
    valid: (B, 1, H, W) bool.
    """
    ids = instances.long()
    n_ids = int(ids.max().item()) + 1 if ids.numel() else 1
    offsets = torch.arange(ids.shape[0], device=ids.device).view(-1, 1, 1, 1) * n_ids
    segment = (ids + offsets).flatten()
    # Sums of squares in float32 even under bf16 autocast.
    weight = (valid & (ids > 0)).flatten().float()
    p, y = pred.flatten().float(), target.flatten().float()

    def per_segment(x: torch.Tensor) -> torch.Tensor:
        return p.new_zeros(ids.shape[0] * n_ids).index_add(0, segment, x * weight)

    scale, shift = _least_squares_scale_shift(*(per_segment(x) for x in (torch.ones_like(p), p, y, p * p, p * y)))
    return (scale[segment] * p + shift[segment]).view(pred.shape)


def _masked_l1(a: torch.Tensor, b: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """The paper's (1/N) sum_i ||a_i - b_i||_1: the mean absolute error over each image's mask pixels, then the
    mean over the N images of the batch (an image with no mask pixel adds 0). Normalising per image keeps
    the loss of a batch split across DDP ranks equal to the mean of the ranks' losses."""
    m = mask.float()
    per_image = ((a - b).abs() * m).sum(dim=(1, 2, 3)) / m.sum(dim=(1, 2, 3)).clamp_min(1.0)
    return per_image.mean()


def sobel_magnitude(x: torch.Tensor, eps: float = _EPS) -> torch.Tensor:
    """`sqrt(Gx*x ^ 2 + Gy*x ^ 2 + eps)` for (B, 1, H, W), replicate padding. (The paper's G drops the
    squares; the gradient magnitude is what is meant.)"""
    gx = x.new_tensor([[-1.0, 0.0, 1.0], [-2.0, 0.0, 2.0], [-1.0, 0.0, 1.0]]).view(1, 1, 3, 3)
    gy = gx.transpose(-1, -2)
    padded = F.pad(x, (1, 1, 1, 1), mode="replicate")
    return torch.sqrt(F.conv2d(padded, gx) ** 2 + F.conv2d(padded, gy) ** 2 + eps)


def shape_prior_loss(
    pred: torch.Tensor,
    gt_depth: torch.Tensor,
    instances: torch.Tensor,
    alpha_full: float = 1.0,
    alpha_masked: float = 0.8,
    alpha_sobel: float = 0.5,
) -> dict[str, torch.Tensor]:
    """Stage-1 loss. pred (B, 1, H, W) raw decoder output; gt_depth metres; instances ids or mask.

    Returns {"loss", "full", "masked", "sobel", "aligned"}.
    """
    check_image("pred", pred, channels=1)
    if pred.shape != gt_depth.shape:
        raise ValueError(f"pred shape {tuple(pred.shape)} != gt_depth shape {tuple(gt_depth.shape)}")
    target, valid = affine_invariant_target(gt_depth, instances)
    objects = (instances.long() > 0) & valid
    aligned = align_scale_shift_per_instance(pred, target, instances, valid)
    full = _masked_l1(aligned, target, valid)
    masked = _masked_l1(aligned, target, objects)
    # Gradients only where the whole 3x3 neighbourhood has a target (missing GT would create fake edges).
    grad_ok = -F.max_pool2d(-valid.float(), 3, stride=1, padding=1) > 0.5
    sobel = _masked_l1(sobel_magnitude(aligned), sobel_magnitude(target), grad_ok)
    loss = alpha_full * full + alpha_masked * masked + alpha_sobel * sobel
    return {"loss": loss, "full": full, "masked": masked, "sobel": sobel, "aligned": aligned}


def silhouette_band(mask: torch.Tensor, radius: int = 2) -> torch.Tensor:
    """The pixels within `radius` pixels (chessboard distance) of the outline of a (B, 1, H, W) mask, on both
    sides of it: dilation minus erosion. Returns (B, 1, H, W) bool; all False where the mask is empty or full."""
    if radius < 1:
        raise ValueError(f"radius: expected >= 1 pixel, got {radius}")
    inside = as_float_mask("mask", mask)  # bool or {0, 1}
    check_image("mask", inside, channels=1)
    size = 2 * radius + 1
    dilated = F.max_pool2d(inside, size, stride=1, padding=radius)
    # Erosion as the dilation of the outside; padding with "outside" would erode the image border too.
    eroded = 1.0 - F.max_pool2d(F.pad(1.0 - inside, (radius,) * 4, mode="replicate"), size, stride=1)
    return (dilated - eroded) > 0.5


def error_gradient_l1(pred: torch.Tensor, target: torch.Tensor, region: torch.Tensor,
                      scales: int = 4) -> torch.Tensor:
    """The mean absolute difference of the error `pred - target` between neighbouring pixels of `region`,
    horizontally and vertically, on the image subsampled by 1, 2, 4, ... (`scales` of them), averaged over the
    scales. A constant offset costs nothing, a tilt costs more at the coarser scales (its step grows with the
    spacing). pred, target (B, 1, H, W); region (B, 1, H, W) bool. Per image, then the batch mean, as
    `_masked_l1`; an image without a pair of neighbouring region pixels adds 0."""
    check_image("pred", pred, channels=1)
    if scales < 1:
        raise ValueError(f"scales: expected >= 1, got {scales}")
    if pred.shape != target.shape or pred.shape != region.shape:
        raise ValueError(f"pred {tuple(pred.shape)}, target {tuple(target.shape)} and region "
                         f"{tuple(region.shape)} must have one shape")
    inside = region.float()
    error = (pred - target) * inside
    total = pred.new_zeros(())
    for k in range(scales):
        e, m = error[..., :: 2 ** k, :: 2 ** k], inside[..., :: 2 ** k, :: 2 ** k]
        pairs_x, pairs_y = m[..., :, 1:] * m[..., :, :-1], m[..., 1:, :] * m[..., :-1, :]
        steps = ((e[..., :, 1:] - e[..., :, :-1]).abs() * pairs_x).sum(dim=(1, 2, 3)) \
            + ((e[..., 1:, :] - e[..., :-1, :]).abs() * pairs_y).sum(dim=(1, 2, 3))
        count = pairs_x.sum(dim=(1, 2, 3)) + pairs_y.sum(dim=(1, 2, 3))
        total = total + (steps / count.clamp_min(1.0)).mean()
    return total / scales


def completion_loss(
    pred: torch.Tensor,
    gt_depth: torch.Tensor,
    mask: torch.Tensor,
    beta_full: float = 1.0,
    beta_masked: float = 0.8,
    beta_silhouette: float = 0.0,
    silhouette_radius: int = 2,
    beta_gradient: float = 0.0,
) -> dict[str, torch.Tensor]:
    """Stage-2 loss over (B, 1, H, W) metres: L1 on all valid GT + L1 on the object pixels with valid GT
    (+ L1 on the valid pixels of the mask's `silhouette_band` when `beta_silhouette` > 0, + the
    `error_gradient_l1` over the object pixels with valid GT when `beta_gradient` > 0)."""
    check_image("pred", pred, channels=1)
    if pred.shape != gt_depth.shape or pred.shape != mask.shape:
        raise ValueError(f"pred {tuple(pred.shape)}, gt_depth {tuple(gt_depth.shape)} and mask "
                         f"{tuple(mask.shape)} must have one shape")
    valid = _valid_gt(gt_depth)
    gt = torch.where(valid, gt_depth, torch.zeros_like(gt_depth))
    objects = valid & (as_float_mask("mask", mask) > 0)
    full = _masked_l1(pred, gt, valid)
    masked = _masked_l1(pred, gt, objects)
    out = {"loss": beta_full * full + beta_masked * masked, "full": full, "masked": masked}
    if beta_silhouette > 0:
        out["silhouette"] = _masked_l1(pred, gt, valid & silhouette_band(mask, silhouette_radius))
        out["loss"] = out["loss"] + beta_silhouette * out["silhouette"]
    if beta_gradient > 0:
        out["gradient"] = error_gradient_l1(pred, gt, objects)
        out["loss"] = out["loss"] + beta_gradient * out["gradient"]
    return out


DELTA_CONFIDENT = 1.05  # a pixel's depth is "right" when max(pred / gt, gt / pred) < 1.05 (the delta-1.05 metric)


def confidence_targets(pred: torch.Tensor, gt_depth: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(right, valid), both (B, 1, H, W): whether the (detached) depth is within `DELTA_CONFIDENT` of the truth,
    where the truth is known."""
    valid = _valid_gt(gt_depth)
    pred = pred.detach().float().clamp_min(_EPS)
    gt = torch.where(valid, gt_depth.float(), torch.ones_like(pred))
    return ((torch.maximum(pred / gt, gt / pred) < DELTA_CONFIDENT) & valid).float(), valid


def confidence_loss(logits: torch.Tensor, pred: torch.Tensor, gt_depth: torch.Tensor, mask: torch.Tensor,
                    beta_full: float = 1.0, beta_masked: float = 0.8) -> torch.Tensor:
    """Binary cross-entropy of the confidence logits `(B, 1, H, W)` against "the depth `pred` is within 5 %",
    weighted as the completion loss (all valid GT pixels, and the object pixels again): the head learns where
    the network is right, and the objects are where that is in doubt."""
    check_image("logits", logits, channels=1, size=pred.shape[-2:], batch=pred.shape[0])
    right, valid = confidence_targets(pred, gt_depth)
    bce = F.binary_cross_entropy_with_logits(logits.float(), right, reduction="none")
    zeros = torch.zeros_like(bce)
    objects = valid & (as_float_mask("mask", mask) > 0)
    return beta_full * _masked_l1(bce, zeros, valid) + beta_masked * _masked_l1(bce, zeros, objects)
