"""Frames to batches of tensors: keys, shapes, dtypes, values, and reproducible augmentation."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

from aispo.baselines import inpaint_depth
from aispo.baselines.inpaint import inpaint_near_side
from aispo.data import open_dataset
from aispo.data.loader import FrameTensorDataset, ShardSampler, frame_to_tensors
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


def _epoch(data: FrameTensorDataset, epoch: int, workers: int, batch: int = 2) -> list[dict]:
    sampler = ShardSampler(len(data), seed=3, epoch=epoch, per_rank=batch)
    return list(DataLoader(data, batch_size=batch, sampler=sampler, num_workers=workers))


def test_batches_repeat_whatever_the_worker_count_and_change_between_epochs(dreds):
    data = FrameTensorDataset(dreds, FrameTransform(size=(32, 32), train=True), seed=3)
    epoch0, epoch1 = _epoch(data, 0, workers=0), _epoch(data, 1, workers=0)
    assert len(epoch0) == 2 and epoch0[0]["rgb"].shape == (2, 3, 32, 32)  # the last partial batch is dropped
    assert epoch0[0]["K"].shape == (2, 3, 3)
    assert epoch0[0]["index"].tolist() != epoch1[0]["index"].tolist() or \
        not torch.equal(epoch0[0]["rgb"], epoch1[0]["rgb"])
    for a, b in zip(epoch0, _epoch(data, 0, workers=2)):  # same seed, other worker count: the same batches
        for key in a:
            assert torch.equal(a[key], b[key]), key


def test_tensor_dataset_item_seeds(dreds):
    data = FrameTensorDataset(dreds, FrameTransform(size=(32, 32), train=True), seed=1)
    assert torch.equal(data[(2, 4)]["rgb"], data[(2, 4)]["rgb"])
    assert not torch.equal(data[(2, 4)]["rgb"], data[(3, 4)]["rgb"])


def test_an_inpaint_model_gets_the_inpainting_of_the_frame_it_sees(dreds):
    plain = FrameTensorDataset(dreds, FrameTransform(size=(32, 32), train=True), seed=1)
    data = FrameTensorDataset(dreds, FrameTransform(size=(32, 32), train=True), seed=1, fill="inpaint")
    assert "fill" not in plain[(0, 2)]
    item = data[(0, 2)]
    raw, mask = item["raw_depth"][0].numpy(), item["mask"][0].numpy() > 0
    assert mask.any() and item["fill"].shape == (1, 32, 32)
    # computed after the augmentation, on the very frame the network gets
    np.testing.assert_array_equal(item["fill"][0].numpy(), inpaint_depth(raw, mask))
    assert float(item["fill"].min()) > 0  # every hole and object pixel filled
    near = FrameTensorDataset(dreds, FrameTransform(size=(32, 32), train=True), seed=1, fill="inpaint_near")
    np.testing.assert_array_equal(near[(0, 2)]["fill"][0].numpy(), inpaint_near_side(raw, mask))


def test_shard_sampler_splits_one_global_order():
    one = ShardSampler(10, seed=3, epoch=1, rank=0, world=1, per_rank=4, skip_batches=0).pairs
    two = [ShardSampler(10, seed=3, epoch=1, rank=r, world=2, per_rank=2, skip_batches=0).pairs for r in (0, 1)]
    merged = [p for b in range(2) for r in (0, 1) for p in two[r][2 * b: 2 * b + 2]]
    assert merged == one and len(one) == 8  # the last partial batch is dropped
    resumed = ShardSampler(10, seed=3, epoch=1, rank=0, world=1, per_rank=4, skip_batches=1).pairs
    assert resumed == one[4:]
