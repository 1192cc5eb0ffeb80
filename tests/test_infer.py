"""The completion API and the `aispo complete` command on a real shipped frame."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import torch

import aispo
from aispo.checkpoint import CheckpointError, save_model
from aispo.cli import main as cli
from aispo.config import load_config
from aispo.data.io import read_depth, read_mask, read_rgb
from aispo.geometry import read_ply
from aispo.infer import DepthCompleter
from aispo.segment import MaskPredictor

FRAME = "000000080"


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    """A real (untrained) tiny model saved the way training saves it: these tests check I/O, not accuracy."""
    torch.manual_seed(0)
    folder = tmp_path_factory.mktemp("ckpt") / "tiny"
    save_model(folder, aispo.create_model("tiny"), load_config("tiny"))
    return folder


@pytest.fixture()
def frame_files(testdata_dir):
    root = testdata_dir / "cleargrasp-real-d435"
    return {"rgb": root / f"{FRAME}-transparent-rgb-img.jpg", "depth": root / f"{FRAME}-transparent-depth-img.exr",
            "mask": root / f"{FRAME}-mask.png", "intrinsics": root / "camera_intrinsics.yaml"}


def test_api_output_is_at_input_resolution_and_keeps_measured_pixels(checkpoint, frame_files):
    completer = DepthCompleter.from_pretrained(checkpoint)
    rgb = read_rgb(frame_files["rgb"])
    raw = read_depth(frame_files["depth"])
    mask = np.zeros(raw.shape, bool)
    mask[300:400, 500:700] = True
    K = np.array([[921.0, 0, 642], [0, 921, 359], [0, 0, 1]])
    out = completer.complete(rgb, raw, mask, K=K)
    assert out.depth.shape == (720, 1280) and out.depth.dtype == np.float32
    keep = (raw > 0) & ~mask
    assert np.array_equal(out.depth[keep], raw[keep])
    assert (out.depth > 0).all() and np.isfinite(out.depth).all()
    # the point of pixel (u, v) is its depth back-projected through K
    v, u = 350, 600
    idx = np.flatnonzero((np.arange(720)[:, None] * 1280 + np.arange(1280)[None, :]).ravel() == v * 1280 + u)[0]
    z = out.depth[v, u]
    assert np.allclose(out.points[idx], [(u - 642) * z / 921, (v - 359) * z / 921, z], atol=1e-6)
    assert np.array_equal(out.colors[idx], rgb[v, u])


def test_cli_writes_files_of_the_right_size_dtype_and_unit(checkpoint, frame_files, tmp_path):
    out = tmp_path / "out"
    rc = cli(["complete", "--rgb", str(frame_files["rgb"]), "--depth", str(frame_files["depth"]),
              "--mask", str(frame_files["mask"]), "--intrinsics", str(frame_files["intrinsics"]),
              "--checkpoint", str(checkpoint), "--out", str(out)])
    assert rc == 0
    metres = np.load(out / "depth.npy")
    assert metres.shape == (720, 1280) and metres.dtype == np.float32
    import cv2

    mm = cv2.imread(str(out / "depth.png"), cv2.IMREAD_UNCHANGED)
    assert mm.dtype == np.uint16 and mm.shape == (720, 1280)
    assert np.abs(mm.astype(np.float32) / 1000 - metres).max() <= 0.0005 + 1e-6
    assert 0.3 < np.median(metres) < 1.5
    points, colours = read_ply(out / "cloud.ply")
    assert len(points) == (metres > 0).sum() and colours.shape == points.shape
    assert cv2.imread(str(out / "preview.png")).shape[0] == 360


def test_cli_without_mask_or_segmenter_says_so(checkpoint, frame_files, tmp_path, capsys):
    cli(["complete", "--rgb", str(frame_files["rgb"]), "--depth", str(frame_files["depth"]),
         "--checkpoint", str(checkpoint), "--segmenter", "none", "--no-preview", "--out", str(tmp_path / "o")])
    assert "no --mask given and no segmenter: only the sensor's holes are filled" in capsys.readouterr().err
    assert not (tmp_path / "o" / "cloud.ply").exists()  # no intrinsics, no cloud
    assert not (tmp_path / "o" / "preview.png").exists() and (tmp_path / "o" / "depth.png").is_file()
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["mask_source"] == "none" and not (tmp_path / "o" / "mask.png").exists()


@pytest.fixture(scope="module")
def segmenter(tmp_path_factory):
    """An untrained segmenter whose logits are centred: a mask of some pixels, to follow through the CLI."""
    torch.manual_seed(0)
    config = load_config("segmenter")
    model = aispo.create_model(config.model)
    torch.nn.init.normal_(model.head.weight, std=0.5)
    with torch.no_grad():
        model.head.bias -= model.eval()(torch.rand(1, 3, 240, 320), torch.full((1, 1, 240, 320), 0.7)).mean((0, 2, 3))
    return save_model(tmp_path_factory.mktemp("seg") / "segmenter", model, config, kind="segmenter")


def test_cli_without_mask_uses_the_segmenter_and_writes_its_mask(checkpoint, segmenter, frame_files, tmp_path,
                                                                capsys):
    import cv2

    out = tmp_path / "o"
    assert cli(["complete", "--rgb", str(frame_files["rgb"]), "--depth", str(frame_files["depth"]),
                "--checkpoint", str(checkpoint), "--segmenter", str(segmenter), "--out", str(out)]) == 0
    assert "the segmenter predicts the transparent/specular pixels" in capsys.readouterr().err
    mask = cv2.imread(str(out / "mask.png"), cv2.IMREAD_UNCHANGED)
    assert mask.shape == (720, 1280) and set(np.unique(mask)) <= {0, 255}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["mask_source"] == "predicted"
    assert summary["mask_fraction"] == pytest.approx((mask > 0).mean())
    segment_out = tmp_path / "alone" / "mask.png"
    segment_out.parent.mkdir()
    assert cli(["segment", "--rgb", str(frame_files["rgb"]), "--depth", str(frame_files["depth"]),
                "--checkpoint", str(segmenter), "--probabilities", "--out", str(segment_out)]) == 0
    np.testing.assert_array_equal(cv2.imread(str(segment_out), cv2.IMREAD_UNCHANGED), mask)
    probabilities = np.load(segment_out.with_suffix(".npy"))
    assert probabilities.shape == (2, 720, 1280) and probabilities.dtype == np.float32
    # Both commands average the mask with the mirrored frame's by default; one pass on request.
    rgb, raw = read_rgb(frame_files["rgb"]), read_depth(frame_files["depth"])
    one_pass = MaskPredictor.from_pretrained(segmenter).predict(rgb, raw).mask
    assert cli(["segment", "--rgb", str(frame_files["rgb"]), "--depth", str(frame_files["depth"]),
                "--checkpoint", str(segmenter), "--no-flip-average", "--out", str(segment_out)]) == 0
    np.testing.assert_array_equal(cv2.imread(str(segment_out), cv2.IMREAD_UNCHANGED) > 0, one_pass)
    assert (one_pass != (mask > 0)).any()
    assert cli(["segment", "--rgb", str(frame_files["rgb"]), "--depth", str(frame_files["depth"]),
                "--checkpoint", str(segmenter), "--out", str(tmp_path / "mask.jpg")]) == 2
    assert "expected a .png file name" in capsys.readouterr().err


def test_segmenter_is_loaded_only_for_a_frame_without_a_mask(checkpoint, segmenter, frame_files):
    completer = DepthCompleter.from_pretrained(checkpoint, segmenter=segmenter)
    rgb, raw = read_rgb(frame_files["rgb"]), read_depth(frame_files["depth"])
    mask = np.zeros(raw.shape, bool)
    mask[300:400, 500:700] = True
    assert completer.complete(rgb, raw, mask).mask_source == "given"
    assert not completer.segmenter.loaded  # the user's mask: no segmenter network was built
    assert completer.complete(rgb, raw).mask_source == "predicted" and completer.segmenter.loaded
    with pytest.raises(CheckpointError, match="not a segmenter"):  # a wrong folder fails at once
        DepthCompleter.from_pretrained(checkpoint, segmenter=checkpoint)


def test_millimetres_declared_as_metres_is_an_error_and_writes_nothing(checkpoint, frame_files, tmp_path, capsys):
    raw = read_depth(frame_files["depth"])
    npy = tmp_path / "mm.npy"
    np.save(npy, raw * 1000)
    out = tmp_path / "out"
    assert cli(["complete", "--rgb", str(frame_files["rgb"]), "--depth", str(npy), "--checkpoint",
                str(checkpoint), "--out", str(out)]) == 2
    assert "the values look like mm: state the unit with --depth-unit mm" in capsys.readouterr().err
    assert not out.exists()
    # stated, the same file is read as millimetres
    assert cli(["complete", "--rgb", str(frame_files["rgb"]), "--depth", str(npy), "--depth-unit", "mm",
                "--checkpoint", str(checkpoint), "--out", str(out)]) == 0


def test_mismatched_sizes_are_an_error(checkpoint, frame_files, tmp_path, capsys):
    import cv2

    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.full((360, 640), 700, np.uint16))
    assert cli(["complete", "--rgb", str(frame_files["rgb"]), "--depth", str(small), "--checkpoint",
                str(checkpoint), "--out", str(tmp_path / "out")]) == 2
    assert "small.png is 640x360 but" in capsys.readouterr().err
    mask = tmp_path / "mask.png"
    cv2.imwrite(str(mask), np.full((360, 640), 255, np.uint8))
    assert cli(["complete", "--rgb", str(frame_files["rgb"]), "--depth", str(frame_files["depth"]), "--mask",
                str(mask), "--checkpoint", str(checkpoint), "--out", str(tmp_path / "out")]) == 2
    assert "mask is 640x360 but the frame is 1280x720" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_empty_mask_is_an_error(checkpoint, frame_files, tmp_path, capsys):
    import cv2

    empty = tmp_path / "empty.png"
    cv2.imwrite(str(empty), np.zeros((720, 1280), np.uint8))
    assert cli(["complete", "--rgb", str(frame_files["rgb"]), "--depth", str(frame_files["depth"]), "--mask",
                str(empty), "--checkpoint", str(checkpoint), "--out", str(tmp_path / "o")]) == 2
    assert "the mask marks no pixel" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_truncated_checkpoint_is_a_clear_error(checkpoint, tmp_path):
    broken = tmp_path / "broken"
    shutil.copytree(checkpoint, broken)
    weights = broken / "model.safetensors"
    weights.write_bytes(weights.read_bytes()[: weights.stat().st_size // 2])
    with pytest.raises(CheckpointError, match="truncated or corrupt"):
        DepthCompleter.from_pretrained(broken)
    with pytest.raises(CheckpointError, match="not found"):
        DepthCompleter.from_pretrained(tmp_path / "nowhere")


def test_checkpoint_of_another_config_is_a_clear_error(checkpoint, tmp_path):
    other = tmp_path / "other"
    shutil.copytree(checkpoint, other)
    text = (other / "config.json").read_text().replace('"embed_dim": 96', '"embed_dim": 48', 1)
    (other / "config.json").write_text(text)
    with pytest.raises(CheckpointError, match="weights do not fit the config"):
        DepthCompleter.from_pretrained(other)


def test_unknown_hub_id_offline_is_a_clear_error(monkeypatch):
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    with pytest.raises(CheckpointError, match="Hugging Face Hub"):
        DepthCompleter.from_pretrained("aispo/does-not-exist")


def test_changed_pixels_and_the_workspace_limit(checkpoint, frame_files, tmp_path):
    import cv2

    out = tmp_path / "o"
    assert cli(["complete", "--rgb", str(frame_files["rgb"]), "--depth", str(frame_files["depth"]), "--mask",
                str(frame_files["mask"]), "--intrinsics", str(frame_files["intrinsics"]), "--max-depth", "0.8",
                "--checkpoint", str(checkpoint), "--out", str(out)]) == 0
    raw = read_depth(frame_files["depth"])
    depth = np.load(out / "depth.npy")
    changed = cv2.imread(str(out / "changed.png"), cv2.IMREAD_GRAYSCALE) > 0
    assert depth.max() <= 0.8 and (depth == 0).sum() > (raw == 0).sum()  # the far part is cut
    kept = (depth > 0) & ~changed
    np.testing.assert_array_equal(depth[kept], raw[kept])  # unchanged pixels are the sensor's
    assert changed[(raw == 0) & (depth > 0)].all()  # every filled hole is marked
    points, _ = read_ply(out / "cloud.ply")
    assert len(points) == (depth > 0).sum() and points[:, 2].max() <= 0.8 + 1e-6


def test_confidence_map_is_written_and_can_thin_the_cloud(checkpoint, frame_files, tmp_path):
    import cv2

    completer = DepthCompleter.from_pretrained(checkpoint, flip_average=True)  # as aispo complete runs by default
    rgb, raw = read_rgb(frame_files["rgb"]), read_depth(frame_files["depth"])
    mask = cv2.imread(str(frame_files["mask"]), cv2.IMREAD_GRAYSCALE) > 0
    confidence = completer.complete(rgb, raw, mask).confidence
    assert confidence.shape == raw.shape and confidence.dtype == np.float32
    assert confidence.min() >= 0 and confidence.max() <= 1 and confidence.std() > 0
    cut = float(np.median(confidence))
    out = tmp_path / "o"
    assert cli(["complete", "--rgb", str(frame_files["rgb"]), "--depth", str(frame_files["depth"]), "--mask",
                str(frame_files["mask"]), "--intrinsics", str(frame_files["intrinsics"]), "--min-confidence",
                f"{cut}", "--no-preview", "--checkpoint", str(checkpoint), "--out", str(out)]) == 0
    written = cv2.imread(str(out / "confidence.png"), cv2.IMREAD_UNCHANGED)
    assert written.dtype == np.uint8 and np.abs(written / 255 - confidence).max() <= 0.5 / 255 + 1e-6
    depth = np.load(out / "depth.npy")
    points, _ = read_ply(out / "cloud.ply")
    assert (depth > 0).all()  # the depth maps keep every pixel
    assert len(points) == ((depth > 0) & (confidence >= cut)).sum() < 0.6 * depth.size
    summary = json.loads((out / "summary.json").read_text())
    assert summary["min_confidence"] == cut
    with pytest.raises(SystemExit):
        cli(["complete", "--rgb", str(frame_files["rgb"]), "--depth", str(frame_files["depth"]),
             "--min-confidence", "1.5", "--checkpoint", str(checkpoint), "--out", str(tmp_path / "p")])


def test_a_cpu_completer_runs_the_float32_network_onnx_runtime_runs(checkpoint, frame_files):
    """On a CPU the default is float32 (bf16 only when asked): a model must give the same depth on every CPU, and
    bf16 kernels differ between CPUs (docs/status.md, session 13). Explicit bf16 still runs, and differs a little."""
    default = DepthCompleter.from_pretrained(checkpoint)
    bf16 = DepthCompleter.from_pretrained(checkpoint, bf16=True)
    assert default.network.bf16 is False and bf16.network.bf16 is True
    rgb, raw = read_rgb(frame_files["rgb"]), read_depth(frame_files["depth"])
    a, b = default.complete(rgb, raw).depth, bf16.complete(rgb, raw).depth
    assert 0 < np.abs(a - b).max() < 0.05  # bf16 rounding, not another function


def test_flip_average_is_the_mean_of_the_frame_and_its_mirror_and_mirror_equivariant(checkpoint, frame_files):
    plain = DepthCompleter.from_pretrained(checkpoint)
    averaged = DepthCompleter.from_pretrained(checkpoint, flip_average=True)
    rgb, raw = read_rgb(frame_files["rgb"]), read_depth(frame_files["depth"])
    mask = read_mask(frame_files["mask"])
    mirror = [np.ascontiguousarray(a[:, ::-1]) for a in (rgb, raw, mask)]
    a, b = plain.predict(rgb, raw, mask), plain.predict(*mirror)
    out = averaged.predict(rgb, raw, mask)
    assert set(out) == set(a)  # depth, and confidence when the model has the head
    for name in out:
        assert np.allclose(out[name], (a[name] + b[name][:, ::-1]) / 2, atol=1e-6)
        assert np.abs(a[name] - b[name][:, ::-1]).max() > 1e-4  # the untrained network is not mirror-symmetric
    assert np.allclose(averaged.predict(*mirror)["depth"][:, ::-1], out["depth"], atol=1e-5)


def test_cli_complete_flip_averages_and_caps_at_the_support_plane_by_default(checkpoint, frame_files, tmp_path):
    """`aispo complete` runs the frame and its mirror and caps the objects at the table's plane (a single frame
    waits for its result); --no-flip-average / --no-support-plane turn each off, as `aispo live` has them."""
    rgb, raw, mask = read_rgb(frame_files["rgb"]), read_depth(frame_files["depth"]), read_mask(frame_files["mask"])
    runs = {(True, True): [], (False, True): ["--no-flip-average"], (True, False): ["--no-support-plane"]}
    expected = {(flip, plane): DepthCompleter.from_pretrained(checkpoint, segmenter=None, flip_average=flip,
                                                              support_plane=plane).complete(rgb, raw, mask).depth
                for flip, plane in runs}
    assert np.abs(expected[True, True] - expected[False, True]).max() > 1e-4
    assert np.abs(expected[True, True] - expected[True, False]).max() > 1e-4  # the cap changes this frame
    for (flip, plane), flags in runs.items():
        out = tmp_path / f"{flip}-{plane}"
        assert cli(["complete", "--rgb", str(frame_files["rgb"]), "--depth", str(frame_files["depth"]), "--mask",
                    str(frame_files["mask"]), "--checkpoint", str(checkpoint), "--backend", "torch", "--no-preview",
                    "--out", str(out), *flags]) == 0
        np.testing.assert_allclose(np.load(out / "depth.npy"), expected[flip, plane], atol=1e-6)
        summary = json.loads((out / "summary.json").read_text())
        assert summary["flip_average"] is flip and summary["support_plane"] is plane and summary["see_through"] is False
        assert summary["mask_fraction"] == pytest.approx(mask.mean())
        assert summary["raw_missing_fraction"] == pytest.approx((raw == 0).mean())


def test_the_support_plane_option_caps_the_network_depth_as_the_function_does(checkpoint, frame_files):
    from aispo.support_plane import bound_by_support_plane

    rgb, raw, mask = read_rgb(frame_files["rgb"]), read_depth(frame_files["depth"]), read_mask(frame_files["mask"])
    plain = DepthCompleter.from_pretrained(checkpoint, segmenter=None)
    capped = DepthCompleter.from_pretrained(checkpoint, segmenter=None, support_plane=True)
    network = plain.predict(rgb, raw, mask)["depth"]
    expected = np.where((raw > 0) & ~mask, raw, bound_by_support_plane(network, raw, mask))
    assert (expected < plain.complete(rgb, raw, mask).depth - 1e-4).any()  # some object was capped
    np.testing.assert_allclose(capped.complete(rgb, raw, mask).depth, expected, atol=1e-6)
