"""A colour video + a lossless 16-bit depth video as an RGB-D stream (aispo.video), written here with OpenCV's
FFmpeg backend and read back through it, then completed by `aispo complete --rgb V --depth V`."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
import torch

import aispo
from aispo.checkpoint import save_model
from aispo.cli import main as cli
from aispo.config import load_config
from aispo.inputs import InputError
from aispo.video import VideoPairSource, write_depth_video

W, H, FRAMES = 96, 64, 3
K = np.array([[80.0, 0, W / 2], [0, 80.0, H / 2], [0, 0, 1]])


def _depth_mm(i: int) -> np.ndarray:
    """A tilted plane 0.6-0.8 m (different in every frame) with a 10x16 hole, in millimetres."""
    depth = (600 + 2 * np.arange(W)[None, :] + np.arange(H)[:, None] + 10 * i).astype(np.uint16)
    depth[20:30, 40:56] = 0
    return depth


def _colour(i: int) -> np.ndarray:
    rgb = np.zeros((H, W, 3), np.uint8)
    rgb[..., 0], rgb[..., 1], rgb[..., 2] = 40 + 60 * i, np.arange(W)[None, :] * 2, 120
    return rgb


def _colour_video(path, frames: int) -> None:
    writer = cv2.VideoWriter(str(path), cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*"MJPG"), 30, (W, H))
    assert writer.isOpened()
    for i in range(frames):
        writer.write(cv2.cvtColor(_colour(i), cv2.COLOR_RGB2BGR))
    writer.release()


@pytest.fixture(scope="module")
def videos(tmp_path_factory):
    folder = tmp_path_factory.mktemp("videos")
    _colour_video(folder / "color.avi", FRAMES)
    write_depth_video(folder / "depth.mkv", [_depth_mm(i) for i in range(FRAMES)])
    return folder / "color.avi", folder / "depth.mkv"


def test_a_video_pair_gives_exact_metric_depth_and_the_colour(videos):
    with VideoPairSource(*videos, K=K) as source:
        frames = list(source)
    assert [f.index for f in frames] == list(range(FRAMES))
    for i, frame in enumerate(frames):
        # FFV1 is lossless: every millimetre comes back, scaled to metres
        np.testing.assert_array_equal(frame.depth, _depth_mm(i).astype(np.float32) * np.float32(0.001))
        assert frame.rgb.shape == (H, W, 3) and frame.rgb.dtype == np.uint8
        assert np.abs(frame.rgb.astype(int) - _colour(i)).mean() < 4  # MJPG is lossy, a little
        np.testing.assert_array_equal(frame.K, K)
        assert frame.timestamp_ms == pytest.approx(1000 * i / 30)


def test_max_frames_and_depth_scale(videos):
    with VideoPairSource(*videos, depth_scale=0.002, max_frames=2) as source:
        frames = list(source)
    assert len(frames) == 2 and frames[0].K is None
    np.testing.assert_allclose(frames[1].depth[0, 0], (600 + 10) * 0.002)
    # 0.1 mm units would put the table 7 cm away: refused, with the likely unit named
    with VideoPairSource(*videos, depth_scale=0.0001) as source, \
            pytest.raises(InputError, match=r"frame 0: median depth 0.0728 m .* look like mm"):
        next(iter(source))


def test_pairs_that_do_not_match_are_clear_errors(videos, tmp_path):
    rgb, depth = videos
    short = write_depth_video(tmp_path / "short.mkv", [_depth_mm(0)])
    with pytest.raises(InputError, match=r"color.avi has 3 frames but .*short.mkv has 1"):
        VideoPairSource(rgb, short).__enter__()
    lossy = tmp_path / "depth8.avi"
    _colour_video(lossy, FRAMES)
    with VideoPairSource(rgb, lossy) as source, pytest.raises(InputError, match="decodes as uint8.*16-bit"):
        next(iter(source))
    with pytest.raises(InputError, match="no such depth video"):
        VideoPairSource(rgb, tmp_path / "none.mkv").__enter__()
    with pytest.raises(ValueError, match=r"\*.mkv"):
        write_depth_video(tmp_path / "d.mp4", [_depth_mm(0)])


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    torch.manual_seed(0)
    return save_model(tmp_path_factory.mktemp("ckpt") / "tiny", aispo.create_model("tiny"), load_config("tiny"))


def test_complete_takes_a_video_pair_frame_by_frame(videos, checkpoint, tmp_path):
    rgb, depth = videos
    intrinsics = tmp_path / "K.json"
    intrinsics.write_text(json.dumps({"K": K.tolist()}))
    out = tmp_path / "out"
    assert cli(["complete", "--rgb", str(rgb), "--depth", str(depth), "--intrinsics", str(intrinsics),
                "--checkpoint", str(checkpoint), "--segmenter", "none", "--no-preview", "--out", str(out)]) == 0
    batch = json.loads((out / "batch.json").read_text())
    assert batch["frames"] == [f"{i:06d}" for i in range(FRAMES)]
    for i, name in enumerate(batch["frames"]):
        completed = np.load(out / name / "depth.npy")
        raw = _depth_mm(i) * 0.001
        assert (completed[20:30, 40:56] > 0).all()  # the hole is filled
        measured = raw > 0
        np.testing.assert_allclose(completed[measured], raw[measured], atol=1e-6)  # no mask: measured depth kept
        assert (out / name / "cloud.ply").is_file()
        assert json.loads((out / name / "summary.json").read_text())["frame"] == i


def test_complete_refuses_a_mask_or_half_a_pair_with_videos(videos, checkpoint, tmp_path, capsys):
    rgb, depth = videos
    mask = tmp_path / "mask.png"
    cv2.imwrite(str(mask), np.zeros((H, W), np.uint8))
    base = ["complete", "--checkpoint", str(checkpoint), "--out", str(tmp_path / "out")]
    assert cli([*base, "--rgb", str(rgb), "--depth", str(depth), "--mask", str(mask)]) == 2
    assert "one mask cannot fit every frame" in capsys.readouterr().err
    png = tmp_path / "depth.png"
    cv2.imwrite(str(png), _depth_mm(0))
    assert cli([*base, "--rgb", str(rgb), "--depth", str(png)]) == 2
    assert "a video pair needs both as videos" in capsys.readouterr().err
