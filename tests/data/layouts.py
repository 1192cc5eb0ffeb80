"""Writers of tiny frames in each dataset's exact on-disk layout (names, dtypes, scales, EXR vs PNG, metadata).

Every writer returns the values a correct loader must read back, in metres. The scene is the same each time:
a table at `TABLE_M` with three boxes, instance 1 transparent (raw depth missing), instance 2 diffuse
(raw = GT) and instance 3 specular (raw 3 cm too far).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

os.environ.setdefault("OPENCV_IO_ENABLE_OPENEXR", "1")

import cv2
import numpy as np

H, W = 18, 32
TABLE_M = 0.8
BOXES = {1: ((2, 8, 3, 10), 0.6), 2: ((9, 16, 12, 20), 0.7), 3: ((4, 12, 22, 29), 0.5)}  # id: (rows, cols), depth
MATERIAL = {1: "transparent", 2: "diffuse", 3: "specular"}
MATERIAL_CODE = {"raw": 0, "diffuse": 1, "transparent": 2, "specular": 3}
CLASS = {1: 1, 2: 4, 3: 6}  # DREDS classes: bottle, can, mug


def scene(h: int = H, w: int = W, seed: int = 0) -> dict[str, np.ndarray]:
    """rgb (H, W, 3) uint8, gt/raw (H, W) float32 m, instances (H, W) int32 for the three-box scene."""
    rng = np.random.default_rng(seed)
    gt = np.full((h, w), TABLE_M, np.float32)
    instances = np.zeros((h, w), np.int32)
    for inst, ((r0, r1, c0, c1), depth) in BOXES.items():
        gt[r0:r1, c0:c1] = depth
        instances[r0:r1, c0:c1] = inst
    raw = gt.copy()
    raw[instances == 1] = 0.0
    raw[instances == 3] += np.float32(0.03)
    rgb = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    return {"rgb": rgb, "gt": gt, "raw": raw, "instances": instances, "mask": np.isin(instances, [1, 3])}


def write_rgb(path: Path, rgb: np.ndarray) -> None:
    assert cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))


def write_exr(path: Path, image: np.ndarray, half: bool = False, channels: int = 3) -> None:
    """A float EXR; 3 equal channels like DREDS and ClearGrasp write depth."""
    data = np.repeat(image[..., None], channels, axis=2) if image.ndim == 2 and channels == 3 else image
    kind = cv2.IMWRITE_EXR_TYPE_HALF if half else cv2.IMWRITE_EXR_TYPE_FLOAT
    assert cv2.imwrite(str(path), data.astype(np.float32), [cv2.IMWRITE_EXR_TYPE, kind])


def write_dreds_mask(path: Path, instances: np.ndarray) -> None:
    """R = instance id / 255, background 1.0; G and B hold other values so a loader must pick R."""
    r = np.where(instances == 0, 1.0, instances / 255.0).astype(np.float32)
    g = np.full_like(r, 0.5)
    b = np.full_like(r, 0.25)
    assert cv2.imwrite(str(path), np.dstack([b, g, r]), [cv2.IMWRITE_EXR_TYPE, cv2.IMWRITE_EXR_TYPE_FLOAT])


def meta_lines(long: bool = False) -> str:
    lines = []
    for inst in BOXES:
        code = MATERIAL_CODE[MATERIAL[inst]]
        if long:
            lines.append(f"{inst} {CLASS[inst]} 02876657 obj{inst} 0.25 {code} 1 0 0 0 0.1 0.2 0.{inst}")
        else:
            lines.append(f"{inst} {CLASS[inst]} {code}")
    return "\n".join(lines) + "\n"


def write_dreds_frame(folder: Path, prefix: str = "0000", long_meta: bool = False, seed: int = 0,
                      size: tuple[int, int] = (H, W)) -> dict[str, np.ndarray]:
    folder.mkdir(parents=True, exist_ok=True)
    s = scene(*size, seed=seed)
    write_rgb(folder / f"{prefix}_color.png", s["rgb"])
    write_exr(folder / f"{prefix}_simDepthImage.exr", s["raw"])
    write_exr(folder / f"{prefix}_depth_120.exr", s["gt"])
    write_dreds_mask(folder / f"{prefix}_mask.exr", s["instances"])
    (folder / f"{prefix}_meta.txt").write_text(meta_lines(long_meta))
    return s


def write_std_frame(folder: Path, prefix: str = "0000", gt_name: str = "_gt_depth.exr",
                    with_meta: bool = True) -> dict[str, np.ndarray]:
    folder.mkdir(parents=True, exist_ok=True)
    s = scene()
    write_rgb(folder / f"{prefix}_color.png", s["rgb"])
    write_exr(folder / f"{prefix}_depth_415.exr", s["raw"])
    write_exr(folder / f"{prefix}{gt_name}", s["gt"])
    labels = np.where(s["instances"] == 0, 255, s["instances"]).astype(np.uint8)
    assert cv2.imwrite(str(folder / f"{prefix}_mask.png"), labels)
    if with_meta:
        (folder / f"{prefix}_meta.txt").write_text(meta_lines())
    return s


SYNTH_K = [[20.0, 0.0, 15.0], [0.0, 21.0, 8.0], [0.0, 0.0, 1.0]]


def synth_json(split: str = "train") -> dict:
    pose = np.eye(4)
    pose[:3, 3] = [0.1, -0.2, 0.6]
    instances = []
    for inst in BOXES:
        obj = np.eye(4)
        obj[:3, 3] = [0.01 * inst, 0.0, 0.0]
        instances.append({"id": inst, "material": MATERIAL[inst], "category": ["cup", "box", "can"][inst - 1],
                          "family": ["glassware", "diffuse", "metal"][inst - 1],
                          "mesh": f"0000_meshes/inst{inst:02d}.obj", "pose": obj.tolist(),
                          "params": {"height": 0.1 * inst}})
    return {"format": "aispo-synth", "version": 1, "K": SYNTH_K, "resolution": [H, W], "camera_pose": pose.tolist(),
            "baseline_m": 0.05, "seed": 7, "split": split, "instances": instances}


def write_synthetic_frame(root: Path, split: str = "train", scene_id: str = "00000", prefix: str = "0000",
                          with_ir: bool = True) -> dict:
    folder = root / split / scene_id
    s = write_dreds_frame(folder, prefix)
    meta = synth_json(split)
    (folder / f"{prefix}_frame.json").write_text(json.dumps(meta))
    (folder / f"{prefix}_meshes").mkdir(exist_ok=True)
    for inst in BOXES:
        (folder / f"{prefix}_meshes" / f"inst{inst:02d}.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    if with_ir:
        for side, value in (("l", 40), ("r", 90)):
            assert cv2.imwrite(str(folder / f"{prefix}_ir_{side}.png"), np.full((H, W), value, np.uint8))
    return {**s, "json": meta, "folder": folder}


TRANSCG_K = np.array([[910.0, 0.0, 640.0], [0.0, 912.0, 360.0], [0.0, 0.0, 1.0]])
TRANSCG_K_L515 = np.array([[600.0, 0.0, 639.5], [0.0, 601.0, 359.5], [0.0, 0.0, 1.0]])


def write_transcg(root: Path) -> dict:
    """data/ with scene1 (train: perspective 0 for both cameras) and scene2 (test: perspective 3, D435)."""
    data = root / "data"
    (data / "camera_intrinsics").mkdir(parents=True)
    np.save(data / "camera_intrinsics" / "1-camIntrinsics-D435.npy", TRANSCG_K)
    np.save(data / "camera_intrinsics" / "2-camIntrinsics-L515.npy", TRANSCG_K_L515)
    (data / "metadata.json").write_text(json.dumps({"total_scenes": 2, "perspective_num": 240, "train": [1],
                                                    "test": [2]}))
    s = scene()
    views = {1: {"D435": [0], "L515": [0]}, 2: {"D435": [3], "L515": []}}
    for scene_id, lists in views.items():
        (data / f"scene{scene_id}").mkdir()
        (data / f"scene{scene_id}" / "metadata.json").write_text(json.dumps({
            "D435_valid_perspective_list": lists["D435"], "L515_valid_perspective_list": lists["L515"],
            "type": "cluttered", "split": "train" if scene_id == 1 else "test"}))
        for camera, units in (("D435", 1000.0), ("L515", 4000.0)):
            index = 1 if camera == "D435" else 2
            for pid in lists[camera]:
                folder = data / f"scene{scene_id}" / str(pid)
                folder.mkdir(exist_ok=True)
                write_rgb(folder / f"rgb{index}.png", s["rgb"])
                assert cv2.imwrite(str(folder / f"depth{index}.png"), np.rint(s["raw"] * units).astype(np.uint16))
                assert cv2.imwrite(str(folder / f"depth{index}-gt.png"), np.rint(s["gt"] * units).astype(np.uint16))
                assert cv2.imwrite(str(folder / f"depth{index}-gt-mask.png"), s["mask"].astype(np.uint8))
    return {**s, "data": data}


def write_cleargrasp_real(folder: Path, prefix: str = "000000001") -> dict:
    """One real frame: half-float EXRs like the originals, GT with a NaN hole, yaml intrinsics."""
    folder.mkdir(parents=True, exist_ok=True)
    s = scene()
    gt = s["gt"].copy()
    gt[0, 0] = np.nan
    write_rgb(folder / f"{prefix}-transparent-rgb-img.jpg", s["rgb"])
    write_exr(folder / f"{prefix}-transparent-depth-img.exr", s["raw"], half=True)
    write_exr(folder / f"{prefix}-opaque-depth-img.exr", gt, half=True)
    assert cv2.imwrite(str(folder / f"{prefix}-mask.png"), np.where(s["instances"] == 1, 255, 0).astype(np.uint8))
    (folder / "camera_intrinsics.yaml").write_text(
        f"camera_name: 'D435'\nxres: {W}\nyres: {H}\nfx: 23\nfy: 24\ncx: 16\ncy: 9\n")
    expected_gt = s["gt"].copy()
    expected_gt[0, 0] = 0.0
    return {**s, "gt": expected_gt, "mask": s["instances"] == 1}


def write_cleargrasp_synthetic(folder: Path, prefix: str = "000000000") -> dict:
    s = scene()
    for sub in ("rgb-imgs", "depth-imgs-rectified", "segmentation-masks", "json-files"):
        (folder / sub).mkdir(parents=True, exist_ok=True)
    write_rgb(folder / "rgb-imgs" / f"{prefix}-rgb.jpg", s["rgb"])
    write_exr(folder / "depth-imgs-rectified" / f"{prefix}-depth-rectified.exr", s["gt"])
    mask = s["instances"] == 1
    assert cv2.imwrite(str(folder / "segmentation-masks" / f"{prefix}-segmentation-mask.png"),
                       (mask * 255).astype(np.uint8))
    camera = {"field_of_view": {"x_axis_rads": 1.2, "y_axis_rads": 0.75},
              "world_pose": {"matrix_4x4": np.eye(4).tolist()}}
    (folder / "json-files" / f"{prefix}-masks.json").write_text(json.dumps({"camera": camera}))
    raw = s["gt"].copy()
    raw[mask] = 0.0
    return {**s, "raw": raw, "mask": mask}


CLEARPOSE_K = np.array([[601.3, 0.0, 334.7], [0.0, 601.5, 248.1], [0.0, 0.0, 1.0]])


def write_clearpose(root: Path) -> dict:
    """set1/scene1 with frames 000000 and 000001 (object ids 5 and 17), uint16 mm depth, metadata.mat."""
    from scipy.io import savemat

    folder = root / "set1" / "scene1"
    folder.mkdir(parents=True)
    s = scene()
    label = np.where(s["instances"] == 1, 5, np.where(s["instances"] == 3, 17, 0)).astype(np.uint8)
    metadata = {}
    for frame_id in ("000000", "000001"):
        write_rgb(folder / f"{frame_id}-color.png", s["rgb"])
        assert cv2.imwrite(str(folder / f"{frame_id}-depth.png"), np.rint(s["raw"] * 1000).astype(np.uint16))
        assert cv2.imwrite(str(folder / f"{frame_id}-depth_true.png"), np.rint(s["gt"] * 1000).astype(np.uint16))
        assert cv2.imwrite(str(folder / f"{frame_id}-label.png"), label)
        poses = np.zeros((3, 4, 2))
        poses[:, :3, 0] = np.eye(3)
        poses[:, :3, 1] = np.eye(3)
        poses[:, 3, 1] = [0.0, 0.1, 0.5]
        metadata[frame_id] = {"cls_indexes": np.array([5, 17]), "camera_intrinsics": CLEARPOSE_K,
                              "factor_depth": np.array([[1000]]), "poses": poses}
    savemat(folder / "metadata.mat", metadata)
    return {**s, "label": label.astype(np.int32), "mask": label > 0}


def three_objects_on_a_table(materials: tuple[str, str, str]):
    """A 120 x 160 `Frame` in memory (not on disk): a table at 0.8 m and three boxes, ids 1-3 with `materials`
    (0.7, 0.65 and 0.75 m away), raw depth equal to the ground truth everywhere; tests punch their own holes. The
    mask marks the transparent and specular boxes."""
    from aispo.data.record import Frame

    h, w = 120, 160
    gt = np.full((h, w), TABLE_M, np.float32)
    instances = np.zeros((h, w), np.int32)
    instances[20:70, 10:50], gt[20:70, 10:50] = 1, 0.7
    instances[30:90, 60:110], gt[30:90, 60:110] = 2, 0.65
    instances[80:110, 120:150], gt[80:110, 120:150] = 3, 0.75
    material = dict(zip((1, 2, 3), materials))
    glossy = [i for i, m in material.items() if m in ("transparent", "specular")]
    return Frame(rgb=np.zeros((h, w, 3), np.uint8), raw_depth=gt.copy(), gt_depth=gt,
                 mask=np.isin(instances, glossy), K=np.array([[100.0, 0, 79.5], [0, 100.0, 59.5], [0, 0, 1]]),
                 instances=instances, material=material)
