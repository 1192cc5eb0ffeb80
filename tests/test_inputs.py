"""Property-based tests of the boundary readers (`aispo.inputs`, `aispo.data.intrinsics`): what a user writes
in any accepted form comes back as the same metres, object pixels and K."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import cv2
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from aispo.data.intrinsics import read_intrinsics
from aispo.inputs import InputError, check_mask, read_depth, read_mask

SETTINGS = settings(max_examples=40, deadline=None)
sizes = st.tuples(st.integers(8, 40), st.integers(8, 40))


@SETTINGS
@given(size=sizes, seed=st.integers(0, 2**31 - 1), hole=st.floats(0.0, 0.8))
def test_millimetre_png_reads_back_as_metres(size, seed, hole):
    rng = np.random.default_rng(seed)
    mm = rng.integers(150, 9000, size).astype(np.uint16)
    mm[rng.uniform(size=size) < hole] = 0
    mm.flat[0] = 800  # at least one valid pixel
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "d.png"
        cv2.imwrite(str(path), mm)
        metres = read_depth(path)
        np.testing.assert_allclose(metres, mm.astype(np.float64) / 1000, rtol=0, atol=1e-6)
        np.save(Path(tmp) / "d.npy", metres)
        np.testing.assert_array_equal(read_depth(Path(tmp) / "d.npy"), metres)


@SETTINGS
@given(size=sizes, seed=st.integers(0, 2**31 - 1), unit=st.sampled_from(["mm", "cm", "m"]))
def test_a_depth_in_another_unit_is_refused_or_read_in_the_stated_unit(size, seed, unit):
    factor = {"mm": 1000.0, "cm": 100.0, "m": 1.0}[unit]
    metres = np.random.default_rng(seed).uniform(0.3, 1.5, size).astype(np.float32)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "d.npy"
        np.save(path, metres * factor)
        if unit != "m":
            try:
                read_depth(path)
                raise AssertionError("a float file holding mm/cm must be refused")
            except InputError as err:
                assert f"--depth-unit {unit}" in str(err)
        np.testing.assert_allclose(read_depth(path, unit=unit), metres, rtol=1e-5)


@SETTINGS
@given(mask=arrays(np.bool_, sizes), low=st.integers(0, 254), colour=st.integers(0, 2))
def test_any_two_level_mask_in_any_channel_marks_the_higher_level(mask, low, colour):
    if not mask.any():
        mask.flat[0] = True
    high = 255
    image = np.where(mask, high, low).astype(np.uint8)
    channels = np.zeros(mask.shape + (3,), np.uint8)
    channels[..., colour] = image
    if low > 0:  # the other channels carry the background level too, as a grey background would
        channels[..., :] = np.where(mask[..., None], channels, low)
    expected = mask if low < high else np.ones_like(mask)
    np.testing.assert_array_equal(check_mask(channels, mask.shape, "m"), expected)


@SETTINGS
@given(size=sizes, seed=st.integers(0, 2**31 - 1))
def test_soft_masks_threshold_at_one_half(size, seed):
    soft = np.random.default_rng(seed).uniform(0, 1, size).astype(np.float32)
    soft.flat[0] = 0.9
    np.testing.assert_array_equal(check_mask(soft, size, "m"), soft >= 0.5)


@SETTINGS
@given(w=st.integers(64, 1920), aspect=st.sampled_from([4 / 3, 16 / 9]), hfov=st.floats(40, 100),
       dx=st.floats(-0.05, 0.05), dy=st.floats(-0.05, 0.05), form=st.sampled_from(["json", "ros", "npy"]))
def test_intrinsics_in_every_form_read_back(w, aspect, hfov, dx, dy, form):
    h = max(8, round(w / aspect))
    fx = w / 2 / np.tan(np.radians(hfov) / 2)
    K = np.array([[fx, 0, (w - 1) / 2 + dx * w], [0, fx, (h - 1) / 2 + dy * h], [0, 0, 1]])
    with tempfile.TemporaryDirectory() as tmp:
        if form == "json":
            path = Path(tmp) / "k.json"
            path.write_text(json.dumps({"fx": K[0, 0], "fy": K[1, 1], "cx": K[0, 2], "cy": K[1, 2],
                                        "width": w, "height": h}))
        elif form == "ros":
            from aispo.outputs import camera_info_yaml

            path = Path(tmp) / "k.yaml"
            path.write_text(camera_info_yaml(K, (h, w)))
        else:
            path = Path(tmp) / "k.npy"
            np.save(path, K)
        np.testing.assert_allclose(read_intrinsics(path, (h, w)), K, rtol=1e-5, atol=1e-4)


@SETTINGS
@given(cx=st.floats(-500, 2000), w=st.integers(100, 1000))
def test_a_principal_point_off_the_image_is_always_refused(cx, w):
    h = w * 3 // 4
    if 0 <= cx <= w and abs(cx - (w - 1) / 2) <= 0.25 * w:
        return
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "k.json"
        path.write_text(json.dumps({"fx": float(w), "fy": float(w), "cx": cx, "cy": h / 2}))
        try:
            read_intrinsics(path, (h, w))
        except ValueError as err:
            assert "principal point" in str(err)
        else:
            raise AssertionError(f"cx={cx} accepted for a {w}-wide image")


def test_read_mask_of_a_png_equals_check_mask_of_its_array(tmp_path):
    mask = np.zeros((20, 30), np.uint8)
    mask[5:10, 5:12] = 255
    cv2.imwrite(str(tmp_path / "m.png"), mask)
    np.testing.assert_array_equal(read_mask(tmp_path / "m.png", (20, 30)), check_mask(mask, (20, 30), "m"))
