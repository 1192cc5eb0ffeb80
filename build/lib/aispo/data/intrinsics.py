"""Camera intrinsics: building, rescaling and reading them from the files cameras and datasets ship.

Convention: pixel centres sit at integer coordinates, so the image spans [-0.5, W - 0.5] and its centre is
((W - 1) / 2, (H - 1) / 2). A resize by s maps x to (x + 0.5) * s - 0.5, which is what cv2.resize does; a
horizontal flip maps x to W - 1 - x. Every K here is (3, 3) float64 at the resolution it names.
"""

from __future__ import annotations

import contextlib
import math
import re
from pathlib import Path

import numpy as np
import yaml

from .io import FileFormatError

Size = tuple[int, int]  # (H, W)


def intrinsics_matrix(fx: float, fy: float, cx: float, cy: float) -> np.ndarray:
    """(3, 3) float64 pinhole matrix."""
    return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]], dtype=np.float64)


def centred_intrinsics(fx: float, fy: float, size: Size) -> np.ndarray:
    """K with the principal point at the image centre ((W - 1) / 2, (H - 1) / 2) for size (H, W)."""
    h, w = size
    return intrinsics_matrix(fx, fy, (w - 1) / 2.0, (h - 1) / 2.0)


def intrinsics_from_fov(fov_x: float, fov_y: float, size: Size) -> np.ndarray:
    """K from full fields of view in radians (ClearGrasp synthetic JSON), principal point centred."""
    h, w = size
    if not (0 < fov_x < math.pi and 0 < fov_y < math.pi):
        raise ValueError(f"field of view must be in (0, pi) radians, got x={fov_x}, y={fov_y}")
    return centred_intrinsics(w / 2.0 / math.tan(fov_x / 2.0), h / 2.0 / math.tan(fov_y / 2.0), size)


def scale_intrinsics(K: np.ndarray, from_size: Size, to_size: Size) -> np.ndarray:
    """K of an image of size `from_size` (H, W) after resizing it to `to_size` (H, W)."""
    sy = to_size[0] / from_size[0]
    sx = to_size[1] / from_size[1]
    out = np.array(K, dtype=np.float64, copy=True)
    out[0, 0] *= sx
    out[0, 1] *= sx
    out[1, 1] *= sy
    out[0, 2] = (K[0, 2] + 0.5) * sx - 0.5
    out[1, 2] = (K[1, 2] + 0.5) * sy - 0.5
    return out


def crop_intrinsics(K: np.ndarray, top: int, left: int) -> np.ndarray:
    """K after cutting `top` rows and `left` columns off the image."""
    out = np.array(K, dtype=np.float64, copy=True)
    out[0, 2] -= left
    out[1, 2] -= top
    return out


def flip_intrinsics(K: np.ndarray, width: int) -> np.ndarray:
    """K after a horizontal flip of an image `width` pixels wide: cx' = W - 1 - cx."""
    out = np.array(K, dtype=np.float64, copy=True)
    out[0, 2] = width - 1 - K[0, 2]
    return out


def read_cleargrasp_yaml(path: str | Path) -> tuple[np.ndarray, Size]:
    """ClearGrasp `camera_intrinsics.yaml` (keys fx, fy, cx, cy, xres, yres) -> (K, (H, W))."""
    path = Path(path)
    data = _load_yaml(path)
    missing = [k for k in ("fx", "fy", "cx", "cy", "xres", "yres") if k not in data]
    if missing:
        raise FileFormatError(f"{path}: camera intrinsics lack the key(s) {missing}")
    K = intrinsics_matrix(*(float(data[k]) for k in ("fx", "fy", "cx", "cy")))
    return check_intrinsics(K, (int(data["yres"]), int(data["xres"])), path)


