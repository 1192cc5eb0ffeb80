"""The realism report: statistics and the side-by-side picture, on the tiny run and the real D435 frames."""

from __future__ import annotations

import numpy as np

from aispo.data import io, open_dataset
from aispo.synth import realism


def test_statistics_and_figure(tiny_run, shared_dir, tmp_path):
    synthetic = list(open_dataset(tiny_run, format="synthetic", split="train"))
    real = list(open_dataset(shared_dir / "realdata" / "cleargrasp-real-d435", format="cleargrasp"))
    stats = realism.dataset_statistics(synthetic)
    assert stats["frames"] == 2 and stats["depthless_frames"] == []
    pooled = stats["pooled"]["transparent"]
    assert pooled["n_pixels"] > 0 and 0 <= pooled["missing_fraction"] <= 1
    assert set(stats["by_distance"]) == {"transparent", "specular", "diffuse", "background"}
    real_stats = realism.dataset_statistics(real)
    # the two real D435 frames lose 22 % and 45 % of their clear-plastic pixels (pooled: 41 %)
    assert 0.2 < real_stats["pooled"]["transparent"]["missing_fraction"] < 0.6
    assert real_stats["depthless_frames"] == []
    blank = real[0]
    blank.raw_depth[:] = 0  # the sensor returned nothing
    assert len(realism.dataset_statistics([blank, real[1]])["depthless_frames"]) == 1
    path = tmp_path / "fig.png"
    realism.figure(realism.pick_examples(synthetic, 1), real, path, height=64)
    image = io.read_rgb(path)
    assert image.shape[0] > 3 * 64 and image.shape[1] >= 4 * 64 and image.std() > 10
    assert np.array_equal(realism.frame_row(real[0], 32).shape[:1], [32])
