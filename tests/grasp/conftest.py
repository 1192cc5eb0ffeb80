"""Small frames in the synthetic layout (written by aispo.grasp.toy_scene) shared by the grasp tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from aispo.grasp import toy_scene as ts

SIZE = (240, 320)
FOCAL = 307.5  # 615 at 640x480, halved


def _cup_and_can() -> list[ts.ToyObject]:
    return [ts.ToyObject(ts.cup_mesh(), "transparent", "cup", (0.0, 0.0), 0.3),
            ts.ToyObject(ts.can_mesh(), "specular", "can", (0.15, 0.01), 1.1)]


def _camera():
    return ts.orbit_camera(azimuth_deg=-80.0, target=(0.075, 0.0, 0.05))


@pytest.fixture(scope="session")
def glass_root(tmp_path_factory) -> Path:
    """One frame: a thin-walled glass cup (raw depth sees the table through it) and a metal can (raw = holes)."""
    root = tmp_path_factory.mktemp("glass")
    ts.write_toy_frame(root / "test" / "00000", 0, _cup_and_can(), camera_pose=_camera(), size=SIZE, focal=FOCAL)
    return root


@pytest.fixture(scope="session")
def two_frame_root(tmp_path_factory) -> Path:
    """Two scenes: the cup and can of `glass_root`, and the same two seen from the other side."""
    root = tmp_path_factory.mktemp("two-frames")
    ts.write_toy_frame(root / "test" / "00000", 0, _cup_and_can(), camera_pose=_camera(), size=SIZE, focal=FOCAL)
    ts.write_toy_frame(root / "test" / "00001", 0, _cup_and_can(), size=SIZE, focal=FOCAL,
                       camera_pose=ts.orbit_camera(azimuth_deg=100.0, target=(0.075, 0.0, 0.05)))
    return root


@pytest.fixture(scope="session")
def wide_root(tmp_path_factory) -> Path:
    """One frame: a 10 cm box (wider than the 8 cm opening) next to the cup, a cube hanging 5 cm up, a can
    outside the camera's view and a can cut by the image's left edge."""
    root = tmp_path_factory.mktemp("wide")
    objects = [ts.ToyObject(ts.box_mesh((0.10, 0.10, 0.06)), "diffuse", "box", (0.15, 0.0), 0.0),
               _cup_and_can()[0],
               ts.ToyObject(ts.box_mesh((0.04, 0.04, 0.04)), "diffuse", "cube", (-0.12, 0.0), 0.0, z=0.05),
               ts.ToyObject(ts.can_mesh(), "specular", "can", (0.55, 0.0), 0.0),
               ts.ToyObject(ts.can_mesh(), "specular", "can", (-0.26, 0.0), 0.0)]
    ts.write_toy_frame(root / "test" / "00000", 0, objects, camera_pose=_camera(), size=SIZE, focal=FOCAL)
    return root


@pytest.fixture(scope="session")
def nogeom_root(tmp_path_factory) -> Path:
    """One frame whose instances carry no saved mesh."""
    root = tmp_path_factory.mktemp("nogeom")
    ts.write_toy_frame(root / "test" / "00000", 0, _cup_and_can(), camera_pose=_camera(), size=(60, 80),
                       focal=FOCAL / 4, save_geometry=False)
    return root


@pytest.fixture(scope="session")
def grasp_cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("coacd-cache")
