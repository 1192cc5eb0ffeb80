"""RealSense frames as the completer wants them: colour, depth aligned to colour in metres, the colour camera's K.

    with RealSenseSource.live(width=640, height=480, fps=30, record="session.db3") as source:
        for frame in source:                   # CapturedFrame(rgb, depth, K, index, timestamp_ms)
            completion = completer.complete(frame.rgb, frame.depth, K=frame.K)
    with RealSenseSource.playback("session.db3") as source: ...   # a recording (.db3 or .bag), every frame once

This is where users of depth-completion tools break (depth scale, alignment, intrinsics), so each is taken
from the device itself: the depth sensor's depth units, `rs.align` to the colour stream, and the colour
stream's intrinsics (the depth is resampled into the colour camera, so K is the colour camera's). Needs the
`realsense` extra (`pyrealsense2`, and the system's libusb).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

RECORDING_SUFFIXES = (".db3", ".bag")  # librealsense 2.59 records ROS 2 bags (.db3) and plays both


@dataclass
class CapturedFrame:
    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32 metres, 0 = missing, aligned to the colour image
    K: np.ndarray  # (3, 3) float64, the colour camera's
    index: int
    timestamp_ms: float


def _rs():
    try:
        import pyrealsense2 as rs
    except ImportError as err:
        raise RuntimeError(f"RealSense input needs the realsense extra: pip install 'aispo[realsense]' ({err})") \
            from None
    return rs


class RealSenseSource:
    """Aligned colour + depth frames from a camera or a recording; use as a context manager and iterate."""

    def __init__(self, config, playback: bool, max_frames: int | None = None, timeout_ms: int = 2000):
        self._rs = _rs()
        self._config = config
        self._playback = playback
        self.max_frames = max_frames
        self.timeout_ms = timeout_ms
        self._pipeline = None

    @classmethod
    def live(cls, width: int = 640, height: int = 480, fps: int = 30, serial: str | None = None,
             record: str | Path | None = None, max_frames: int | None = None) -> RealSenseSource:
        rs = _rs()
        config = rs.config()
        if serial:
            config.enable_device(serial)
        config.enable_stream(rs.stream.depth, width, height, rs.format.z16, fps)
        config.enable_stream(rs.stream.color, width, height, rs.format.rgb8, fps)
        if record is not None:
            record = Path(record)
            if record.suffix.lower() != ".db3":
                raise ValueError(f"--record {record}: librealsense writes ROS 2 bags; name the file *.db3")
            config.enable_record_to_file(str(record))
        return cls(config, playback=False, max_frames=max_frames)

    @classmethod
    def playback(cls, path: str | Path, max_frames: int | None = None) -> RealSenseSource:
        path = Path(path)
        if path.suffix.lower() not in RECORDING_SUFFIXES:
            raise ValueError(f"{path}: expected a RealSense recording ({', '.join(RECORDING_SUFFIXES)})")
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no such recording")
        config = _rs().config()
        config.enable_device_from_file(str(path), repeat_playback=False)
        return cls(config, playback=True, max_frames=max_frames)

    def __enter__(self) -> RealSenseSource:
        rs = self._rs
        self._pipeline = rs.pipeline()
        try:
            profile = self._pipeline.start(self._config)
        except RuntimeError as err:
            raise RuntimeError(f"cannot start the RealSense stream: {err}") from None
        device = profile.get_device()
        self._player = None
        if self._playback:
            self._player = device.as_playback()
            self._player.set_real_time(False)  # every recorded frame, as fast as completion runs
            # The pipeline holds one frame set: playback runs only while we wait for the next one (paused from
            # the start and while a frame is completed), so none is replaced before it is read.
            self._player.pause()
        self.depth_scale = float(device.first_depth_sensor().get_depth_scale())
        self._align = rs.align(rs.stream.color)
        return self

    def __exit__(self, *exc) -> None:
        if self._pipeline is not None:
            self._pipeline.stop()
            self._pipeline = None

    def __iter__(self) -> Iterator[CapturedFrame]:
        if self._pipeline is None:
            raise RuntimeError("use RealSenseSource as a context manager: `with RealSenseSource.live() as s:`")
        index, waited = 0, 0
        while self.max_frames is None or index < self.max_frames:
            if self._player is not None:
                self._player.resume()
            ok, frames = self._pipeline.try_wait_for_frames(self.timeout_ms)
            if self._player is not None:
                self._player.pause()
            if not ok:
                waited += self.timeout_ms
                if self._player is not None and self._player.current_status() == self._rs.playback_status.stopped:
                    return  # the recording has ended
                if self._player is None or waited >= 15 * self.timeout_ms:  # a busy machine delays playback
                    raise RuntimeError(f"no frame from the {'recording' if self._player else 'camera'} "
                                       f"within {waited} ms")
                continue
            waited = 0
            frame = self._captured(self._align.process(frames), index)
            if frame is None:
                continue
            yield frame
            index += 1

    def _captured(self, frames, index: int) -> CapturedFrame | None:
        rs = self._rs
        depth, colour = frames.get_depth_frame(), frames.get_color_frame()
        if not depth or not colour:
            return None
        image = np.asanyarray(colour.get_data())
        fmt = colour.profile.format()
        if fmt == rs.format.bgr8:
            image = image[..., ::-1]
        elif fmt != rs.format.rgb8:
            raise RuntimeError(f"colour stream format {fmt}: expected rgb8 or bgr8")
        intrinsics = colour.profile.as_video_stream_profile().intrinsics
        K = np.array([[intrinsics.fx, 0, intrinsics.ppx], [0, intrinsics.fy, intrinsics.ppy], [0, 0, 1]])
        metres = np.asanyarray(depth.get_data()).astype(np.float32) * np.float32(self.depth_scale)
        return CapturedFrame(rgb=np.ascontiguousarray(image), depth=metres, K=K, index=index,
                             timestamp_ms=float(colour.get_timestamp()))
