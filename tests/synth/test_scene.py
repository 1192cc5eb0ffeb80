"""Scene sampling: deterministic, in the documented ranges, objects on the table and apart."""

from __future__ import annotations

import numpy as np

from aispo.synth import materials, scene
from aispo.synth.objects import grasp_width
from aispo.synth.render import world_vertices
from tests.synth.scenes import recipe_instances


def test_same_seed_same_scene():
    a, b = scene.sample_scene(42, "train", (64, 64)), scene.sample_scene(42, "train", (64, 64))
    assert [i.shape.category for i in a.instances] == [i.shape.category for i in b.instances]
    assert np.array_equal(a.cameras[0].pose, b.cameras[0].pose)
    assert np.array_equal(a.instances[0].shape.vertices, b.instances[0].shape.vertices)
    c = scene.sample_scene(43, "train", (64, 64))
    assert not np.array_equal(a.cameras[0].pose, c.cameras[0].pose)


def test_scenes_stay_in_the_documented_ranges():
    for seed in range(40):
        sc = scene.sample_scene(seed, "test", (96, 128), views=2)
        assert 1 <= len(sc.instances) <= scene.OBJECT_COUNT[1]
        assert any(i.material == "transparent" for i in sc.instances)
        for material in materials.MATERIAL_CLASSES:
            assert sum(i.material == material for i in sc.instances) <= materials.SLOT_COUNT[material]
        placed = []
        for inst in sc.instances:
            world = world_vertices(inst.shape.vertices, inst.pose)
            assert abs(world[:, 2].min() - scene.LIFT_M) < 1e-5  # resting 0.5 mm above the table
            placed.append(world)
        for cam in sc.cameras:
            R = cam.pose[:3, :3]
            assert np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0
            forward = R[:, 2]
            elevation = np.degrees(np.arcsin(-forward[2]))
            assert 29 < elevation < 81
            hfov = np.degrees(2 * np.arctan(cam.size[1] / 2 / cam.K[0, 0]))
            assert 63.9 < hfov < 72.1
            assert cam.K[0, 0] == cam.K[1, 1]


def test_look_at_uses_opencv_axes():
    pose = scene.look_at(np.array([0, 0, 1.0]), np.array([0.0, 0.001, 0]))
    assert np.allclose(pose[:3, 2], [0, 0.001, -1], atol=1e-3)  # z forward (down to the table)
    pose = scene.look_at(np.array([-1.0, 0, 0]), np.array([0.0, 0, 0]))
    assert np.allclose(pose[:3, 0], [0, -1, 0])  # x right: looking along +x with z up, right is -y
    assert np.allclose(pose[:3, 1], [0, 0, -1])  # y down


def test_grasp_recipe_gives_glass_and_metal_objects_the_gripper_can_span():
    counts = dict.fromkeys(materials.MATERIAL_CLASSES, 0)
    for seed in range(60):
        sc = scene.sample_scene(seed, "test", (64, 64), recipe="grasp")
        assert scene.GRASP_OBJECT_COUNT[0] - 1 <= len(sc.instances) <= scene.GRASP_OBJECT_COUNT[1]
        for inst in sc.instances:
            counts[inst.material] += 1
            assert grasp_width(inst.shape) <= scene.GRASP_MAX_WIDTH_M
            assert inst.shape.category in scene.GRASP_CATEGORIES[inst.shape.family]
            assert inst.shape.params["band"] in (1, 4, 8)  # still the test split's novel shapes
    # both graspable materials in quantity: the benchmark needs >= 100 targets of each
    assert counts["transparent"] > 100 and counts["specular"] > 100
    assert counts["diffuse"] < counts["specular"]


def test_hard_grasp_recipe_packs_more_objects_touching_and_lying():
    def stats(recipe: str) -> tuple[float, float, float]:
        counts, lying, gaps = [], 0, []
        for seed in range(40):
            sc = scene.sample_scene(seed, "test", (64, 64), recipe=recipe)
            counts.append(len(sc.instances))
            lying += sum(inst.shape.lying for inst in sc.instances)
            xy = np.array([inst.pose[:2, 3] for inst in sc.instances])
            gaps += [np.sort(np.linalg.norm(xy - p, axis=1))[1] for p in xy]  # distance to the nearest neighbour
        return float(np.mean(counts)), lying / sum(counts), float(np.median(gaps))

    easy, hard = stats("grasp"), stats("grasp-hard")
    assert hard[0] >= easy[0] + 1.5  # more objects per scene (measured: 6.8 against 4.8)
    assert hard[1] > easy[1]  # more of them lying
    assert hard[2] < 0.8 * easy[2]  # packed closer


