"""Frames as batches of tensors for training and evaluation.

Each item is a dict:
  rgb        (3, H, W) float32 in [0, 1]
  raw_depth  (1, H, W) float32 metres, 0 = missing
  gt_depth   (1, H, W) float32 metres, 0 = missing (all 0 when the format has no ground truth)
  mask       (1, H, W) float32 {0, 1}, the non-Lambertian objects
  instances  (1, H, W) int64, 0 = background (all 0 when the format has none)
  valid      (1, H, W) float32 {0, 1}, gt_depth > 0
  K          (3, 3) float32 at (H, W)
  fill       (1, H, W) float32 metres: the hole fill of the holes and the mask, only for a `fill` the input
             pipeline computes (the inpaintings of `config.INPUT_FILLS`: a model's `model.input.fill`)
  materials  (MAX_INSTANCES + 1,) int64: the material code (DREDS's: 1 diffuse, 2 transparent, 3 specular,
             0 none) of each instance id, for the segmenter's targets; ids above MAX_INSTANCES count as none
  index      () int64, the frame's position in the dataset

Randomness is reproducible whatever the number of workers: `ShardSampler` hands each item (epoch, index), and
the item's numpy Generator is seeded by (seed, epoch, index), so every epoch sees new augmentations.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np
import torch
from torch.utils.data import Dataset, Sampler

from ..baselines.inpaint import pipeline_fill
from .record import MATERIALS, Frame
from .transforms import FrameTransform

MAX_INSTANCES = 63
MATERIAL_CODES = {name: code for code, name in MATERIALS.items()}


def material_codes(frame: Frame) -> np.ndarray:
    """(MAX_INSTANCES + 1,) int64 material code per instance id; all 0 for a format without instances or
    materials (the segmenter's trainer then takes such a frame's mask as transparent)."""
    codes = np.zeros(MAX_INSTANCES + 1, np.int64)
    for inst, name in frame.material.items():
        if 0 < inst <= MAX_INSTANCES:
            codes[inst] = MATERIAL_CODES.get(name, 0)
    return codes


def frame_to_tensors(frame: Frame, fill: str = "push_pull") -> dict[str, torch.Tensor]:
    """One Frame as the dict of tensors described in the module docstring (without `index`); with
    a fill other than "push_pull" also the hole fill that such a model corrects, computed on the frame as it is
    here."""
    h, w = frame.size
    extra = {}
    if fill != "push_pull":
        extra["fill"] = torch.from_numpy(pipeline_fill(fill, frame.raw_depth, frame.mask))[None]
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
        "materials": torch.from_numpy(material_codes(frame)),
        **extra,
    }


class FrameTensorDataset(Dataset):
    """A torch Dataset over any sequence of Frames (an `open_dataset` result), transformed and tensorised.

    Items are addressed by an int (epoch 0) or by (epoch, index) pairs. `fill`: the model's `input.fill`.
    """

    def __init__(self, frames: Sequence[Frame], transform: FrameTransform | None = None, seed: int = 0,
                 fill: str = "push_pull") -> None:
        self.frames = frames
        self.transform = transform
        self.seed = int(seed)
        self.fill = fill

    def __len__(self) -> int:
        return len(self.frames)

    def __getitem__(self, key: int | tuple[int, int]) -> dict[str, torch.Tensor]:
        epoch, index = key if isinstance(key, tuple) else (0, key)
        frame = self.frames[index]
        if self.transform is not None:
            frame = self.transform(frame, np.random.default_rng([self.seed, epoch, index]))
        item = frame_to_tensors(frame, self.fill)
        item["index"] = torch.tensor(index, dtype=torch.int64)
        return item


class ShardSampler(Sampler):
    """One epoch's (epoch, index) pairs for one rank: the epoch's permutation, seeded by (seed, epoch), cut into
    global batches of `per_rank * world` (the last partial batch dropped), each split between the ranks, after
    skipping the batches already trained (resume). One process with batch B sees exactly what R processes with
    B / R see together, and every epoch sees new augmentations (`FrameTensorDataset` seeds by the pair)."""

    def __init__(self, n: int, seed: int, epoch: int, rank: int = 0, world: int = 1, per_rank: int = 1,
                 skip_batches: int = 0):
        global_batch = per_rank * world
        order = np.random.default_rng([seed, epoch]).permutation(n)[: n // global_batch * global_batch]
        batches = order.reshape(-1, world, per_rank)[skip_batches:, rank]
        self.pairs = [(epoch, int(i)) for i in batches.reshape(-1)]

    def __len__(self) -> int:
        return len(self.pairs)

    def __iter__(self) -> Iterator[tuple[int, int]]:
        return iter(self.pairs)
