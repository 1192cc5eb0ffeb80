"""Black and glossy plastics (`varied-plastics`): opaque objects whose raw depth has holes where nothing is
transparent, the negatives a segmenter needs so that it does not call every dark object with holes glass."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aispo.synth import frame, materials, meshes, objects, scene, sensor
from aispo.synth.render import Renderer
from tests.synth.scenes import one_object_scene

SIZE = (96, 128)


def _box_scene(appearance: dict) -> scene.Scene:
    """One 10 cm box in the middle of a bright table, seen from 0.4 m at 60 degrees."""
    vertices, faces = meshes.box((0.1, 0.1, 0.08))
    shape = objects.ObjectShape("box", "diffuse", vertices, faces, {"height": 0.08})
    pose = np.eye(4)
    pose[2, 3] = scene.LIFT_M - vertices[:, 2].min()
    box = scene.Instance(1, shape, "diffuse", appearance, pose)
    return one_object_scene(box, SIZE, 0.4, 60, 0.04, (0.4, 0.8), seed=5)


@pytest.fixture(scope="module")
def box_frames() -> dict[str, tuple[frame.FrameData, str]]:
    """The same box rendered bright and matte, and black and glossy: (frame, the renderer slot it took)."""
    config = sensor.StereoConfig()
    renderer = Renderer(SIZE, sensor.pattern_for(SIZE[1], config, 0), config.projector_fov_deg, rgb_spp=4)
    out = {}
    for name, p in (("bright matte", 0.0), ("black glossy", 1.0)):
        sc = _box_scene(materials.sample_appearance(np.random.default_rng(1), "diffuse", dark_p=p, glossy_p=p))
        renderer.set_scene(sc)
        fd = frame.render_frame(renderer, sc, 0, seed=3, config=dataclasses.replace(config, ir_spp=2))
        out[name] = (fd, renderer.slot_of_instance[1])
    return out


def _missing(fd: frame.FrameData) -> float:
    return float(np.mean(fd.raw_depth[fd.instances == 1] <= 0))


def test_a_black_box_loses_its_depth_and_a_bright_one_keeps_it(box_frames):
    (bright, bright_slot), (black, black_slot) = box_frames["bright matte"], box_frames["black glossy"]
    assert bright_slot.startswith("diffuse_") and black_slot.startswith(materials.GLOSSY_SLOT + "_")
    box = black.instances == 1
    assert box.sum() > 800 and np.array_equal(box, bright.instances == 1)  # the same pixels, the same labels
    print(f"missing on the box: bright matte {_missing(bright):.3f}, black glossy {_missing(black):.3f}")
    assert _missing(bright) < 0.1 and _missing(black) > 0.25  # measured 0.007 and 0.37 (real D435 black cases ~0.35)
    assert black.rgb[box].mean() < 0.5 * bright.rgb[box].mean()


def test_only_the_plastics_recipe_draws_black_and_glossy_objects():
    def shares(recipe: str) -> tuple[float, float, int]:
        diffuse = [i for seed in range(60) for i in scene.sample_scene(seed, "train", (64, 64), recipe=recipe).instances
                   if i.material == "diffuse"]
        return (np.mean([i.appearance.get("dark", False) for i in diffuse]),
                np.mean([i.appearance.get("finish") == "glossy" for i in diffuse]), len(diffuse))

    dark, glossy, n = shares("varied-plastics")
    assert n > 60 and 0.15 < dark < 0.45 and 0.35 < glossy < 0.65
    assert shares("varied")[:2] == (0.0, 0.0)
