"""SAM 2 masks prompted by our own segmenter: the paper's Grounded-SAM2 step without a text detector.

    refiner = Sam2MaskRefiner.from_files("sam2.1_hiera_tiny.pt", base=MaskPredictor.from_pretrained(...))
    completer = DepthCompleter.from_pretrained(checkpoint, segmenter=refiner)   # or: aispo complete --sam2 FILE

The bundled segmenter finds the transparent and specular pixels; each connected object of its mask becomes one
box prompt for SAM 2 (Ravi et al. 2024), whose mask follows the object's outline more closely than a small
network does. The union of SAM 2's masks is the mask the completion uses; where the segmenter finds no object,
SAM 2 is not run and the (empty) mask stays.

Needs the `sam2` extra (the `sam2` package, installed with `SAM2_BUILD_CUDA=0 pip install --no-build-isolation
sam2==1.1.0` on a machine without CUDA) and SAM 2 weights from a file the user names: Meta's published `.pt`
(read with PyTorch's `weights_only` loader, which refuses anything but tensors, as SAM 2 itself reads them) or a
`.safetensors` file. Nothing is downloaded. The project's tests build SAM 2 from its packaged configs with weights
they write themselves, so they check the loading and the prompting, not SAM 2's accuracy.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from .segment import MaskPrediction

# Config names inside the sam2 package, by the size in the name of Meta's checkpoint files.
SAM2_CONFIGS = {
    "tiny": "configs/sam2.1/sam2.1_hiera_t.yaml",
    "small": "configs/sam2.1/sam2.1_hiera_s.yaml",
    "base_plus": "configs/sam2.1/sam2.1_hiera_b+.yaml",
    "large": "configs/sam2.1/sam2.1_hiera_l.yaml",
}
MIN_OBJECT_FRACTION = 2e-4  # components smaller than this fraction of the frame are noise, not objects
BOX_MARGIN = 0.05  # boxes grow by this fraction of their size on each side: SAM 2 wants the whole object inside


class Sam2Error(ValueError):
    """SAM 2 cannot be used as asked (missing package, weights file, or weights of another model)."""


def config_for(weights: str | Path, config: str | None = None) -> str:
    """The sam2 config for a weights file: `config` (a size name or a config path in the package), or the size
    the file's name says (sam2.1_hiera_tiny.pt -> tiny)."""
    if config is not None:
        return SAM2_CONFIGS.get(config, config)
    name = Path(weights).name.lower().replace("+", "_plus")
    for size, path in SAM2_CONFIGS.items():
        if size in name or size.replace("_", "") in name.replace("_", ""):
            return path
    raise Sam2Error(f"{weights}: cannot tell the SAM 2 size from the file name; name it with --sam2-config "
                    f"({', '.join(SAM2_CONFIGS)})")


def read_weights(path: str | Path) -> dict:
    """SAM 2 weights from `.safetensors` or Meta's `.pt` (a dict with the state under "model")."""
    path = Path(path)
    if not path.is_file():
        raise Sam2Error(f"SAM 2 weights not found: {path}")
    if path.suffix == ".safetensors":
        from .checkpoint import CheckpointError, load_tensors

        try:
            return load_tensors(path)
        except CheckpointError as err:
            raise Sam2Error(str(err)) from None
    import torch

    try:
        state = torch.load(path, map_location="cpu", weights_only=True)  # tensors only: no code runs
    except Exception as err:  # torch raises pickle and runtime errors of several kinds for a bad file
        raise Sam2Error(f"{path}: not a readable SAM 2 checkpoint (tensors only): {err}") from None
    return state.get("model", state) if isinstance(state, dict) else {}


def object_boxes(mask: np.ndarray, min_fraction: float = MIN_OBJECT_FRACTION,
                 margin: float = BOX_MARGIN) -> np.ndarray:
    """(N, 4) float32 boxes x0, y0, x1, y1 in pixels, one per connected object of the (H, W) bool mask, grown by
    `margin` and clipped to the frame; objects under `min_fraction` of the frame are left out."""
    h, w = mask.shape
    count, _, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    boxes = []
    for x, y, bw, bh, area in stats[1:count]:
        if area < min_fraction * h * w:
            continue
        dx, dy = margin * bw, margin * bh
        boxes.append([max(0.0, x - dx), max(0.0, y - dy), min(w - 1.0, x + bw - 1 + dx), min(h - 1.0, y + bh - 1 + dy)])
    return np.asarray(boxes, np.float32).reshape(-1, 4)


class Sam2MaskRefiner:
    """A mask predictor (`predict(rgb, raw_depth) -> MaskPrediction`, as `aispo.segment.MaskPredictor`): the base
    predictor's objects, each outlined again by SAM 2 from its box."""

    def __init__(self, sam_predictor, base):
        self.sam = sam_predictor  # a sam2.sam2_image_predictor.SAM2ImagePredictor
        self.base = base

    @classmethod
    def from_files(cls, weights: str | Path, base, config: str | None = None, device: str = "cpu"):
        try:
            from sam2.build_sam import build_sam2
            from sam2.sam2_image_predictor import SAM2ImagePredictor
        except ImportError as err:
            raise Sam2Error(f"SAM 2 needs the sam2 extra (SAM2_BUILD_CUDA=0 pip install --no-build-isolation "
                            f"sam2==1.1.0): {err}") from None
        config_name = config_for(weights, config)
        state = read_weights(weights)
        model = build_sam2(config_name, ckpt_path=None, device="cpu")
        own = model.state_dict()
        missing, unexpected = sorted(set(own) - set(state)), sorted(set(state) - set(own))
        wrong = sorted(k for k in set(own) & set(state) if own[k].shape != state[k].shape)
        if missing or unexpected or wrong:
            raise Sam2Error(f"{weights}: not weights of SAM 2 {config_name}: {len(missing)} missing (e.g. "
                            f"{missing[:2]}), {len(unexpected)} unexpected, {len(wrong)} of another shape")
        model.load_state_dict(state, strict=True)
        return cls(SAM2ImagePredictor(model.to(device).eval()), base)

    def predict(self, rgb: np.ndarray, raw_depth: np.ndarray) -> MaskPrediction:
        """rgb (H, W, 3) uint8, raw_depth (H, W) metres, both checked by the caller."""
        import torch

        first = self.base.predict(rgb, raw_depth)
        boxes = object_boxes(first.mask)
        if len(boxes) == 0:
            return first
        with torch.inference_mode():
            self.sam.set_image(rgb)
            masks, _, _ = self.sam.predict(box=boxes, multimask_output=False)
        masks = np.asarray(masks).reshape(len(boxes), *rgb.shape[:2]) > 0.5
        return MaskPrediction(mask=masks.any(axis=0), transparent=first.transparent, specular=first.specular)