def test_grasp_width_of_a_lying_object_is_across_its_axis():
    from aispo.synth import objects

    rng = np.random.default_rng(3)
    shape = objects.make_object(rng, "metal", "train", categories=("can",))
    radius = shape.params["radius"]
    standing = objects.grasp_width(shape)
    shape.lying = True
    assert abs(standing - 2 * radius) < 1e-3 and abs(objects.grasp_width(shape) - 2 * radius) < 1e-3


def test_unknown_recipe_and_foreign_category_are_refused():
    import pytest

    from aispo.synth import objects

    with pytest.raises(ValueError, match="unknown scene recipe 'shelf'"):
        scene.sample_scene(0, "train", (64, 64), recipe="shelf")
    with pytest.raises(ValueError, match="not in family metal"):
        objects.make_object(np.random.default_rng(0), "metal", "train", categories=("cup",))


def test_upright_recipe_holds_more_standing_bottles_jars_cups_and_tumblers():
    def share(recipe: str) -> float:
        upright = glass = 0
        for inst in recipe_instances(recipe, 60, "transparent"):
            glass += 1
            upright += inst.shape.category in ("bottle", "jar", "cup", "tumbler") and not inst.shape.lying
        return upright / glass

    varied, upright = share("varied"), share("varied-upright")
    assert upright > 1.5 * varied and upright > 0.45  # measured: 0.55 against 0.26 over 60 scenes


def test_pet_recipe_makes_half_the_glassware_thin_plastic_and_leaves_the_others_glass():
    def thin_share(recipe: str) -> float:
        glass = [inst for inst in recipe_instances(recipe, 40) if inst.shape.family == "glassware"]
        return float(np.mean([inst.shape.params.get("thin_plastic", False) for inst in glass]))

    assert 0.35 < thin_share("varied-pet") < 0.65  # measured 0.48 over 40 scenes
    assert thin_share("varied") == thin_share("varied-plastics") == 0.0


def test_narrow_object_recipes_never_run_out_of_draws():
    """Only ~14 % of glassware draws are narrow enough for the gripper; seed 12 of `grasp-hard` once failed."""
    sc = scene.sample_scene(12, "train", (64, 64), recipe="grasp-hard")
    assert all(grasp_width(inst.shape) <= scene.GRASP_MAX_WIDTH_M for inst in sc.instances)


def test_every_view_stands_in_front_of_the_wall():
    """The wall faces a scene's first view; the others, drawn around the objects, are drawn again where they would
    stand behind it or straddle it with the IR rig (7 % of the walled views before: frames of a wall's back or
    without depth)."""
    walled = 0
    for seed in range(60):
        sc = scene.sample_scene(seed, "train", (60, 80), views=4, recipe="varied")
        if sc.wall is None:
            continue
        walled += 1
        for camera in sc.cameras:
            in_front = float(np.dot(camera.pose[:3, 3] - sc.wall["center"], sc.wall["normal"]))
            assert in_front >= scene.WALL_CLEARANCE_M, (seed, in_front)
    assert walled > 25


def test_the_area_light_keeps_out_of_every_views_line_of_sight():
    """The light is drawn 1-2 m from the objects, a camera up to 1.5 m from them: in ~10 % of the scenes it hung
    between a view and the table or around the camera (a frame of the lamp's back). It is drawn again there."""
    for seed in range(80):
        sc = scene.sample_scene(seed, "train", (60, 80), views=4, recipe="varied")
        centroid = np.mean([inst.pose[:3, 3] for inst in sc.instances], axis=0)
        center = np.asarray(sc.light["center"])
        for camera in sc.cameras:
            eye = camera.pose[:3, 3]
            sight = centroid - eye
            along = np.clip(np.dot(center - eye, sight) / np.dot(sight, sight), 0, 1)
            gap = np.linalg.norm(eye + along * sight - center) - sc.light["size"] / np.sqrt(2)
            assert gap >= scene.LIGHT_CLEARANCE_M, (seed, gap)
