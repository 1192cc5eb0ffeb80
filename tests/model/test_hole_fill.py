"""Push-pull hole fill: measured pixels kept, holes filled smoothly, shapes checked, gradients."""

from __future__ import annotations

import pytest
import torch

from aispo.model.hole_fill import push_pull_fill


def _plane(h=60, w=80):
    y, x = torch.meshgrid(torch.arange(h, dtype=torch.float32), torch.arange(w, dtype=torch.float32),
                          indexing="ij")
    return (0.6 + 0.004 * x + 0.002 * y)[None, None]


def test_measured_pixels_keep_their_value_and_a_hole_in_a_plane_is_filled_close_to_it():
    depth = _plane()
    known = torch.ones_like(depth, dtype=torch.bool)
    known[..., 20:35, 30:50] = False
    filled = push_pull_fill(torch.where(known, depth, torch.zeros_like(depth)), known)
    assert torch.equal(filled[known], depth[known])
    error = (filled - depth).abs()[~known]
    assert float(error.max()) < 0.02  # the hole spans 8 cm of depth change; the fill misses it by < 2 cm
    assert float(error.mean()) < 0.01


def test_no_known_pixel_gives_zero_and_one_known_pixel_fills_everything():
    depth = torch.zeros(2, 1, 17, 23)
    known = torch.zeros_like(depth, dtype=torch.bool)
    depth[1, 0, 5, 7], known[1, 0, 5, 7] = 0.8, True
    filled = push_pull_fill(depth, known)
    assert torch.all(filled[0] == 0)
    assert torch.allclose(filled[1], torch.full_like(filled[1], 0.8))


def test_shapes_are_checked():
    with pytest.raises(ValueError, match=r"\(B, 1, H, W\)"):
        push_pull_fill(torch.zeros(1, 2, 8, 8), torch.zeros(1, 2, 8, 8, dtype=torch.bool))
    with pytest.raises(ValueError, match="of one shape"):
        push_pull_fill(torch.zeros(1, 1, 8, 8), torch.zeros(1, 1, 8, 9, dtype=torch.bool))


def test_gradient_reaches_the_known_pixels_only_through_the_fill():
    depth = _plane(16, 16).requires_grad_(True)
    known = torch.ones(1, 1, 16, 16, dtype=torch.bool)
    known[..., 6:10, 6:10] = False
    filled = push_pull_fill(depth, known)
    filled[..., 8, 8].sum().backward()
    assert float(depth.grad[..., 8, 8].abs().sum()) == 0  # the hole's own (unknown) value is not used
    assert float(depth.grad[known].abs().sum()) > 0