def read_opencv_yaml(path: str | Path, node: str = "camera") -> tuple[np.ndarray, Size | None]:
    """An OpenCV FileStorage file holding `K` (and optionally `width`, `height`) under `node` or at the top."""
    import cv2  # io set OPENCV_IO_ENABLE_OPENEXR before the first import

    path = Path(path)
    _require_file(path)
    try:
        storage = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    except (cv2.error, SystemError) as err:
        detail = str(err).strip().splitlines()[-1] if str(err).strip() else type(err).__name__
        raise FileFormatError(f"{path}: neither plain YAML with fx, fy, cx, cy (or ROS camera_info) nor an OpenCV "
                              f"FileStorage file ({detail})") from None
    try:
        if not storage.isOpened():
            raise FileFormatError(f"{path}: not an OpenCV FileStorage file")
        root = storage.getNode(node) if not storage.getNode(node).empty() else storage.root()
        for name in ("K", "camera_matrix", "cameraMatrix"):
            matrix = root.getNode(name)
            if not matrix.empty() and matrix.isMap():
                K = matrix.mat()
                break
        else:
            raise FileFormatError(f"{path}: no K / camera_matrix matrix found (looked under '{node}' and the top)")
        size = None
        if not root.getNode("width").empty() and not root.getNode("height").empty():
            size = (int(root.getNode("height").real()), int(root.getNode("width").real()))
    finally:
        storage.release()
    if K is None or K.shape != (3, 3):
        raise FileFormatError(f"{path}: camera matrix must be 3x3, got {None if K is None else K.shape}")
    return check_intrinsics(K.astype(np.float64), size, path)


_RS_BLOCK = re.compile(r'Intrinsic of "(?P<stream>[^"]+)"\s*/\s*(?P<w>\d+)x(?P<h>\d+)')
_RS_FIELD = re.compile(r"^\s*(PPX|PPY|Fx|Fy)\s*:\s*([-+0-9.eE]+)", re.MULTILINE)


def read_realsense_txt(path: str | Path, stream: str, size: Size) -> np.ndarray:
    """K of one stream ("Color", "Depth", "Infrared 1", ...) at size (H, W) from the text that
    `rs-enumerate-devices -c` prints (blocks 'Intrinsic of "Color" / 640x360 / {...}' with PPX, PPY, Fx, Fy)."""
    path = Path(path)
    text = _read_text(path)
    blocks = list(_RS_BLOCK.finditer(text))
    found = []
    for i, block in enumerate(blocks):
        found.append(f'{block["stream"]} {block["w"]}x{block["h"]}')
        if block["stream"] != stream or (int(block["h"]), int(block["w"])) != tuple(size):
            continue
        end = blocks[i + 1].start() if i + 1 < len(blocks) else len(text)
        fields = dict(_RS_FIELD.findall(text[block.end():end]))
        if len(fields) != 4:
            raise FileFormatError(f"{path}: intrinsics block {found[-1]} lacks PPX/PPY/Fx/Fy")
        K = intrinsics_matrix(float(fields["Fx"]), float(fields["Fy"]), float(fields["PPX"]), float(fields["PPY"]))
        return check_intrinsics(K, tuple(size), path)[0]
    raise FileFormatError(f"{path}: no intrinsics for stream '{stream}' at {size[1]}x{size[0]}; "
                          f"found {len(found)} blocks, e.g. {found[:4]}")


def read_npy_intrinsics(path: str | Path) -> np.ndarray:
    """A (3, 3) matrix saved with numpy (TransCG `camIntrinsics-*.npy`); never unpickles."""
    path = Path(path)
    _require_file(path)
    try:
        K = np.load(path, allow_pickle=False)
    except (ValueError, OSError) as err:
        raise FileFormatError(f"{path}: cannot read intrinsics: {err}") from None
    if K.shape != (3, 3):
        raise FileFormatError(f"{path}: intrinsics must be a 3x3 matrix, got shape {K.shape}")
    return check_intrinsics(K.astype(np.float64), None, path)[0]


