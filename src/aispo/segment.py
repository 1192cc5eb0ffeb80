"""The mask for completion without one: transparent and specular pixels predicted from RGB and raw depth.

    segmenter = MaskPredictor.from_pretrained(bundled("segmenter-tiny-synth"))
    prediction = segmenter.predict(rgb, raw_depth)      # .mask (H, W) bool, .transparent, .specular

The network is `aispo.segmenter.MaterialSegmenter`; it runs through `aispo.backends` (PyTorch, or ONNX Runtime
without importing PyTorch) and takes the frame through the same one resize in and out as the depth network.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import preprocess


@dataclass
class MaskPrediction:
    mask: np.ndarray  # (H, W) bool, transparent or specular
    transparent: np.ndarray  # (H, W) float32 probability
    specular: np.ndarray  # (H, W) float32 probability

    @property
    def probability(self) -> np.ndarray:
        """(H, W) float32: the larger of the two class probabilities, the one the threshold cuts."""
        return np.maximum(self.transparent, self.specular)


class MaskPredictor:
    """A trained `MaterialSegmenter` and the input spec it was trained with, on numpy frames."""

    def __init__(self, network, input_spec, threshold: float = 0.5, flip_average: bool = False):
        self.network = network  # `aispo.backends`: called on named arrays, returns {"logits": (1, 2, h, w)}
        self.input_spec = input_spec
        self.threshold = threshold
        # Test-time augmentation, as `DepthCompleter.flip_average`: the mirrored frame's class probabilities are
        # averaged in before the threshold (twice the time).
        self.flip_average = flip_average

    @classmethod
    def from_pretrained(cls, folder: str | Path, device: str = "cpu", backend: str = "torch",
                        flip_average: bool = False) -> MaskPredictor:
        """A segmenter checkpoint folder; backend "onnxruntime" runs its model.onnx (`aispo export`). The mask's
        threshold is the checkpoint's `model.threshold`. flip_average: see `__init__`."""
        from .backends import ONNX_NAME, OnnxNetwork, TorchNetwork
        from .checkpoint import CheckpointError, load_model, read_checkpoint_config

        folder = Path(folder)
        if backend == "onnxruntime":
            kind, config, _ = read_checkpoint_config(folder)
            if kind != "segmenter":
                raise CheckpointError(f"{folder}: a '{kind}' checkpoint, not a segmenter")
            return cls(OnnxNetwork(folder / ONNX_NAME), config.model.input, config.model.threshold, flip_average)
        model, config = load_model(folder, kind="segmenter")
        return cls(TorchNetwork(model, device), config.model.input, config.model.threshold, flip_average)

    def predict(self, rgb: np.ndarray, raw_depth: np.ndarray) -> MaskPrediction:
        """rgb (H, W, 3) uint8, raw_depth (H, W) float32 metres (checked by the caller: `aispo.inputs`)."""
        transparent, specular = self._probabilities(rgb, raw_depth)
        if self.flip_average:
            mirrored = self._probabilities(*preprocess.mirrored(rgb, raw_depth))
            transparent, specular = ((p + q[:, ::-1]) / 2 for p, q in zip((transparent, specular), mirrored))
        mask = np.maximum(transparent, specular) > self.threshold
        return MaskPrediction(mask=mask, transparent=transparent, specular=specular)

    def _probabilities(self, rgb: np.ndarray, raw_depth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(H, W) float32 transparent and specular probabilities of one pass."""
        inputs = preprocess.to_network(rgb, raw_depth, np.zeros(raw_depth.shape, bool), self.input_spec)
        logits = self.network(inputs.arrays())["logits"]  # (1, 2, h, w)
        # Each class's logits back to the frame (the one resize out), then the probability.
        transparent, specular = (1 / (1 + np.exp(-preprocess.from_network(logits[:, [c]], inputs.layout)))
                                 for c in range(logits.shape[1]))
        return transparent, specular


def widen_where_seen_through(prediction: MaskPrediction, raw_depth: np.ndarray, completed: np.ndarray,
                             low: float = 0.1, margin: float = 0.05) -> np.ndarray:
    """The prediction's mask (H, W) bool plus the pixels it half-suspects (larger class probability above `low`)
    whose measured depth lies more than `margin` (relative) behind `completed`, the network's depth given that
    mask: a stereo camera looking through clear plastic measures what is behind it. A lower threshold alone finds
    those pixels too but also widens every outline, which a grasp planner reads as a wider object; measured
    depth that agrees with the network stays the sensor's. raw_depth, completed: (H, W) metres."""
    suspected = prediction.probability > low
    return prediction.mask | (suspected & (raw_depth > completed * (1 + margin)))


class LazyMaskPredictor:
    """A segmenter checkpoint that is loaded on its first `predict`: frames that come with their own mask never
    pay for it (building the network or an ONNX Runtime session costs ~0.15-0.5 s and memory). The folder is
    checked now, so a wrong path fails at once rather than on the first frame without a mask."""

    def __init__(self, folder: str | Path, device: str = "cpu", backend: str = "torch", flip_average: bool = False):
        from .checkpoint import CheckpointError, read_checkpoint_config

        self.folder, self.device, self.backend, self.flip_average = Path(folder), device, backend, flip_average
        kind, _, _ = read_checkpoint_config(self.folder)
        if kind != "segmenter":
            raise CheckpointError(f"{self.folder}: a '{kind}' checkpoint, not a segmenter")
        self._predictor: MaskPredictor | None = None

    @property
    def loaded(self) -> bool:
        return self._predictor is not None

    def predict(self, rgb: np.ndarray, raw_depth: np.ndarray) -> MaskPrediction:
        if self._predictor is None:
            self._predictor = MaskPredictor.from_pretrained(self.folder, self.device, self.backend, self.flip_average)
        return self._predictor.predict(rgb, raw_depth)
