"""Depth methods, by name, for the evaluation tables and the grasp benchmark: `name -> factory(checkpoint)
-> method(frame)`.

A method maps a `Frame` to (H, W) float32 metres (0 = missing) at the frame's resolution. Other modules plug
in by calling `register("name", factory)`; `--method package.module:factory` loads any factory by path.
Learned methods take a checkpoint folder; `aispo` and `unet` default to the bundled checkpoints.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path

import numpy as np

from aispo.config import MAX_PLAUSIBLE_DEPTH_M
from aispo.data import Frame

DepthMethod = Callable[[Frame], np.ndarray]
MethodFactory = Callable[[Path | None], DepthMethod]

_REGISTRY: dict[str, MethodFactory] = {}


def register(name: str, factory: MethodFactory) -> None:
    """Make `name` available to `get_method`; re-registering a name is an error (it hides a bug)."""
    if name in _REGISTRY:
        raise ValueError(f"depth method {name!r} is already registered")
    _REGISTRY[name] = factory


def available() -> list[str]:
    return sorted(_REGISTRY)


def get_method(name: str, checkpoint: Path | None = None) -> DepthMethod:
    """The callable for `name` (a registered name or `package.module:factory`)."""
    if name in _REGISTRY:
        return _REGISTRY[name](checkpoint)
    if ":" in name:
        module_name, attr = name.split(":", 1)
        try:
            module = importlib.import_module(module_name)
        except ImportError as err:
            raise ValueError(f"depth method {name!r} needs {module_name}, which cannot be imported ({err})") \
                from None
        if not hasattr(module, attr):
            raise ValueError(f"depth method {name!r}: {module_name} has no factory {attr!r}")
        return getattr(module, attr)(checkpoint)
    raise ValueError(f"unknown depth method {name!r}; available: {', '.join(available())} "
                     f"or package.module:factory")


def checked_depth(method_name: str, depth: np.ndarray, frame: Frame) -> np.ndarray:
    """Refuse a method output of the wrong shape or units instead of grasping with it."""
    where = frame.source.get("path", "<frame>")
    if not isinstance(depth, np.ndarray) or depth.shape != frame.size:
        shape = getattr(depth, "shape", type(depth).__name__)
        raise ValueError(f"{where}: method {method_name!r} returned {shape}, expected (H, W) = {frame.size}")
    depth = np.nan_to_num(depth.astype(np.float32), nan=0.0, posinf=0.0, neginf=0.0)
    if depth.max(initial=0) > MAX_PLAUSIBLE_DEPTH_M:
        raise ValueError(f"{where}: method {method_name!r} returned depth up to {depth.max():.1f}: "
                         f"expected metres, this looks like millimetres")
    depth[depth < 0] = 0
    return depth


def _gt(checkpoint: Path | None) -> DepthMethod:
    def method(frame: Frame) -> np.ndarray:
        if frame.gt_depth is None:
            raise ValueError(f"{frame.source.get('path', '<frame>')}: no ground-truth depth in this frame")
        return frame.gt_depth
    return method


def _raw(checkpoint: Path | None) -> DepthMethod:
    return lambda frame: frame.raw_depth


def _inpaint(checkpoint: Path | None) -> DepthMethod:
    from aispo.baselines import inpaint_depth

    return lambda frame: inpaint_depth(frame.raw_depth, frame.mask)


def _pipeline_fill(kind: str) -> MethodFactory:
    """The input pipeline's fill `kind` (`model.input.fill`) as a method of its own: for the near-side
    inpaintings, each object filled from the near side of its surroundings (`inpaint_near_side`)."""

    def factory(checkpoint: Path | None) -> DepthMethod:
        from aispo.baselines.inpaint import pipeline_fill

        return lambda frame: pipeline_fill(kind, frame.raw_depth, frame.mask)

    return factory


def _learned(default: str, predicted_mask: bool = False, flip_average: bool = False,
             support_plane: bool = False, see_through: bool = False) -> MethodFactory:
    """A trained network (AISPO or the U-Net baseline) through aispo.infer: the network's depth on the mask and
    the holes, the sensor's where it measured outside the mask. The mask is the frame's own, or with
    `predicted_mask` the bundled segmenter's (what a user without masks gets; the frame's mask is not used);
    `flip_average`: averaged with the mirrored frame's prediction (a predicted mask's probabilities too),
    `support_plane`: objects capped at the plane they stand on (both what `aispo complete` does by default);
    `see_through`: the predicted mask widened where the sensor saw through the glass."""

    def factory(checkpoint: Path | None) -> DepthMethod:
        from aispo.bundled import bundled
        from aispo.infer import DepthCompleter

        folder = checkpoint or bundled(default)
        # Without predicted_mask, no segmenter at all: a table of true-mask rows must not measure a segmenter.
        completer = DepthCompleter.from_pretrained(folder, segmenter="bundled" if predicted_mask else None,
                                                   flip_average=flip_average, support_plane=support_plane,
                                                   see_through=see_through)

        def method(frame: Frame) -> np.ndarray:
            if not (frame.raw_depth > 0).any():  # nothing measured to complete from: no depth, as inpainting
                return np.zeros_like(frame.raw_depth)
            # A frame without objects has an empty mask: the API refuses an empty mask given on purpose.
            mask = None if predicted_mask or not frame.mask.any() else frame.mask
            return completer.complete(frame.rgb, frame.raw_depth, mask).depth

        return method

    return factory


register("gt", _gt)
register("raw", _raw)
register("inpaint", _inpaint)
register("inpaint-near", _pipeline_fill("inpaint_near"))
register("inpaint-near-tight", _pipeline_fill("inpaint_near_tight"))
register("aispo", _learned("aispo-tiny-synth"))
register("unet", _learned("baseline-unet-synth"))
register("aispo-segmented", _learned("aispo-tiny-synth", predicted_mask=True))
register("aispo-flip", _learned("aispo-tiny-synth", flip_average=True))
register("aispo-segmented-flip", _learned("aispo-tiny-synth", predicted_mask=True, flip_average=True))
register("aispo-plane", _learned("aispo-tiny-synth", support_plane=True))
register("aispo-see-through", _learned("aispo-tiny-synth", predicted_mask=True, see_through=True))
register("aispo-complete", _learned("aispo-tiny-synth", flip_average=True, support_plane=True))  # the CLI's defaults
