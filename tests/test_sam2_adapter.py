"""The SAM 2 adapter: box prompts from a mask, the weights files it reads, and a real SAM 2 (built from the sam2
package's own config, with weights this test writes: the public ones cannot be fetched here) run on a real frame."""

from __future__ import annotations

import numpy as np
import pytest

from aispo.data import open_dataset
from aispo.sam2_adapter import SAM2_CONFIGS, Sam2Error, Sam2MaskRefiner, config_for, object_boxes, read_weights
from aispo.segment import MaskPrediction


def test_one_grown_box_per_object_and_specks_left_out():
    mask = np.zeros((100, 200), bool)
    mask[10:30, 20:60] = True  # 40 x 20
    mask[50:90, 150:160] = True
    mask[0, 199] = True  # one pixel: noise
    boxes = object_boxes(mask, min_fraction=1e-3, margin=0.05)
    assert boxes.shape == (2, 4) and boxes.dtype == np.float32
    np.testing.assert_allclose(boxes[0], [20 - 2, 10 - 1, 59 + 2, 29 + 1])
    np.testing.assert_allclose(boxes[1], [150 - 0.5, 50 - 2, 159 + 0.5, 89 + 2])
    assert object_boxes(np.zeros((10, 10), bool)).shape == (0, 4)
    edge = np.zeros((50, 50), bool)
    edge[0:20, 30:50] = True
    assert object_boxes(edge)[0].tolist() == [29.0, 0.0, 49.0, 20.0]  # clipped to the frame


def test_the_size_comes_from_the_file_name_or_is_asked_for():
    assert config_for("checkpoints/sam2.1_hiera_tiny.pt") == SAM2_CONFIGS["tiny"]
    assert config_for("sam2.1_hiera_base_plus.pt") == SAM2_CONFIGS["base_plus"]
    assert config_for("weights.pt", "small") == SAM2_CONFIGS["small"]
    with pytest.raises(Sam2Error, match="cannot tell the SAM 2 size"):
        config_for("weights.pt")


def test_unreadable_weights_are_clear_errors(tmp_path):
    with pytest.raises(Sam2Error, match="not found"):
        read_weights(tmp_path / "sam2.1_hiera_tiny.pt")
    (tmp_path / "bad.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(Sam2Error, match="not a readable SAM 2 checkpoint"):
        read_weights(tmp_path / "bad.pt")


class GivenMask:
    """A mask predictor that returns a mask the caller already has (any object with `predict` is one)."""

    def __init__(self, mask: np.ndarray):
        self.mask = mask

    def predict(self, rgb, raw_depth) -> MaskPrediction:
        zeros = np.zeros(self.mask.shape, np.float32)
        return MaskPrediction(mask=self.mask, transparent=self.mask.astype(np.float32), specular=zeros)


@pytest.fixture(scope="module")
def sam2_weights(tmp_path_factory):
    pytest.importorskip("sam2")
    import torch
    from sam2.build_sam import build_sam2

    from aispo.checkpoint import save_tensors

    torch.manual_seed(0)
    model = build_sam2(SAM2_CONFIGS["tiny"], ckpt_path=None, device="cpu")
    folder = tmp_path_factory.mktemp("sam2")
    save_tensors(folder / "sam2.1_hiera_tiny.safetensors", model.state_dict())
    torch.save({"model": model.state_dict()}, folder / "sam2.1_hiera_tiny.pt")  # the layout Meta publishes
    return folder


def test_sam2_outlines_each_object_of_the_base_mask_on_a_real_frame(sam2_weights, testdata_dir):
    frame = open_dataset(testdata_dir / "cleargrasp-real-d435", format="cleargrasp")[0]
    given = frame.mask.astype(bool)
    refiner = Sam2MaskRefiner.from_files(sam2_weights / "sam2.1_hiera_tiny.safetensors", GivenMask(given))
    result = refiner.predict(frame.rgb, frame.raw_depth)
    assert result.mask.shape == given.shape and result.mask.dtype == bool
    assert result.transparent is not None and len(object_boxes(given)) >= 1
    # Meta's .pt layout loads to the same network
    from_pt = Sam2MaskRefiner.from_files(sam2_weights / "sam2.1_hiera_tiny.pt", GivenMask(given))
    assert np.array_equal(from_pt.predict(frame.rgb, frame.raw_depth).mask, result.mask)
    # no object found: SAM 2 is not asked, the empty mask stays
    empty = GivenMask(np.zeros_like(given))
    refiner.base = empty
    assert not refiner.predict(frame.rgb, frame.raw_depth).mask.any()


def test_weights_of_another_model_are_refused(sam2_weights, tmp_path):
    import torch

    from aispo.checkpoint import save_tensors

    save_tensors(tmp_path / "other.safetensors", {"encoder.weight": torch.zeros(3, 3)})
    with pytest.raises(Sam2Error, match="not weights of SAM 2"):
        Sam2MaskRefiner.from_files(tmp_path / "other.safetensors", GivenMask(np.zeros((4, 4), bool)), "tiny")
