"""Tests of aispo.data."""

import os

# OpenCV reads EXR only when this is set before cv2 is first imported (aispo.data.io does the same).
os.environ.setdefault("OPENCV_IO_ENABLE_OPENEXR", "1")
