"""A small real frame on disk (ClearGrasp D435 080 at a quarter of its size) and bad variants of its files."""

from __future__ import annotations

import json
import os
from pathlib import Path

import cv2
import numpy as np
import pytest

from aispo.data import open_dataset

REAL = Path(__file__).resolve().parents[1] / "testdata" / "cleargrasp-real-d435"
H, W = 180, 320  # the real 1280 x 720 frame, a quarter of each side: quick to read, the same aspect


@pytest.fixture(scope="session")
def files(tmp_path_factory) -> dict[str, Path]:
    """A valid frame on disk (RGB, 16-bit mm depth, mask, intrinsics) plus the bad variants."""
    root = tmp_path_factory.mktemp("catalogue")
    frame = open_dataset(REAL, format="cleargrasp")[0]
    rgb = cv2.resize(frame.rgb, (W, H), interpolation=cv2.INTER_AREA)
    depth = cv2.resize(frame.raw_depth, (W, H), interpolation=cv2.INTER_NEAREST)
    mask = cv2.resize(frame.mask.astype(np.uint8) * 255, (W, H), interpolation=cv2.INTER_NEAREST)
    K = frame.K.copy()
    K[:2] /= 4
    f = {}

    def put(name: str, writer) -> Path:
        f[name] = root / name
        writer(f[name])
        return f[name]

    put("rgb.png", lambda p: cv2.imwrite(str(p), rgb[..., ::-1]))
    put("rgb.jpg", lambda p: cv2.imwrite(str(p), rgb[..., ::-1]))
    put("depth.png", lambda p: cv2.imwrite(str(p), np.round(depth * 1000).astype(np.uint16)))
    put("mask.png", lambda p: cv2.imwrite(str(p), mask))
    put("K.json", lambda p: p.write_text(json.dumps({"fx": K[0, 0], "fy": K[1, 1], "cx": K[0, 2], "cy": K[1, 2],
                                                     "width": W, "height": H})))
    exr = [cv2.IMWRITE_EXR_TYPE, cv2.IMWRITE_EXR_TYPE_FLOAT]
    put("depth_m.png", lambda p: cv2.imwrite(str(p), np.round(depth).astype(np.uint16)))
    put("depth_cm.png", lambda p: cv2.imwrite(str(p), np.round(depth * 100).astype(np.uint16)))
    put("depth_8bit.png", lambda p: cv2.imwrite(str(p), np.round(depth * 100).astype(np.uint8)))
    put("depth_mm.exr", lambda p: cv2.imwrite(str(p), (depth * 1000).astype(np.float32), exr))
    put("depth_m.exr", lambda p: cv2.imwrite(str(p), depth.astype(np.float32), exr))
    put("depth_mm.npy", lambda p: np.save(p, depth * 1000))
    put("depth_m.npy", lambda p: np.save(p, depth.astype(np.float32)))
    put("depth_zero.png", lambda p: cv2.imwrite(str(p), np.zeros((H, W), np.uint16)))
    put("depth_nan.exr", lambda p: cv2.imwrite(str(p), np.full((H, W), np.nan, np.float32), exr))
    put("depth_negative.npy", lambda p: np.save(p, -depth - 0.1))
    put("depth_some_negative.npy", lambda p: np.save(p, np.where(mask > 0, -0.5, depth).astype(np.float32)))
    put("depth_colour.png", lambda p: cv2.imwrite(str(p), rgb))
    put("depth_3d.npy", lambda p: np.save(p, np.stack([depth, depth * 2], -1)))
    put("depth_object.npy", lambda p: p.write_bytes(b"\x93NUMPY\x01\x00v\x00{'descr': '|O', 'fortran_order': "
                                                    b"False, 'shape': (2,), }" + b" " * 60 + b"\n" + b"\x80" * 16))
    put("depth_small.png", lambda p: cv2.imwrite(str(p), np.round(depth[:90, :160] * 1000).astype(np.uint16)))
    put("depth.txt", lambda p: p.write_text("1 2 3"))
    put("empty.png", lambda p: p.write_bytes(b""))
    put("garbage.png", lambda p: p.write_bytes(os.urandom(2000)))
    put("truncated.png", lambda p: p.write_bytes(f["depth.png"].read_bytes()[:300]))
    put("truncated.jpg", lambda p: p.write_bytes(f["rgb.jpg"].read_bytes()[: len(f["rgb.jpg"].read_bytes()) // 3]))
    put("garbage.jpg", lambda p: p.write_bytes(b"\xff\xd8" + os.urandom(3000)))
    put("rgb.exr", lambda p: cv2.imwrite(str(p), rgb.astype(np.float32), exr))
    put("mask_empty.png", lambda p: cv2.imwrite(str(p), np.zeros((H, W), np.uint8)))
    put("mask_small.png", lambda p: cv2.imwrite(str(p), mask[:90, :160]))
    put("mask_nan.npy", lambda p: np.save(p, np.where(mask > 0, np.nan, 0.0)))
    put("mask_4d.npy", lambda p: np.zeros((1, 1, H, W)).tofile(p) or np.save(p, np.zeros((1, 1, H, W))))
    put("K_no_cx.yaml", lambda p: p.write_text(f"fx: {K[0, 0]}\nfy: {K[1, 1]}\ncy: {K[1, 2]}\n"))
    put("K_empty.yaml", lambda p: p.write_text(""))
    put("K_garbage.yaml", lambda p: p.write_text("::: [[[ not yaml\n\t- }"))
    put("K_off_image.json", lambda p: p.write_text(json.dumps({"fx": 230.0, "fy": 230.0, "cx": 640.0,
                                                                "cy": 360.0})))
    put("K_wide.json", lambda p: p.write_text(json.dumps({"fx": 5.0, "fy": 5.0, "cx": 160.0, "cy": 90.0})))
    put("K_2x2.json", lambda p: p.write_text(json.dumps({"K": [[1, 0], [0, 1]]})))
    put("K_2x2.npy", lambda p: np.save(p, np.eye(2)))
    put("K_other_res.npy", lambda p: np.save(p, frame.K))  # the 1280 x 720 matrix for the 320 x 180 frame
    put("K.ini", lambda p: p.write_text("fx=1"))
    put("K_no_fy.json", lambda p: p.write_text(json.dumps({"fx": 230.0, "cx": 160.0, "cy": 90.0})))
    put("K_list.json", lambda p: p.write_text("[1, 2, 3]"))
    put("K_other_aspect.json", lambda p: p.write_text(json.dumps({"fx": 230.0, "fy": 230.0, "cx": 160.0,
                                                                   "cy": 120.0, "width": 320, "height": 240})))
    put("a_file", lambda p: p.write_text("not a folder"))
    (root / "a_folder").mkdir()
    f["a_folder"] = root / "a_folder"
    (root / "busy").mkdir()
    (root / "busy" / "holiday.jpg").write_bytes(b"mine")
    f["busy"] = root / "busy"
    return f


