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

import queue
from collections import deque
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from .streams import CapturedFrame

RECORDING_SUFFIXES = (".db3", ".bag")  # librealsense 2.59 records ROS 2 bags (.db3) and plays both
PLAYBACK_QUEUE = 8  # recorded frames read ahead of completion (each a few MB at most)


def _rs():
    try:
        import pyrealsense2 as rs
    except ImportError as err:
        raise RuntimeError(f"RealSense input needs the realsense extra: pip install 'aispo[realsense]' ({err})") \
            from None
    return rs


class RealSenseSource:
    """Aligned colour + depth frames from a camera or a recording; use as a context manager and iterate.

    A camera runs through `rs.pipeline` (its syncer pairs depth and colour; a slow consumer gets the latest
    pair, as a robot wants). A recording is read from its playback device's sensors instead, with non-real-time
    playback held back by a small queue, and each depth frame paired with the colour frame of the same time
    here: the pipeline's syncer may hand out a recording's first depth frame before its colour partner arrives,
    and that frame would be lost (librealsense's advice for reading every frame of a recording)."""

    def __init__(self, config=None, recording: Path | None = None, max_frames: int | None = None,
                 timeout_ms: int = 2000):
        self._rs = _rs()
        self._config = config
        self._recording = recording
        self.max_frames = max_frames
        self.timeout_ms = timeout_ms
        self._pipeline = None
        self._sensors: list = []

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
        return cls(config, max_frames=max_frames)

    @classmethod
    def playback(cls, path: str | Path, max_frames: int | None = None) -> RealSenseSource:
        path = Path(path)
        if path.suffix.lower() not in RECORDING_SUFFIXES:
            raise ValueError(f"{path}: expected a RealSense recording ({', '.join(RECORDING_SUFFIXES)})")
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no such recording")
        return cls(recording=path, max_frames=max_frames)

    def __enter__(self) -> RealSenseSource:
        device = self._open_recording() if self._recording is not None else self._open_camera()
        self.depth_scale = float(device.first_depth_sensor().get_depth_scale())
        self._align = self._rs.align(self._rs.stream.color)
        return self

    def _open_camera(self):
        self._pipeline = self._rs.pipeline()
        try:
            return self._pipeline.start(self._config).get_device()
        except RuntimeError as err:
            raise RuntimeError(f"cannot start the RealSense stream: {err}") from None

    def _open_recording(self):
        rs = self._rs
        try:
            device = rs.context().load_device(str(self._recording))
        except RuntimeError as err:
            raise RuntimeError(f"cannot open the recording {self._recording}: {err}") from None
        self._player = device.as_playback()
        self._player.set_real_time(False)  # every recorded frame, as fast as completion takes them
        self._frames: queue.Queue = queue.Queue(maxsize=PLAYBACK_QUEUE)
        self._closing = False
        self._partner = None
        self._pairs = rs.frame_queue(1)
        self._compose = rs.processing_block(self._composite)
        self._compose.start(self._pairs)
        self._sensors = list(device.query_sensors())
        # Playback starts with the first sensor started; paused until every sensor listens, the first colour
        # frame cannot pass before the colour sensor's callback exists.
        self._player.pause()
        for sensor in self._sensors:
            sensor.open(sensor.get_stream_profiles())
            sensor.start(self._on_frame)
        self._player.resume()
        return device

    def _on_frame(self, frame) -> None:
        """Playback's callback: non-real-time playback waits while the queue is full, so no frame is dropped."""
        frame.keep()
        while not self._closing:
            try:
                self._frames.put(frame, timeout=0.1)
                return
            except queue.Full:
                continue

    def _composite(self, depth, source) -> None:
        source.frame_ready(source.allocate_composite_frame([depth, self._partner]))

    def __exit__(self, *exc) -> None:
        if self._pipeline is not None:
            self._pipeline.stop()
            self._pipeline = None
        if self._sensors:
            self._closing = True  # a callback waiting for room gives up
            for sensor in self._sensors:
                sensor.stop()
                sensor.close()
            self._sensors = []

    def __iter__(self) -> Iterator[CapturedFrame]:
        if self._pipeline is None and not self._sensors:
            raise RuntimeError("use RealSenseSource as a context manager: `with RealSenseSource.live() as s:`")
        index = 0
        for frames in self._recorded_sets() if self._sensors else self._camera_sets():
            if self.max_frames is not None and index >= self.max_frames:
                return
            frame = self._captured(self._align.process(frames), index)
            if frame is not None:
                yield frame
                index += 1

    def _camera_sets(self):
        while True:
            ok, frames = self._pipeline.try_wait_for_frames(self.timeout_ms)
            if not ok:
                raise RuntimeError(f"no frame from the camera within {self.timeout_ms} ms")
            yield frames

    def _recorded_sets(self):
        """Depth + colour framesets of the recording in order: each depth frame with the colour frame whose
        timestamp is within half a frame period of it; a frame without such a partner is left out. The two
        sensors deliver in their own threads, so their frames interleave in any order; each stream's own
        frames come in order, so the older of two unmatched heads can have no partner left."""
        rs = self._rs
        waiting = {rs.stream.depth: deque(), rs.stream.color: deque()}
        depths, colours = waiting[rs.stream.depth], waiting[rs.stream.color]
        waited = 0
        while True:
            try:
                frame = self._frames.get(timeout=self.timeout_ms / 1000)
            except queue.Empty:
                if self._player.current_status() == rs.playback_status.stopped and self._frames.empty():
                    return  # the recording has ended
                waited += self.timeout_ms
                if waited >= 15 * self.timeout_ms:  # a busy machine delays playback, but not this long
                    raise RuntimeError(f"no frame from the recording {self._recording} within {waited} ms") from None
                continue
            waited = 0
            kind = frame.profile.stream_type()
            if kind not in waiting:
                continue
            waiting[kind].append(frame)
            while depths and colours:
                depth, colour = depths[0], colours[0]
                half_period_ms = 500.0 / (colour.profile.fps() or 30)
                if abs(depth.get_timestamp() - colour.get_timestamp()) > half_period_ms:
                    (depths if depth.get_timestamp() < colour.get_timestamp() else colours).popleft()
                    continue
                depths.popleft()
                colours.popleft()
                self._partner = colour
                self._compose.invoke(depth)
                yield self._pairs.wait_for_frame().as_frameset()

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
