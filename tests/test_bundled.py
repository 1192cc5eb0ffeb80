"""The bundled model: it loads offline, fits its config, and on the real ClearGrasp D435 frames (never seen in
training) it completes the glass better than OpenCV inpainting, as its model card reports."""

from __future__ import annotations

from pathlib import Path

import pytest

from aispo.baselines import inpaint_depth
from aispo.data import open_dataset
from aispo.infer import DepthCompleter
from aispo.metrics import frame_metrics, mean_over_images

BUNDLED = Path(__file__).resolve().parents[1] / "checkpoints" / "aispo-tiny-synth"


@pytest.mark.skipif(not (BUNDLED / "config.json").is_file(), reason="no bundled model in this checkout")
def test_bundled_model_beats_inpainting_on_real_glass(testdata_dir):
    assert (BUNDLED / "model.safetensors").stat().st_size < 25 * 2**20
    completer = DepthCompleter.from_pretrained(BUNDLED)
    frames = open_dataset(testdata_dir / "cleargrasp-real-d435", format="cleargrasp")
    ours, inpainted = [], []
    for frame in frames:
        depth = completer.complete(frame.rgb, frame.raw_depth, frame.mask).depth
        ours.append(frame_metrics(depth, frame.gt_depth, frame.mask, "cleargrasp")["object"])
        filled = inpaint_depth(frame.raw_depth, frame.mask)
        inpainted.append(frame_metrics(filled, frame.gt_depth, frame.mask, "cleargrasp")["object"])
    ours, inpainted = mean_over_images(ours), mean_over_images(inpainted)
    assert ours["mae"] < inpainted["mae"] and ours["delta_110"] > inpainted["delta_110"]
