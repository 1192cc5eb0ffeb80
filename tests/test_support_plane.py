"""The support plane: found from measured depth with outliers, and capping only the objects that touch it."""

from __future__ import annotations

import numpy as np
import pytest

from aispo.support_plane import SupportPlane, bound_by_support_plane, fit_support_plane

H, W = 120, 160
TABLE = SupportPlane((0.0005, 0.004, 0.8), 1.0)  # 1/z affine in (u, v): a table seen from above, 0.78-1.25 m


def _disk(cy: int, cx: int, r: int) -> np.ndarray:
    v, u = np.mgrid[:H, :W]
    return (v - cy) ** 2 + (u - cx) ** 2 <= r * r


def test_the_plane_is_found_through_noise_and_outliers():
    rng = np.random.default_rng(0)
    raw = TABLE.depth((H, W)) * (1 + 0.002 * rng.standard_normal((H, W))).astype(np.float32)
    clutter = rng.random((H, W)) < 0.3
    raw[clutter] *= rng.uniform(0.6, 0.9, clutter.sum()).astype(np.float32)  # 30 % of pixels on other things
    raw[rng.random((H, W)) < 0.05] = 0  # and some missing
    plane = fit_support_plane(raw, np.zeros((H, W), bool))
    assert plane is not None and 0.6 < plane.inlier_share < 0.75
    np.testing.assert_allclose(plane.depth((H, W)), TABLE.depth((H, W)), rtol=2e-3)


def test_an_object_on_the_plane_is_capped_at_it_and_only_there():
    raw = TABLE.depth((H, W))
    glass = _disk(60, 80, 15)
    raw[glass] = 0  # the sensor lost the glass
    table = TABLE.depth((H, W))
    network = table.copy()
    network[glass] = table[glass] + np.where(np.mgrid[:H, :W][1][glass] < 80, 0.05, -0.05)  # half behind
    capped = bound_by_support_plane(network, raw, glass)
    behind = glass & (np.mgrid[:H, :W][1] < 80)
    np.testing.assert_allclose(capped[behind], table[behind], rtol=1e-5)
    np.testing.assert_array_equal(capped[glass & ~behind], network[glass & ~behind])  # in front: left alone
    np.testing.assert_array_equal(capped[~glass], network[~glass])


def test_an_object_that_does_not_touch_the_plane_is_left_alone():
    table = TABLE.depth((H, W))
    raw = table.copy()
    cup = _disk(60, 40, 10)
    floor = _disk(60, 40, 22) & ~cup
    raw[floor] = table[floor] * 1.4  # seen past the table's edge: its surroundings are far behind the plane
    raw[cup] = 0
    network = table.copy()
    network[cup] = table[cup] * 1.35  # behind the table's plane, and right to be
    capped = bound_by_support_plane(network, raw, cup)
    np.testing.assert_array_equal(capped, network)


def test_without_a_plane_nothing_changes_and_wrong_shapes_are_named():
    raw = np.zeros((H, W), np.float32)
    raw[:3, :3] = 0.7  # nine measured pixels: no plane
    mask = _disk(60, 80, 15)
    assert fit_support_plane(raw, mask) is None
    network = np.full((H, W), 0.9, np.float32)
    np.testing.assert_array_equal(bound_by_support_plane(network, raw, mask), network)
    with pytest.raises(ValueError, match=r"mask: expected \(H, W\) = \(120, 160\)"):
        bound_by_support_plane(network, raw, mask[:-1])
    with pytest.raises(ValueError, match="raw_depth: expected"):
        fit_support_plane(raw[None], mask)


def test_an_object_beyond_the_planes_edge_is_left_alone_though_it_borders_the_plane():
    """A cup on the floor seen past the table's far edge: the table borders its lower outline (half its ring on
    the plane), the floor behind the table's extended plane the rest; capping it would pull it forward."""
    table = TABLE.depth((H, W))
    raw = table.copy()
    cup = _disk(40, 80, 10)
    around = _disk(40, 80, 22) & ~cup
    v = np.mgrid[:H, :W][0]
    raw[around & (v < 40)] = table[around & (v < 40)] * 1.3  # floor beyond the edge: behind the plane
    raw[cup] = 0
    network = table.copy()
    network[cup] = table[cup] * 1.25
    np.testing.assert_array_equal(bound_by_support_plane(network, raw, cup), network)
    assert not np.array_equal(bound_by_support_plane(network, raw, cup, max_behind=1.0), network)  # the check
