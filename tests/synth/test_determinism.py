"""Same seed, same frames: bitwise, whether one process or two worker processes render them."""

from __future__ import annotations

import numpy as np

from aispo.data import io
from aispo.synth.generate import generate

from .conftest import TINY


def _arrays(root):
    out = {}
    for path in sorted((root / "train").rglob("0000_*")):
        if path.suffix == ".exr":
            out[path.relative_to(root)] = io.read_depth(path) if "mask" not in path.name else io.read_image(path)
        elif path.suffix == ".png":
            out[path.relative_to(root)] = io.read_image(path)
    return out


def test_same_seed_gives_bitwise_identical_frames_with_two_workers(tiny_run, tmp_path):
    generate(tmp_path, 2, TINY, workers=2, show_progress=False)
    first, second = _arrays(tiny_run), _arrays(tmp_path)
    assert first.keys() == second.keys() and len(first) == 12  # 6 images x 2 frames
    for name, image in first.items():
        assert np.array_equal(image, second[name]), f"{name} differs"
    for js in (tiny_run / "train").glob("*/0000_frame.json"):
        assert js.read_text() == (tmp_path / js.relative_to(tiny_run)).read_text()
    for obj in (tiny_run / "train").rglob("*.obj"):
        assert obj.read_bytes() == (tmp_path / obj.relative_to(tiny_run)).read_bytes()


def test_another_seed_gives_other_frames(tiny_run, tmp_path):
    import dataclasses

    generate(tmp_path, 1, dataclasses.replace(TINY, seed=TINY.seed + 1), show_progress=False)
    a = io.read_rgb(tiny_run / "train/00000/0000_color.png")
    b = io.read_rgb(tmp_path / "train/00000/0000_color.png")
    assert not np.array_equal(a, b)
