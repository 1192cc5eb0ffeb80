"""Frames to batches of tensors: keys, shapes, dtypes, values, and reproducible augmentation."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from aispo.data import open_dataset
from aispo.data.loader import FrameTensorDataset, frame_to_tensors, make_loader
from aispo.data.transforms import FrameTransform

from .layouts import write_dreds_frame


@pytest.fixture(scope="module")
def dreds(tmp_path_factory):
    root = tmp_path_factory.mktemp("dreds")
    for i in range(5):
        write_dreds_frame(root / "train" / "00000", prefix=f"{i:04d}", seed=i, size=(36, 64))
    return open_dataset(root, "dreds", split="train")


def test_item_keys_shapes_and_values(dreds):
    frame = dreds[0]
    item = frame_to_tensors(frame)
    assert item["rgb"].shape == (3, 36, 64) and item["rgb"].dtype == torch.float32
    assert float(item["rgb"].min()) >= 0.0 and float(item["rgb"].max()) <= 1.0
    np.testing.assert_allclose(item["rgb"][:, 3, 5].numpy(), frame.rgb[3, 5] / 255.0, rtol=1e-6)
    for key in ("raw_depth", "gt_depth", "mask", "valid"):
        assert item[key].shape == (1, 36, 64) and item[key].dtype == torch.float32
    assert item["instances"].dtype == torch.int64
    np.testing.assert_array_equal(item["raw_depth"][0].numpy(), frame.raw_depth)
    np.testing.assert_array_equal(item["mask"][0].numpy(), frame.mask.astype(np.float32))
    np.testing.assert_array_equal(item["valid"][0].numpy() > 0, frame.gt_depth > 0)
    np.testing.assert_allclose(item["K"].numpy(), frame.K, rtol=1e-6)


def _batches(loader) -> list[dict]:
    return list(loader)


def test_loader_batches_and_reproducibility(dreds):
    evaluation = _batches(make_loader(dreds, batch_size=2, train=False, num_workers=0, size=(32, 32)))
    assert [len(b["index"]) for b in evaluation] == [2, 2, 1]
    assert evaluation[0]["index"].tolist() == [0, 1] and evaluation[0]["rgb"].shape == (2, 3, 32, 32)
    assert evaluation[0]["K"].shape == (2, 3, 3)

    train = make_loader(dreds, batch_size=2, train=True, num_workers=0, seed=3, size=(32, 32))
    epoch0, epoch1 = _batches(train), _batches(train)
    assert len(epoch0) == 2  # drops the last partial batch
    assert epoch0[0]["index"].tolist() != epoch1[0]["index"].tolist() or \
        not torch.equal(epoch0[0]["rgb"], epoch1[0]["rgb"])
    again = _batches(make_loader(dreds, batch_size=2, train=True, num_workers=2, seed=3, size=(32, 32)))
    for a, b in zip(epoch0, again):  # same seed, other worker count: the same batches
        for key in a:
            assert torch.equal(a[key], b[key]), key


def test_tensor_dataset_item_seeds(dreds):
    data = FrameTensorDataset(dreds, FrameTransform(size=(32, 32), train=True), seed=1)
    assert torch.equal(data[(2, 4)]["rgb"], data[(2, 4)]["rgb"])
    assert not torch.equal(data[(2, 4)]["rgb"], data[(3, 4)]["rgb"])
    with pytest.raises(ValueError, match="batch_size"):
        make_loader(dreds, batch_size=0, train=True)
