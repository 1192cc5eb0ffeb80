"""Black and glossy plastics (`varied-plastics`): opaque objects whose raw depth has holes where nothing is
transparent, the negatives a segmenter needs so that it does not call every dark object with holes glass."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aispo.synth import frame, materials, meshes, objects, scene, sensor
from aispo.synth.render import Renderer
from tests.synth.scenes import one_object_scene, recipe_instances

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
    looks = {name: materials.sample_appearance(np.random.default_rng(1), "diffuse", dark_p=p, glossy_p=max(p, vivid),
                                               vivid_p=vivid)
             for name, p, vivid in (("bright matte", 0.0, 0.0), ("black glossy", 1.0, 0.0), ("vivid glossy", 0.0, 1.0))}
    looks["black glossy, IR-bright"] = {**looks["black glossy"], "ir_albedo": 0.3}
    for name, appearance in looks.items():
        sc = _box_scene(appearance)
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


def test_a_black_dye_bright_in_near_ir_keeps_its_depth_and_its_colour(box_frames):
    (black, _), (ir_bright, _) = box_frames["black glossy"], box_frames["black glossy, IR-bright"]
    box = black.instances == 1
    print(f"missing on the black box: {_missing(black):.3f}, with near-IR albedo 0.3 {_missing(ir_bright):.3f}")
    assert _missing(ir_bright) < 0.1 < 0.25 < _missing(black)  # measured 0.37 and 0.02
    np.testing.assert_array_equal(ir_bright.rgb, black.rgb)  # the colour render does not see the IR albedo
    assert np.abs(ir_bright.raw_depth[box & (ir_bright.raw_depth > 0)]
                  - ir_bright.gt_depth[box & (ir_bright.raw_depth > 0)]).mean() < 0.01  # its own surface, not a ghost


def _diffuse_objects(recipe: str, scenes: int) -> list[scene.Instance]:
    """The diffuse instances of the first `scenes` training scenes of `recipe`."""
    return recipe_instances(recipe, scenes, "diffuse")


def test_the_dark_recipe_draws_dark_grey_objects_with_a_near_ir_albedo():
    def dark_objects(recipe: str) -> list[scene.Instance]:
        return [i for i in _diffuse_objects(recipe, 80) if i.appearance.get("dark")]

    dark = dark_objects("varied-pet-dark")
    brightness = np.array([i.appearance["texture"].mean() for i in dark])
    ir = np.array([i.appearance["ir_albedo"] for i in dark])
    assert len(dark) > 15 and brightness.max() > 0.1 and brightness.min() < 0.04
    assert 0 <= ir.min() < 0.1 and 0.2 < ir.max() <= 0.3
    before = dark_objects("varied-pet-vivid")
    assert before and all("ir_albedo" not in i.appearance and i.appearance["texture"].mean() < 0.06 for i in before)


def test_only_the_plastics_recipe_draws_black_and_glossy_objects():
    def shares(recipe: str) -> tuple[float, float, int]:
        diffuse = _diffuse_objects(recipe, 60)
        return (np.mean([i.appearance.get("dark", False) for i in diffuse]),
                np.mean([i.appearance.get("finish") == "glossy" for i in diffuse]), len(diffuse))

    dark, glossy, n = shares("varied-plastics")
    assert n > 60 and 0.15 < dark < 0.45 and 0.35 < glossy < 0.65
    assert shares("varied")[:2] == (0.0, 0.0)


def _saturation(rgb: np.ndarray) -> np.ndarray:
    """HSV saturation of (..., 3) colours."""
    rgb = rgb.astype(np.float64)
    return 1 - rgb.min(axis=-1) / np.maximum(rgb.max(axis=-1), 1e-9)


def test_vivid_textures_are_one_saturated_colour_the_procedural_ones_never_reach():
    rng = np.random.default_rng(4)
    vivid = [materials.vivid_texture(rng, 32) for _ in range(40)]
    procedural = [materials.procedural_texture(rng, 32, materials.DIFFUSE_BRIGHTNESS) for _ in range(40)]
    # Saturation of the mean colour, in sRGB as a camera shows it (linear 0.1 is sRGB 0.35).
    srgb = [np.clip(t.mean(axis=(0, 1)), 0, 1) ** (1 / 2.2) for t in vivid + procedural]
    vivid_s, procedural_s = _saturation(np.array(srgb[:40])), _saturation(np.array(srgb[40:]))
    assert vivid_s.min() > 0.5 and np.median(vivid_s) > 0.7
    assert np.median(procedural_s) < 0.45
    assert all(t.std(axis=(0, 1)).max() < 0.05 * t.mean(axis=(0, 1)).max() for t in vivid)  # one colour


def test_a_vivid_box_renders_saturated_and_keeps_its_depth(box_frames):
    (bright, _), (vivid, slot) = box_frames["bright matte"], box_frames["vivid glossy"]
    box = vivid.instances == 1
    assert slot.startswith(materials.GLOSSY_SLOT + "_")
    measured, plain = (float(np.median(_saturation(fd.rgb[box]))) for fd in (vivid, bright))
    print(f"vivid box: median saturation {measured:.2f} (bright matte {plain:.2f}), missing {_missing(vivid):.3f}")
    assert measured > 0.5 and plain < 0.4  # measured 0.70 and 0.35
    assert _missing(vivid) < 0.15  # an opaque plastic in a saturated colour still returns the dots


def test_only_the_vivid_recipe_draws_vivid_objects():
    def share(recipe: str) -> float:
        return float(np.mean([i.appearance.get("vivid", False) for i in _diffuse_objects(recipe, 60)]))

    assert 0.2 < share("varied-pet-vivid") < 0.5  # 0.5 of the diffuse objects that are not dark (0.3)
    assert share("varied-pet-finish") == 0.0


def test_the_plain_recipe_draws_untextured_unsaturated_objects():
    diffuse = _diffuse_objects("varied-pet-plain", 80)
    plain = [i for i in diffuse if i.appearance.get("plain")]
    assert len(diffuse) > 60 and 0.12 < len(plain) / len(diffuse) < 0.4  # 0.7 * 0.7 * 0.5 = 0.245 of them
    for inst in plain:
        texture = inst.appearance["texture"]
        assert texture.std(axis=(0, 1)).max() < 0.03 * texture.max()  # one colour, a faint mottle
        assert np.median(_saturation(texture.reshape(-1, 3))) < 0.5  # linear: sRGB saturation 0.2 is ~0.45 here
    assert not any(i.appearance.get("plain") for i in _diffuse_objects("varied-pet-dark", 40))
