"""The bundled models: each loads offline (by folder or by name), fits its config, and on the real ClearGrasp
D435 frames (never seen in training) completes the glass better than OpenCV inpainting, as its model card
reports."""

from __future__ import annotations

from pathlib import Path

import pytest

from aispo.baselines import inpaint_depth
from aispo.data import open_dataset
from aispo.infer import DepthCompleter
from aispo.metrics import frame_metrics, mean_over_images

CHECKPOINTS = Path(__file__).resolve().parents[1] / "checkpoints"
BUNDLED = CHECKPOINTS / "aispo-tiny-synth"
# name -> the most its weights file may weigh (the small preset's are stored in float16)
BUNDLED_MODELS = {"aispo-tiny-synth": 25 * 2**20, "aispo-small-synth": 50 * 2**20}


@pytest.mark.parametrize("name", sorted(BUNDLED_MODELS))
def test_bundled_model_beats_inpainting_on_real_glass(testdata_dir, name):
    if not (CHECKPOINTS / name / "config.json").is_file():
        pytest.skip(f"no bundled {name} in this checkout")
    assert (CHECKPOINTS / name / "model.safetensors").stat().st_size < BUNDLED_MODELS[name]
    completer = DepthCompleter.from_pretrained(name)  # by name: looked up as `aispo.bundled.bundled` does
    frames = open_dataset(testdata_dir / "cleargrasp-real-d435", format="cleargrasp")
    ours, inpainted = [], []
    for frame in frames:
        depth = completer.complete(frame.rgb, frame.raw_depth, frame.mask).depth
        ours.append(frame_metrics(depth, frame.gt_depth, frame.mask, "cleargrasp")["object"])
        filled = inpaint_depth(frame.raw_depth, frame.mask)
        inpainted.append(frame_metrics(filled, frame.gt_depth, frame.mask, "cleargrasp")["object"])
    ours, inpainted = mean_over_images(ours), mean_over_images(inpainted)
    assert ours["mae"] < inpainted["mae"] and ours["delta_110"] > inpainted["delta_110"]


@pytest.mark.skipif(not (BUNDLED / "config.json").is_file(), reason="no bundled model in this checkout")
def test_a_16_9_frame_and_its_4_3_centre_crop_get_the_same_depth_on_the_shared_glass(testdata_dir):
    """The aspect-true pipeline: the crop reaches the network at the same pixel scale (test_preprocess checks
    the inputs); what differs is only the context the network's attention sees. Tolerance: a median of 15 mm
    over the glass pixels, under the D435's own depth noise at 0.7-1 m (~2 % of range); measured 8-9 mm on
    these frames with the model of 2026-12-16."""
    import numpy as np

    completer = DepthCompleter.from_pretrained(BUNDLED, segmenter=None)
    for frame in open_dataset(testdata_dir / "cleargrasp-real-d435", format="cleargrasp"):
        h, w = frame.raw_depth.shape
        assert (w, h) == (1280, 720)
        columns = slice((w - h * 4 // 3) // 2, (w + h * 4 // 3) // 2)
        full = completer.complete(frame.rgb, frame.raw_depth, frame.mask).depth[:, columns]
        crop = completer.complete(*(np.ascontiguousarray(a[:, columns])
                                    for a in (frame.rgb, frame.raw_depth, frame.mask))).depth
        glass = frame.mask[:, columns]
        assert glass.sum() > 20_000
        assert np.median(np.abs(full - crop)[glass]) < 0.015
        assert np.array_equal(full[~glass & (frame.raw_depth[:, columns] > 0)],
                              crop[~glass & (frame.raw_depth[:, columns] > 0)])  # measured depth is kept in both


def test_a_name_that_is_no_bundled_model_is_a_missing_folder():
    from aispo.checkpoint import CheckpointError

    with pytest.raises(CheckpointError, match="checkpoint folder not found: aispo-huge-synth .*aispo-tiny-synth"):
        DepthCompleter.from_pretrained("aispo-huge-synth")
