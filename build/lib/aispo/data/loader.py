"""Frames as batches of tensors for training and evaluation.

Each item is a dict:
  rgb        (3, H, W) float32 in [0, 1]
  raw_depth  (1, H, W) float32 metres, 0 = missing
  gt_depth   (1, H, W) float32 metres, 0 = missing (all 0 when the format has no ground truth)
  mask       (1, H, W) float32 {0, 1}, the non-Lambertian objects
  instances  (1, H, W) int64, 0 = background (all 0 when the format has none)
  valid      (1, H, W) float32 {0, 1}, gt_depth > 0
  K          (3, 3) float32 at (H, W)
  index      () int64, the frame's position in the dataset

Randomness is reproducible whatever the number of workers: the sampler hands each item (epoch, index), and
the item's numpy Generator is seeded by (seed, epoch, index), so every epoch sees new augmentations.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset, Sampler

from .record import Frame
from .transforms import FrameTransform


def frame_to_tensors(frame: Frame) -> dict[str, torch.Tensor]:
    """One Frame as the dict of tensors described in the module docstring (without `index`)."""
    h, w = frame.size
    gt = frame.gt_depth if frame.gt_depth is not None else np.zeros((h, w), np.float32)
    instances = frame.instances if frame.instances is not None else np.zeros((h, w), np.int64)
    return {
        "rgb": torch.from_numpy(np.ascontiguousarray(frame.rgb.transpose(2, 0, 1))).float().div_(255.0),
        "raw_depth": torch.from_numpy(np.ascontiguousarray(frame.raw_depth, dtype=np.float32))[None],
        "gt_depth": torch.from_numpy(np.ascontiguousarray(gt, dtype=np.float32))[None],
        "mask": torch.from_numpy(np.ascontiguousarray(frame.mask)).float()[None],
        "instances": torch.from_numpy(np.ascontiguousarray(instances).astype(np.int64))[None],
        "valid": torch.from_numpy(gt > 0).float()[None],
        "K": torch.from_numpy(np.asarray(frame.K, dtype=np.float32)),
    }


class FrameTensorDataset(Dataset):
    """A torch Dataset over any sequence of Frames (an `open_dataset` result), transformed and tensorised.

    Items are addressed by an int (epoch 0) or by the (epoch, index) pairs that `EpochSampler` yields.
    """

    def __init__(self, frames: Sequence[Frame], transform: FrameTransform | None = None, seed: int = 0) -> None:
        self.frames = frames
        self.transform = transform
        self.seed = int(seed)

    def __len__(self) -> int:
        return len(self.frames)

    def __getitem__(self, key: int | tuple[int, int]) -> dict[str, torch.Tensor]:
        epoch, index = key if isinstance(key, tuple) else (0, key)
        frame = self.frames[index]
        if self.transform is not None:
            frame = self.transform(frame, np.random.default_rng([self.seed, epoch, index]))
        item = frame_to_tensors(frame)
        item["index"] = torch.tensor(index, dtype=torch.int64)
        return item


class EpochSampler(Sampler):
    """Yields (epoch, index) pairs, shuffled per epoch from (seed, epoch) when `shuffle`; the epoch counts up
    each time a new pass starts, so augmentations differ between epochs and repeat between runs."""

    def __init__(self, n: int, shuffle: bool, seed: int = 0, start_epoch: int = 0) -> None:
        self.n, self.shuffle, self.seed, self.epoch = n, shuffle, int(seed), start_epoch

    def __len__(self) -> int:
        return self.n

    def __iter__(self) -> Iterator[tuple[int, int]]:
        epoch = self.epoch
        self.epoch += 1
        order = np.random.default_rng([self.seed, epoch]).permutation(self.n) if self.shuffle else range(self.n)
        return iter([(epoch, int(i)) for i in order])


def make_loader(dataset: Sequence[Frame], batch_size: int, train: bool, num_workers: int = 2, seed: int = 0,
                size: tuple[int, int] | None = (256, 256), transform: FrameTransform | None = None,
                drop_last: bool | None = None) -> DataLoader:
    """A DataLoader over `dataset` (Frames): shuffled, augmented and dropping the last partial batch when
    `train`; in order and only resized (and clipped, if `transform` says so) otherwise.

    transform: overrides the default FrameTransform(size, train). Batches need one size for all frames, so
    either `size` or the transform's must be set unless every frame already has the same size.
    """
    if batch_size < 1 or num_workers < 0:
        raise ValueError(f"batch_size must be >= 1 and num_workers >= 0, got {batch_size}, {num_workers}")
    transform = transform if transform is not None else FrameTransform(size=size, train=train)
    tensors = FrameTensorDataset(dataset, transform, seed)
    return DataLoader(tensors, batch_size=batch_size, sampler=EpochSampler(len(tensors), train, seed),
                      num_workers=num_workers, drop_last=train if drop_last is None else drop_last,
                      persistent_workers=num_workers > 0, pin_memory=False)