def check_intrinsics(K: np.ndarray, size: Size | None, path: Path | str) -> tuple[np.ndarray, Size | None]:
    """Reject a K that cannot describe a camera, e.g. a focal length of 0 or a principal point off the image."""
    if not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0 or abs(K[2, 2] - 1.0) > 1e-6:
        raise FileFormatError(f"{path}: implausible intrinsics {K.tolist()} (need fx, fy > 0 and K[2, 2] = 1)")
    if size is not None:
        h, w = size
        if h <= 0 or w <= 0 or not (0 <= K[0, 2] <= w and 0 <= K[1, 2] <= h):
            raise FileFormatError(f"{path}: principal point ({K[0, 2]}, {K[1, 2]}) is outside the {w}x{h} image")
    return K, size


def _require_file(path: Path) -> None:
    if path.is_dir():
        raise FileFormatError(f"{path}: is a folder, expected an intrinsics file")
    if not path.is_file():
        raise FileNotFoundError(f"intrinsics file not found: {path}")


def _read_text(path: Path) -> str:
    _require_file(path)
    try:
        return path.read_text(encoding="utf-8", errors="replace")
    except OSError as err:
        raise FileFormatError(f"{path}: cannot read: {err}") from None


def _load_yaml(path: Path) -> dict:
    try:
        data = yaml.safe_load(_read_text(path))
    except yaml.YAMLError as err:
        raise FileFormatError(f"{path}: not valid YAML: {err}") from None
    if not isinstance(data, dict):
        raise FileFormatError(f"{path}: expected a YAML mapping, got {type(data).__name__}")
    return data


def read_intrinsics(path: str | Path, image_size: Size) -> np.ndarray:
    """K at `image_size` (H, W) from any intrinsics file a user may have: ClearGrasp YAML (fx, fy, cx, cy,
    xres, yres), OpenCV FileStorage YAML/XML (K or camera_matrix), `rs-enumerate-devices -c` text (the Color
    stream), a 3x3 `.npy`, or JSON ({"fx", "fy", "cx", "cy"[, "width", "height"]} or {"K": 3x3}).

    A file for another resolution of the same aspect ratio is rescaled; another aspect ratio is an error.
    """
    path = Path(path)
    _require_file(path)
    if path.stat().st_size == 0:
        raise FileFormatError(f"{path}: the intrinsics file is empty (0 bytes)")
    suffix = path.suffix.lower()
    size: Size | None = None
    if suffix == ".npy":
        K = read_npy_intrinsics(path)
    elif suffix == ".txt":
        K, size = read_realsense_txt(path, "Color", image_size), tuple(image_size)
    elif suffix == ".json":
        K, size = _read_json_intrinsics(path)
    elif suffix in (".yaml", ".yml", ".xml"):
        data = None
        with contextlib.suppress(FileFormatError):  # OpenCV FileStorage YAML (!!opencv-matrix) is not plain YAML
            data = _load_yaml(path)
        pinhole = {"fx", "fy", "cx", "cy"}
        if data is not None and pinhole & set(data):
            missing = sorted(pinhole - set(data))
            if missing:
                raise FileFormatError(f"{path}: camera intrinsics lack the key(s) {missing}")
            K, size = read_cleargrasp_yaml(path) if {"xres", "yres"} <= set(data) else _read_pinhole(path, data)
        elif data is not None and _is_ros_camera_info(data):
            K, size = read_ros_camera_info(path, data)
        else:
            K, size = read_opencv_yaml(path)
    else:
        raise FileFormatError(f"{path}: unknown intrinsics format '{suffix}' (use .yaml, .yml, .xml, .txt, "
                              f".npy or .json)")
    if size is not None and tuple(size) != tuple(image_size):
        (h0, w0), (h1, w1) = size, image_size
        if abs(w0 / h0 - w1 / h1) > 0.01:
            raise FileFormatError(f"{path}: intrinsics are for {w0}x{h0} but the image is {w1}x{h1} "
                                  f"(another aspect ratio: a cropped stream needs its own intrinsics)")
        K = scale_intrinsics(K, size, image_size)
    return check_for_image(K, image_size, path)


