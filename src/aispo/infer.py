"""Depth completion on a user's own frame: `DepthCompleter.from_pretrained(...).complete(rgb, raw, mask, K)`.

The frame goes to the network the way the checkpoint was trained (`aispo.preprocess`, the `model.input` of its
config: one resize keeping the aspect, padding); the output is cropped and resized back to the input's
resolution once and composed there: pixels the sensor measured outside the object mask keep the sensor's
value, the mask and the holes take the network's depth.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import preprocess
from .backends import ONNX_NAME, OnnxNetwork, TorchNetwork
from .bundled import bundled
from .bundled import names as bundled_names
from .checkpoint import CheckpointError, load_model, read_checkpoint_config
from .config import InputConfig
from .geometry import backproject
from .inputs import check_frame
from .segment import widen_where_seen_through
from .support_plane import bound_by_support_plane

MASK_SOURCES = ("given", "predicted", "none")


@dataclass
class Completion:
    depth: np.ndarray  # (H, W) float32 metres
    mask: np.ndarray | None = None  # (H, W) bool: the transparent / specular pixels the completion used
    mask_source: str = "none"  # MASK_SOURCES: the caller's mask, the segmenter's, or none (holes only)
    confidence: np.ndarray | None = None  # (H, W) float32 in [0, 1]: P(depth within 5 %), with a confidence head
    points: np.ndarray | None = None  # (N, 3) float32 camera-frame metres, for pixels with depth > 0
    colors: np.ndarray | None = None  # (N, 3) uint8


def resolve_checkpoint(dir_or_hub_id: str | Path) -> Path:
    """A local checkpoint folder, a bundled model's name ("aispo-small-synth"), or a Hugging Face Hub repo id
    downloaded through huggingface_hub."""
    path = Path(dir_or_hub_id)
    if path.is_dir():
        return path
    text = str(dir_or_hub_id)
    if "/" not in text and not path.exists():  # a Hub id has a slash: this can only be a bundled model's name
        try:
            return bundled(text)
        except FileNotFoundError:
            raise CheckpointError(f"checkpoint folder not found: {path} (nor is it the name of a bundled model: "
                                  f"{', '.join(bundled_names())})") from None
    if path.exists() or text.startswith((".", "/")) or text.count("/") != 1:
        raise CheckpointError(f"checkpoint folder not found: {path}")
    from huggingface_hub import snapshot_download
    from huggingface_hub.errors import HfHubHTTPError, LocalEntryNotFoundError

    try:
        return Path(snapshot_download(text, allow_patterns=["config.json", "model.safetensors", "model.onnx", "*.md"]))
    except (LocalEntryNotFoundError, HfHubHTTPError, OSError) as err:
        raise CheckpointError(
            f"'{text}' is not a local folder and could not be fetched from the Hugging Face Hub "
            f"(offline or unknown repo?): {err}") from None


BACKENDS = ("torch", "onnxruntime")


BUNDLED_SEGMENTER = "segmenter-tiny-synth"


def load_segmenter(segmenter, device: str = "cpu", backend: str = "torch", flip_average: bool = False):
    """The mask predictor `DepthCompleter.from_pretrained(segmenter=...)` names, or None; a checkpoint is loaded
    on its first frame without a mask (`aispo.segment.LazyMaskPredictor`), with `flip_average` as
    `MaskPredictor`'s. An object with `predict(rgb, raw_depth) -> MaskPrediction` (e.g.
    `aispo.sam2_adapter.Sam2MaskRefiner`) is used as it is."""
    if segmenter is None or hasattr(segmenter, "predict"):
        return segmenter
    from .segment import LazyMaskPredictor

    if segmenter == "bundled":
        try:
            folder = bundled(BUNDLED_SEGMENTER)
        except FileNotFoundError:
            return None  # an install without one: frames without a mask get their holes filled only
    else:
        folder = Path(segmenter)
    if backend == "onnxruntime" and not (folder / ONNX_NAME).is_file():
        backend = "torch"  # a segmenter without an export runs on PyTorch beside an exported depth model
    return LazyMaskPredictor(folder, device=device, backend=backend, flip_average=flip_average)


class DepthCompleter:
    """A network (`aispo.backends`: an `nn.Module` is run by `TorchNetwork`) and the input spec it was trained
    with. `model` is the PyTorch module when the backend is torch, else None."""

    def __init__(self, model, input_spec: InputConfig, device: str = "cpu", bf16: bool | None = None,
                 segmenter=None, flip_average: bool = False, compile: bool = False, support_plane: bool = False,
                 see_through: bool = False):
        self.network = model if isinstance(model, OnnxNetwork) else TorchNetwork(model, device, bf16, compile)
        self.model = getattr(self.network, "model", None)
        self.device = device
        self.input_spec = input_spec
        self.segmenter = segmenter  # an `aispo.segment.MaskPredictor`: the mask when the caller has none
        # Test-time augmentation: also run the mirrored frame and average (twice the time; a left-right mirrored
        # scene is as likely as the scene, so the two errors are partly independent).
        self.flip_average = flip_average
        # Cap each masked object that touches the dominant plane of the measured depth (the table) at that plane:
        # objects stand in front of what they stand on (`aispo.support_plane`; docs/training-log.md, session 26).
        self.support_plane = support_plane
        # With a predicted mask: add the pixels the segmenter half-suspects whose measured depth lies behind the
        # network's (glass seen through), and complete again (`aispo.segment.widen_where_seen_through`). Off by
        # default: better depth on the real frames, but no better grasps in simulation (docs/results.md).
        self.see_through = see_through

    def settings(self) -> dict[str, bool]:
        """How this completer runs the network beyond one plain pass, as summary.json records it."""
        return {"flip_average": bool(self.flip_average), "support_plane": bool(self.support_plane),
                "see_through": bool(self.see_through)}

    @classmethod
    def from_pretrained(cls, dir_or_hub_id: str | Path, device: str = "cpu", bf16: bool | None = None,
                        backend: str = "torch", segmenter="bundled", flip_average: bool = False,
                        compile: bool = False, support_plane: bool = False,
                        see_through: bool = False) -> DepthCompleter:
        """A checkpoint folder or Hub id. backend "onnxruntime": the folder's model.onnx (`aispo export`) on
        ONNX Runtime's CPU provider, in float32, fed by the same preprocessing; PyTorch is not imported.
        segmenter: the mask predictor for frames without a mask: "bundled" (the bundled one, if this install
        has it), a segmenter checkpoint folder, a predictor object (`aispo.sam2_adapter.Sam2MaskRefiner`), or
        None (no mask: only the sensor's holes are filled). flip_average: average with the mirrored frame's
        prediction (see `__init__`), the depth's and a segmenter checkpoint's mask probabilities alike. compile:
        the PyTorch backend through `torch.compile` (a minute's compiling on the first frame;
        `aispo.backends.TorchNetwork`). support_plane: cap the objects at the plane they stand on; see_through:
        widen a predicted mask where the sensor saw through the glass (both: `__init__`)."""
        if backend not in BACKENDS:
            raise ValueError(f"backend: expected one of {BACKENDS}, got {backend!r}")
        folder = resolve_checkpoint(dir_or_hub_id)
        masks = load_segmenter(segmenter, device, backend, flip_average)
        if backend == "onnxruntime":
            kind, config, _ = read_checkpoint_config(folder)
            if kind != "aispo":
                raise CheckpointError(f"{folder}: a '{kind}' checkpoint, not a depth-completion model")
            if device != "cpu":
                raise ValueError(f"backend 'onnxruntime' runs on the CPU here, got device {device!r}")
            if compile:
                raise ValueError("compile=True is for the torch backend; ONNX Runtime optimises its graph itself")
            return cls(OnnxNetwork(folder / ONNX_NAME), config.model.input, "cpu", segmenter=masks,
                       flip_average=flip_average, support_plane=support_plane, see_through=see_through)
        model, config = load_model(folder, kind="aispo")
        return cls(model, config.model.input, device, bf16, segmenter=masks, flip_average=flip_average,
                   compile=compile, support_plane=support_plane, see_through=see_through)

    def predict(self, rgb: np.ndarray, raw_depth: np.ndarray, mask: np.ndarray) -> dict[str, np.ndarray]:
        """The network's outputs at the input resolution, each (H, W) float32: "depth" in metres and, for a
        model with a confidence head, "confidence" in [0, 1]."""
        outputs = self._predict_once(rgb, raw_depth, mask)
        if self.flip_average:
            mirrored = self._predict_once(*preprocess.mirrored(rgb, raw_depth, mask))
            outputs = {name: (out + mirrored[name][:, ::-1]) / 2 for name, out in outputs.items()}
        return outputs

    def _predict_once(self, rgb: np.ndarray, raw_depth: np.ndarray, mask: np.ndarray) -> dict[str, np.ndarray]:
        inputs = preprocess.to_network(rgb, raw_depth, mask, self.input_spec)
        return {name: preprocess.from_network(out, inputs.layout)
                for name, out in self.network(inputs.arrays()).items()}

    def complete(self, rgb: np.ndarray, raw_depth: np.ndarray, mask: np.ndarray | None = None,
                 K: np.ndarray | None = None, keep_measured: bool = True) -> Completion:
        """rgb (H, W, 3) uint8; raw_depth (H, W) float metres, 0 = missing; mask (H, W) of the glass or metal
        objects (bool, 0/1, 0/255, soft: the rules of `aispo.inputs.check_mask`; None: the segmenter's mask,
        or without a segmenter none, so only the holes are filled); K (3, 3) at this resolution ->
        `Completion` (with the mask used and where it came from). Bad input raises `aispo.inputs.InputError`."""
        rgb, raw, mask = check_frame(rgb, raw_depth, mask)
        source = "given"
        prediction = None
        if mask is None and self.segmenter is not None:
            prediction = self.segmenter.predict(rgb, raw)
            mask, source = prediction.mask, "predicted"
        elif mask is None:
            mask, source = np.zeros(raw.shape, bool), "none"
        outputs = self.predict(rgb, raw, mask)
        if prediction is not None and self.see_through:  # an empty mask too: the widening may find the glass
            wider = widen_where_seen_through(prediction, raw, outputs["depth"])
            if (wider != mask).any():  # a second pass with the wider mask
                mask, outputs = wider, self.predict(rgb, raw, wider)
        network = outputs["depth"]
        if self.support_plane and mask.any():
            network = bound_by_support_plane(network, raw, mask)
        depth = np.where((raw > 0) & ~mask, raw, network).astype(np.float32) if keep_measured else network
        result = Completion(depth=depth, mask=mask, mask_source=source, confidence=outputs.get("confidence"))
        if K is not None:
            result.points, result.colors = backproject(depth, K, rgb)
        return result
