"""RealSense input without a camera: a recording made here through pyrealsense2's software device (depth in
device units, colour, intrinsics, depth-to-colour extrinsics), read back through the same pipeline, alignment
and depth scale as a live camera, then completed by `aispo complete --bag` and `aispo live --playback`."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
import torch

rs = pytest.importorskip("pyrealsense2")

import aispo  # noqa: E402
from aispo.checkpoint import save_model  # noqa: E402
from aispo.cli import main as cli  # noqa: E402
from aispo.config import load_config  # noqa: E402
from aispo.data.intrinsics import read_intrinsics  # noqa: E402
from aispo.realsense import RealSenseSource  # noqa: E402

W, H, FX = 128, 96, 110.0
DEPTH_UNITS = 0.0001  # 0.1 mm per unit, as a D405 or L515 reports: a reader assuming mm would be 10x off
FRAMES = 3


def _stream(sensor, kind, fmt, bpp, uid, intrinsics):
    stream = rs.video_stream()
    stream.type, stream.index, stream.uid = kind, 0, uid
    stream.width, stream.height, stream.fps, stream.bpp, stream.fmt = W, H, 30, bpp, fmt
    stream.intrinsics = intrinsics
    return sensor.add_video_stream(stream)


def _push(sensor, profile, pixels, bpp, i):
    frame = rs.software_video_frame()
    frame.pixels, frame.bpp, frame.stride = pixels, bpp, bpp * W
    frame.timestamp, frame.domain, frame.frame_number = 33.0 * i, rs.timestamp_domain.hardware_clock, i
    frame.profile = profile.as_video_stream_profile()
    sensor.on_video_frame(frame)


def _colour(i):
    rgb = np.zeros((H, W, 3), np.uint8)
    rgb[..., 0], rgb[..., 1], rgb[..., 2] = 200, 40 + i, 10  # red-dominant: a BGR mix-up would show
    return rgb


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    path = tmp_path_factory.mktemp("rs") / "session.db3"
    device = rs.software_device()
    depth_sensor, colour_sensor = device.add_sensor("Depth"), device.add_sensor("Color")
    intrinsics = rs.intrinsics()
    intrinsics.width, intrinsics.height, intrinsics.ppx, intrinsics.ppy = W, H, W / 2, H / 2
    intrinsics.fx = intrinsics.fy = FX
    intrinsics.model, intrinsics.coeffs = rs.distortion.none, [0.0] * 5
    depth_profile = _stream(depth_sensor, rs.stream.depth, rs.format.z16, 2, 0, intrinsics)
    colour_profile = _stream(colour_sensor, rs.stream.color, rs.format.rgb8, 3, 1, intrinsics)
    depth_sensor.add_read_only_option(rs.option.depth_units, DEPTH_UNITS)
    identity = rs.extrinsics()
    identity.rotation, identity.translation = [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0], [0.0, 0.0, 0.0]
    depth_profile.register_extrinsics_to(colour_profile, identity)
    recorder = rs.recorder(str(path), device)
    queue = rs.frame_queue(10)
    depth_sensor.open(depth_profile)
    colour_sensor.open(colour_profile)
    depth_sensor.start(queue)
    colour_sensor.start(queue)
    for i in range(FRAMES):
        depth = np.full((H, W), 7000 + 100 * i, np.uint16)  # 0.70, 0.71, 0.72 m
        depth[30:50, 40:70] = 0  # a hole, as glass leaves
        _push(depth_sensor, depth_profile, depth, 2, i)
        _push(colour_sensor, colour_profile, _colour(i), 3, i)
        time.sleep(0.05)
    for sensor in (depth_sensor, colour_sensor):
        sensor.stop()
        sensor.close()
    del recorder  # closes the file
    return path


def test_a_recording_gives_aligned_metric_depth_colour_and_the_colour_intrinsics(recording):
    with RealSenseSource.playback(recording) as source:
        frames = list(source)
    assert source.depth_scale == pytest.approx(DEPTH_UNITS)
    assert [f.index for f in frames] == list(range(FRAMES))
    for i, frame in enumerate(frames):
        assert frame.rgb.shape == (H, W, 3) and frame.rgb.dtype == np.uint8
        np.testing.assert_array_equal(frame.rgb, _colour(i))
        measured = frame.depth[frame.depth > 0]
        assert frame.depth.dtype == np.float32 and np.allclose(measured, 0.70 + 0.01 * i, atol=1e-4)
        assert (frame.depth[35:45, 45:65] == 0).all()  # the hole stays a hole after alignment
        np.testing.assert_allclose(frame.K, [[FX, 0, W / 2], [0, FX, H / 2], [0, 0, 1]])


def test_every_recorded_frame_comes_once_however_slowly_it_is_read(recording):
    # The pipeline's syncer used to hand out the first depth frame alone now and then (1 run in ~12), so the
    # first frame was lost; reading the sensors and pairing by timestamp keeps all of them, every time.
    for _ in range(5):
        with RealSenseSource.playback(recording) as source:
            depths = [round(float(f.depth.max()), 3) for f in source]
        assert depths == [0.70, 0.71, 0.72]
    with RealSenseSource.playback(recording) as source:
        slow = []
        for frame in source:
            time.sleep(0.3)  # completion slower than the recording's 30 fps
            slow.append(frame.index)
    assert slow == list(range(FRAMES))


def test_max_frames_stops_early_and_closes_the_recording(recording):
    with RealSenseSource.playback(recording, max_frames=1) as source:
        assert [f.index for f in source] == [0]


def test_bad_recordings_are_clear_errors(tmp_path):
    with pytest.raises(ValueError, match=r"expected a RealSense recording \(.db3, .bag\)"):
        RealSenseSource.playback(tmp_path / "x.mp4")
    with pytest.raises(FileNotFoundError, match="no such recording"):
        RealSenseSource.playback(tmp_path / "missing.db3")


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    torch.manual_seed(0)
    return save_model(tmp_path_factory.mktemp("ckpt") / "tiny", aispo.create_model("tiny"), load_config("tiny"))


@pytest.mark.parametrize("command", ["complete", "live"])
def test_the_recording_is_completed_frame_by_frame_with_its_own_intrinsics(recording, checkpoint, tmp_path, command):
    out = tmp_path / "out"
    source = ["--bag", str(recording)] if command == "complete" else ["--playback", str(recording)]
    assert cli([command, *source, "--checkpoint", str(checkpoint), "--segmenter", "none", "--no-preview",
                "--out", str(out)]) == 0
    batch = json.loads((out / "batch.json").read_text())
    assert batch["frames"] == [f"{i:06d}" for i in range(FRAMES)]
    for i, name in enumerate(batch["frames"]):
        depth = np.load(out / name / "depth.npy")
        assert depth.shape == (H, W) and (depth > 0).all()  # the hole is filled
        assert np.allclose(depth[0, :10], 0.70 + 0.01 * i, atol=1e-3)  # measured depth kept, in metres
        np.testing.assert_allclose(read_intrinsics(out / name / "camera_info.yaml", (H, W))[0, 0], FX)
        summary = json.loads((out / name / "summary.json").read_text())
        assert summary["depth_scale"] == pytest.approx(DEPTH_UNITS) and summary["frame"] == i