def check_for_image(K: np.ndarray, image_size: Size, path: Path | str) -> np.ndarray:
    """K must fit the frame it is used with: principal point inside the image, a field of view a camera has
    (10-170 degrees across). Catches intrinsics of another resolution that carry no image size."""
    h, w = image_size
    check_intrinsics(K, image_size, path)
    fov_x = math.degrees(2 * math.atan(w / (2 * K[0, 0])))
    fov_y = math.degrees(2 * math.atan(h / (2 * K[1, 1])))
    if not (10 <= fov_x <= 170 and 10 <= fov_y <= 170):
        raise FileFormatError(f"{path}: fx={K[0, 0]:.1f}, fy={K[1, 1]:.1f} give a {fov_x:.0f} x {fov_y:.0f} degree "
                              f"field of view on the {w}x{h} image; expected 10-170 (intrinsics of another "
                              f"resolution?)")
    if abs(K[0, 2] - (w - 1) / 2) > 0.25 * w or abs(K[1, 2] - (h - 1) / 2) > 0.25 * h:
        raise FileFormatError(f"{path}: principal point ({K[0, 2]:.1f}, {K[1, 2]:.1f}) is far from the centre of "
                              f"the {w}x{h} image (intrinsics of another resolution or crop?)")
    return K


def _read_pinhole(path: Path, data: dict) -> tuple[np.ndarray, Size | None]:
    """Plain YAML with fx, fy, cx, cy (and optionally width/height)."""
    try:
        K = intrinsics_matrix(*(float(data[k]) for k in ("fx", "fy", "cx", "cy")))
    except (TypeError, ValueError):
        raise FileFormatError(f"{path}: fx, fy, cx, cy must be numbers") from None
    size = (int(data["height"]), int(data["width"])) if "width" in data and "height" in data else None
    return check_intrinsics(K, size, path)


def _is_ros_camera_info(data: dict) -> bool:
    return "camera_matrix" in data or ("height" in data and ("K" in data or "k" in data))


def read_ros_camera_info(path: Path, data: dict) -> tuple[np.ndarray, Size | None]:
    """ROS `camera_info`: the calibration YAML (image_width, image_height, camera_matrix: {rows, cols, data})
    or the message as `rostopic echo` prints it (height, width, K or k: 9 numbers)."""
    if "camera_matrix" in data:
        matrix = data["camera_matrix"]
        values = matrix.get("data") if isinstance(matrix, dict) else None
        size_keys = ("image_height", "image_width")
    else:
        values = data.get("K", data.get("k"))
        size_keys = ("height", "width")
    try:
        K = np.asarray(values, dtype=np.float64).reshape(3, 3)
    except (TypeError, ValueError):
        raise FileFormatError(f"{path}: ROS camera_info: the camera matrix must be 9 numbers, got {values!r}") \
            from None
    size = (int(data[size_keys[0]]), int(data[size_keys[1]])) if all(k in data for k in size_keys) else None
    return check_intrinsics(K, size, path)


def _read_json_intrinsics(path: Path) -> tuple[np.ndarray, Size | None]:
    import json

    try:
        data = json.loads(_read_text(path))
    except json.JSONDecodeError as err:
        raise FileFormatError(f"{path}: not valid JSON: {err}") from None
    if not isinstance(data, dict):
        raise FileFormatError(f"{path}: expected a JSON object with fx, fy, cx, cy or a 3x3 'K'")
    if "K" in data:
        K = np.asarray(data["K"], dtype=np.float64)
        if K.shape != (3, 3):
            raise FileFormatError(f"{path}: 'K' must be 3x3, got shape {K.shape}")
    elif {"fx", "fy", "cx", "cy"} & set(data):
        missing = sorted({"fx", "fy", "cx", "cy"} - set(data))
        if missing:
            raise FileFormatError(f"{path}: camera intrinsics lack the key(s) {missing}")
        K = intrinsics_matrix(float(data["fx"]), float(data["fy"]), float(data["cx"]), float(data["cy"]))
    else:
        raise FileFormatError(f"{path}: expected keys fx, fy, cx, cy or a 3x3 'K'")
    size = (int(data["height"]), int(data["width"])) if "width" in data and "height" in data else None
    return check_intrinsics(K, size, path)
