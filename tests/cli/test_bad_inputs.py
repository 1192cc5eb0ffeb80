"""`aispo complete` on a catalogue of bad inputs: one line on stderr naming the problem, exit status 2, no
traceback, and the output folder exactly as it was (here: a previous run's complete output set)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from aispo.cli import main

from .conftest import H, W


def _valid(files: dict[str, Path]) -> dict[str, str]:
    return {"--rgb": str(files["rgb.png"]), "--depth": str(files["depth.png"]), "--mask": str(files["mask.png"]),
            "--intrinsics": str(files["K.json"])}


CATALOGUE = [  # (what, argument overrides (None = drop the argument), extra flags, message fragment)
    ("depth missing", {"--depth": "nowhere.png"}, [], "no such file (the depth)"),
    ("depth is an empty folder", {"--depth": "a_folder"}, [], "a_folder: no depth files there"),
    ("depth empty file", {"--depth": "empty.png"}, [], "empty (0 bytes)"),
    ("depth garbage", {"--depth": "garbage.png"}, [], "cannot decode the depth image"),
    ("depth truncated png", {"--depth": "truncated.png"}, [], "cannot decode the depth image"),
    ("depth 8-bit", {"--depth": "depth_8bit.png"}, [], "8-bit depth"),
    ("uint16 holding metres", {"--depth": "depth_m.png"}, [], "look like m: state the unit with --depth-unit m"),
    ("uint16 holding cm", {"--depth": "depth_cm.png"}, [], "look like cm"),
    ("uint16 cm with scale 0.001", {"--depth": "depth_cm.png"}, ["--depth-scale", "0.001"], "look like cm"),
    ("float exr in mm", {"--depth": "depth_mm.exr"}, [], "look like mm"),
    ("npy in mm", {"--depth": "depth_mm.npy"}, [], "look like mm"),
    ("depth scale on a float exr", {"--depth": "depth_m.exr"}, ["--depth-scale", "0.001"],
     "--depth-scale applies to integer images only"),
    ("depth scale on a float npy", {"--depth": "depth_m.npy"}, ["--depth-scale", "0.001"],
     "--depth-scale applies to integer images only"),
    ("depth scale zero", {}, ["--depth-scale", "0"], "expected a positive number"),
    ("depth scale negative", {}, ["--depth-scale", "-1"], "expected a positive number"),
    ("depth scale nan", {}, ["--depth-scale", "nan"], "expected a positive number"),
    ("depth scale not a number", {}, ["--depth-scale", "mm"], "expected a number"),
    ("scale and unit", {}, ["--depth-scale", "0.001", "--depth-unit", "mm"], "give one of them"),
    ("unknown unit", {}, ["--depth-unit", "inch"], "invalid choice: 'inch'"),
    ("all-zero depth", {"--depth": "depth_zero.png"}, [], "no valid depth pixel"),
    ("all-NaN depth", {"--depth": "depth_nan.exr"}, [], "no valid depth pixel"),
    ("all-negative depth", {"--depth": "depth_negative.npy"}, [], "negative depth value(s)"),
    ("some negative depth", {"--depth": "depth_some_negative.npy"}, [], "negative depth value(s)"),
    ("colour image as depth", {"--depth": "depth_colour.png"}, [], "expected a single-channel depth image"),
    ("3-D depth array", {"--depth": "depth_3d.npy"}, [], "expected a single-channel depth image"),
    ("pickled npy", {"--depth": "depth_object.npy"}, [], "cannot read the depth array"),
    ("depth of another size", {"--depth": "depth_small.png"}, [], "depth_small.png is 160x90 but"),
    ("depth text file", {"--depth": "depth.txt"}, [], "unknown depth format '.txt'"),
    ("rgb missing", {"--rgb": "nowhere.png"}, [], "no such file (the colour image)"),
    ("rgb is an empty folder", {"--rgb": "a_folder"}, [], "a_folder: no colour image files there"),
    ("rgb glob matching nothing", {"--rgb": "nothing*.png"}, [], "no colour image files there"),
    ("rgb empty", {"--rgb": "empty.png"}, [], "empty (0 bytes)"),
    ("rgb garbage", {"--rgb": "garbage.png"}, [], "cannot decode the colour image"),
    ("rgb truncated jpeg", {"--rgb": "truncated.jpg"}, [], "JPEG is truncated or corrupt"),
    ("rgb garbage jpeg", {"--rgb": "garbage.jpg"}, [], "JPEG is truncated or corrupt"),
    ("rgb exr", {"--rgb": "rgb.exr"}, [], "unknown colour image format '.exr'"),
    ("mask missing", {"--mask": "nowhere.png"}, [], "no such file (the mask)"),
    ("mask is a folder", {"--mask": "a_folder"}, [], "is a folder; expected the mask file"),
    ("mask empty image", {"--mask": "mask_empty.png"}, [], "the mask marks no pixel"),
    ("mask empty file", {"--mask": "empty.png"}, [], "empty (0 bytes)"),
    ("mask garbage", {"--mask": "garbage.png"}, [], "cannot decode the mask"),
    ("mask of another size", {"--mask": "mask_small.png"}, [], "mask is 160x90 but the frame is 320x180"),
    ("mask with NaN", {"--mask": "mask_nan.npy"}, [], "mask holds NaN/inf"),
    ("mask 4-D", {"--mask": "mask_4d.npy"}, [], "expected an (H, W) mask"),
    ("intrinsics missing", {"--intrinsics": "nowhere.yaml"}, [], "intrinsics file not found"),
    ("intrinsics folder", {"--intrinsics": "a_folder"}, [], "is a folder, expected an intrinsics file"),
    ("yaml without cx", {"--intrinsics": "K_no_cx.yaml"}, [], "lack the key(s) ['cx']"),
    ("empty yaml", {"--intrinsics": "K_empty.yaml"}, [], "K_empty.yaml"),
    ("garbage yaml", {"--intrinsics": "K_garbage.yaml"}, [], "K_garbage.yaml"),
    ("principal point off the image", {"--intrinsics": "K_off_image.json"}, [], "principal point"),
    ("implausible field of view", {"--intrinsics": "K_wide.json"}, [], "field of view"),
    ("K 2x2 json", {"--intrinsics": "K_2x2.json"}, [], "'K' must be 3x3"),
    ("K 2x2 npy", {"--intrinsics": "K_2x2.npy"}, [], "must be a 3x3 matrix"),
    ("K of another resolution", {"--intrinsics": "K_other_res.npy"}, [], "principal point"),
    ("unknown intrinsics format", {"--intrinsics": "K.ini"}, [], "unknown intrinsics format '.ini'"),
    ("json without fy", {"--intrinsics": "K_no_fy.json"}, [], "lack the key(s) ['fy']"),
    ("json list", {"--intrinsics": "K_list.json"}, [], "expected a JSON object"),
    ("intrinsics of another aspect", {"--intrinsics": "K_other_aspect.json"}, [], "another aspect ratio"),
    ("checkpoint missing", {}, ["--checkpoint", "/nowhere/model"], "checkpoint folder not found"),
    ("checkpoint name misspelt", {}, ["--checkpoint", "aispo-tiny-synht"],
     "nor is it the name of a bundled model: aispo-small-synth, aispo-tiny-synth"),
    ("missing --depth", {"--depth": None}, [], "give --rgb and --depth (files, folders or globs), or --bag"),
    ("compile on ONNX Runtime", {}, ["--compile", "--backend", "onnxruntime"],
     "--compile runs PyTorch; it cannot be combined with --backend onnxruntime"),
    ("bf16 on ONNX Runtime", {}, ["--bf16", "--backend", "onnxruntime"],
     "--bf16 runs PyTorch; it cannot be combined with --backend onnxruntime"),
]


def _snapshot(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def previous(files, tmp_path_factory) -> Path:
    """An output folder holding a previous run's complete set."""
    out = tmp_path_factory.mktemp("previous") / "out"
    assert main(["complete", *sum(map(list, _valid(files).items()), []), "--out", str(out)]) == 0
    return out


