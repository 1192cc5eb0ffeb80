"""The preview: one panel per map at the requested height, the error panel only with ground truth, values drawn
from the maps (a depth panel's colours follow its depth), missing depth marked."""

from __future__ import annotations

import numpy as np

from aispo.visualize import colour_depth, depth_range, preview


def _frame(h=60, w=80):
    rgb = np.full((h, w, 3), 128, np.uint8)
    depth = np.tile(np.linspace(0.5, 1.5, w, dtype=np.float32), (h, 1))
    return rgb, depth


def test_height_and_panel_count_follow_the_inputs():
    rgb, depth = _frame()
    plain = preview(rgb, {"raw": depth, "completed": depth})
    assert plain.shape[0] == 360 and plain.dtype == np.uint8 and plain.shape[2] == 3
    full = preview(rgb, {"raw": depth, "completed": depth}, mask=depth > 1.2, gt=depth, changed=depth > 1.0)
    assert full.shape[0] == 360 and full.shape[1] > plain.shape[1] * 1.5  # gt, error, changed and mask panels
    assert preview(rgb, {"completed": depth}, height=200).shape[0] == 200


def test_a_depth_panel_is_coloured_by_its_depth_and_holes_are_magenta():
    rgb, depth = _frame(60, 80)
    holed = depth.copy()
    holed[:, :20] = 0  # the left quarter has no depth
    row = preview(rgb, {"completed": holed}, height=300).astype(int)[150]
    grey = np.flatnonzero(np.abs(row - 128).sum(axis=1) < 10)  # the RGB panel
    width = grey.max() - grey.min() + 1
    magenta = np.flatnonzero((row[:, 0] > 200) & (row[:, 1] < 60) & (row[:, 2] > 200))
    start = magenta.min()
    assert start > grey.max() and abs((magenta.max() - start + 1) - width / 4) <= 3
    colours = row[start + width // 4 + 2: start + width - 2]
    assert len({tuple(c) for c in colours}) > 20  # a ramp of colours where the depth ramps


def test_depth_range_uses_valid_pixels_of_every_map():
    a = np.zeros((10, 10), np.float32)
    a[:5] = 0.8
    lo, hi = depth_range(a, np.full((10, 10), 1.2, np.float32), None)
    assert 0.79 < lo < 0.81 and 1.19 < hi < 1.21
    assert depth_range(np.zeros((4, 4), np.float32)) == (0.0, 1.0)


def test_a_confidence_panel_is_drawn_dark_to_yellow():
    rgb, depth = _frame(60, 80)
    confidence = np.tile(np.linspace(0, 1, 80, dtype=np.float32), (60, 1))
    plain = preview(rgb, {"completed": depth}, height=300)
    image = preview(rgb, {"completed": depth}, confidence=confidence, height=300)
    assert image.shape[1] > plain.shape[1] * 1.3  # one more panel
    row = image.astype(int)[150]
    yellow = (row[:, 0] > 200) & (row[:, 1] > 200) & (row[:, 2] < 60)  # viridis at 1
    dark = (row[:, 0] < 90) & (row[:, 1] < 40) & (row[:, 2] > 70) & (row[:, 2] < 130)  # viridis at 0: dark purple
    assert yellow.any() and dark.any()
    assert np.flatnonzero(yellow).max() > np.flatnonzero(dark).max()  # the map's left (0) dark, its right (1) yellow


def test_a_grid_tile_colours_near_red_far_blue_and_holes_magenta():
    depth = np.array([[0.5, 1.0, 1.5, 0.0]], np.float32)
    tile = colour_depth(depth, 0.5, 1.5)
    assert tile.shape == (1, 4, 3) and tile.dtype == np.uint8
    near, far, hole = tile[0, 0].astype(int), tile[0, 2].astype(int), tile[0, 3]
    assert near[0] > near[2] + 50 and far[2] > far[0]  # turbo's ends: dark red near, dark purple-blue far
    assert hole.tolist() == [255, 0, 255]