def _run(argv: list[str], capsys) -> tuple[int, str]:
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse's own errors
        code = exit_.code
    return code, capsys.readouterr().err


@pytest.mark.parametrize(("what", "overrides", "extra", "message"), CATALOGUE, ids=[c[0] for c in CATALOGUE])
def test_bad_input_is_one_clear_line_and_touches_nothing(files, previous, capsys, what, overrides, extra, message):
    args = _valid(files)
    for key, value in overrides.items():
        if value is None:
            del args[key]
        else:
            args[key] = str(files.get(value, files["rgb.png"].parent / value))
    before = _snapshot(previous)
    code, err = _run(["complete", *sum(map(list, args.items()), []), *extra, "--out", str(previous)], capsys)
    assert code == 2, err
    assert message in err, err
    assert "Traceback" not in err
    assert len([line for line in err.splitlines() if "error" in line]) == 1
    assert _snapshot(previous) == before
    assert not [p for p in previous.parent.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize(("what", "out", "message"), [
    ("out is a file", "a_file", "is a file"),
    ("out holds other files", "busy", "the folder holds other files"),
    ("out below a file", "a_file/sub", "is not a folder"),
])
def test_bad_output_folder_is_refused_before_anything_runs(files, capsys, what, out, message):
    target = files["rgb.png"].parent / out
    code, err = _run(["complete", *sum(map(list, _valid(files).items()), []), "--out", str(target)], capsys)
    assert code == 2 and message in err and "Traceback" not in err
    assert (files["busy"] / "holiday.jpg").read_bytes() == b"mine"


def test_debug_shows_the_traceback(files, tmp_path):
    from aispo.inputs import InputError

    with pytest.raises(InputError, match="no such file"):
        main(["complete", "--debug", "--rgb", "nowhere.png", "--depth", str(files["depth.png"]),
              "--out", str(tmp_path / "o")])


@pytest.mark.parametrize(("what", "mask"), [
    ("red on black", lambda m: np.stack([np.zeros_like(m), np.zeros_like(m), m], -1)),  # BGR: object in R
    ("0/1", lambda m: (m > 0).astype(np.uint8)),
    ("background 1, objects 255", lambda m: np.where(m > 0, 255, 1).astype(np.uint8)),
    ("16-bit 0/65535", lambda m: (m > 0).astype(np.uint16) * 65535),
])
def test_every_kind_of_mask_gives_the_same_object(files, tmp_path, capsys, what, mask):
    from aispo.inputs import read_mask

    reference = read_mask(files["mask.png"], (H, W))
    path = tmp_path / "m.png"
    cv2.imwrite(str(path), mask(cv2.imread(str(files["mask.png"]), cv2.IMREAD_GRAYSCALE)))
    np.testing.assert_array_equal(read_mask(path, (H, W)), reference)


def test_soft_mask_is_thresholded_with_a_note_and_a_large_one_warned(files, tmp_path):
    from aispo.inputs import Notes, read_mask

    soft = np.where(cv2.imread(str(files["mask.png"]), cv2.IMREAD_GRAYSCALE) > 0, 0.5, 0.01).astype(np.float32)
    np.save(tmp_path / "soft.npy", soft)
    notes = Notes([])
    out = read_mask(tmp_path / "soft.npy", (H, W), notes)
    np.testing.assert_array_equal(out, soft >= 0.5)
    assert any("soft mask" in line and "thresholded at 0.5" in line for line in notes.lines)
    big = np.ones((H, W), np.uint8)
    big[:10] = 0
    np.save(tmp_path / "big.npy", big)
    notes = Notes([])
    read_mask(tmp_path / "big.npy", (H, W), notes)
    assert any("covers 94%" in line and "inverted" in line for line in notes.lines)


def test_sixteen_bit_rgb_is_scaled(files, tmp_path):
    from aispo.inputs import read_rgb

    rgb8 = read_rgb(files["rgb.png"])
    full = tmp_path / "rgb16.png"
    cv2.imwrite(str(full), rgb8[..., ::-1].astype(np.uint16) * 257)
    low = tmp_path / "rgb16_low.png"
    cv2.imwrite(str(low), rgb8[..., ::-1].astype(np.uint16))  # 16-bit file holding 0-255
    np.testing.assert_array_equal(read_rgb(full), rgb8)
    np.testing.assert_array_equal(read_rgb(low), rgb8)


def test_ros_camera_info_yaml_is_read(files, tmp_path):
    from aispo.data.intrinsics import read_intrinsics
    from aispo.outputs import camera_info_yaml

    K = np.array([[230.0, 0, 159.5], [0, 230.0, 89.5], [0, 0, 1]])
    path = tmp_path / "camera_info.yaml"
    path.write_text(camera_info_yaml(K, (H, W)))
    np.testing.assert_allclose(read_intrinsics(path, (H, W)), K)
    message = tmp_path / "message.yaml"  # `rostopic echo` form
    message.write_text(f"height: {H}\nwidth: {W}\nK: {K.ravel().tolist()}\n")
    np.testing.assert_allclose(read_intrinsics(message, (H, W)), K)


def test_a_folder_of_frames_is_completed_with_one_model_load(files, tmp_path, capsys):
    """Batch mode: globs paired in natural order, one output set per frame, a bad frame skipped and named."""
    frames = tmp_path / "frames"
    frames.mkdir()
    for i in (2, 10, 1):
        (frames / f"f{i}_color.png").write_bytes(files["rgb.png"].read_bytes())
        (frames / f"f{i}_depth.png").write_bytes(files["depth.png"].read_bytes())
    out = tmp_path / "batch"
    assert main(["complete", "--rgb", str(frames / "*_color.png"), "--depth", str(frames / "*_depth.png"),
                 "--intrinsics", str(files["K.json"]), "--out", str(out)]) == 0
    assert json.loads((out / "batch.json").read_text())["frames"] == ["f1_color", "f2_color", "f10_color"]
    assert all((out / f"f{i}_color" / "cloud.ply").is_file() for i in (1, 2, 10))
    (frames / "f2_depth.png").write_bytes(files["depth_cm.png"].read_bytes())
    assert main(["complete", "--rgb", str(frames / "*_color.png"), "--depth", str(frames / "*_depth.png"),
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "skipped f2_color" in err and "look like cm" in err
    record = json.loads((out / "batch.json").read_text())
    assert record["frames"] == ["f1_color", "f10_color"] and record["failed"][0]["frame"] == "f2_color"
    (frames / "extra_color.png").write_bytes(files["rgb.png"].read_bytes())
    assert main(["complete", "--rgb", str(frames / "*_color.png"), "--depth", str(frames / "*_depth.png"),
                 "--out", str(out)]) == 2
    assert "4 colour images, 3 depth files" in capsys.readouterr().err
