"""Procedural meshes are watertight with outward normals; test shapes never come from train's bands."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from aispo.synth import meshes, objects


@pytest.mark.parametrize("family", sorted(objects.CATEGORIES))
def test_every_family_gives_watertight_outward_meshes(family):
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(80):
        shape = objects.make_object(rng, family, "train")
        seen.add(shape.category)
        v, f = meshes.merge_duplicates(shape.vertices, shape.faces)
        mesh = trimesh.Trimesh(v, f, process=False)
        assert mesh.is_watertight and mesh.is_winding_consistent, shape.category
        assert meshes.signed_volume(v, f) > 0, shape.category
        assert shape.vertices.dtype == np.float32 and shape.faces.dtype == np.int32
        assert abs(float(shape.vertices[:, 2].min())) < 1e-6  # stands on z = 0
        assert 0.005 < float(shape.vertices[:, 2].max()) <= 0.31  # 5 mm (a lid) .. 30 cm tall
    assert seen == set(objects.CATEGORIES[family])


def test_thin_walls_are_thin():
    z = np.linspace(0, 0.1, 8)
    profile = meshes.thin_wall(np.stack([np.full_like(z, 0.04), z], 1), wall=0.002, base=0.005)
    v, f = meshes.merge_duplicates(*meshes.revolve(profile, 32))
    # volume of a 2 mm wall and 5 mm base, minus nothing else: far less than the solid cylinder
    solid = np.pi * 0.04 ** 2 * 0.1
    assert 0.05 * solid < meshes.signed_volume(v, f) < 0.2 * solid


def test_test_split_shape_codes_never_occur_in_train_or_val():
    rng = np.random.default_rng(1)
    train = [objects.shape_code(rng, "train")[0] for _ in range(2000)]
    val = [objects.shape_code(rng, "val")[0] for _ in range(500)]
    test = [objects.shape_code(rng, "test")[0] for _ in range(2000)]
    assert {objects.split_of_code(c) for c in train + val} == {"train/val"}
    assert {objects.split_of_code(c) for c in test} == {"test"}
    # and the codes are separated by a margin, not just by a boundary
    gaps = np.abs(np.subtract.outer(np.array(test), np.array(train)))
    assert gaps.min() > 0.003


def test_unknown_split_and_family_are_refused():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="unknown split 'novel'"):
        objects.shape_code(rng, "novel")
    with pytest.raises(ValueError, match="unknown family 'wood'"):
        objects.make_object(rng, "wood", "train")


def test_vertex_normals_point_outwards_on_a_sphere():
    v, f = meshes.icosphere(2)
    n = meshes.vertex_normals(v, f)
    assert np.all(np.einsum("ij,ij->i", n, v) > 0.99)


@pytest.mark.parametrize("open_top", [True, False])
def test_hollow_boxes_are_closed_thin_shells(open_top):
    size, wall = (0.1, 0.08, 0.03), 0.002
    v, f = meshes.merge_duplicates(*meshes.hollow_box(size, wall, open_top))
    mesh = trimesh.Trimesh(v, f, process=False)
    assert mesh.is_watertight and mesh.is_winding_consistent
    inner = (0.1 - 2 * wall) * (0.08 - 2 * wall) * (0.03 - (wall if open_top else 2 * wall))
    assert meshes.signed_volume(v, f) == pytest.approx(0.1 * 0.08 * 0.03 - inner, rel=1e-4)
    with pytest.raises(ValueError, match="too thick"):
        meshes.hollow_box((0.01, 0.01, 0.01), 0.006, open_top)


def test_thin_plastic_glassware_is_watertight_with_clear_plastic_walls():
    rng = np.random.default_rng(2)
    seen = set()
    for _ in range(80):
        shape = objects.make_object(rng, "glassware", "train", thin_plastic=True)
        seen.add(shape.category)
        lo, hi = objects.THIN_PLASTIC_WALL_M
        assert shape.params["thin_plastic"] and lo <= shape.params["wall"] <= hi, shape.category
        v, f = meshes.merge_duplicates(shape.vertices, shape.faces)
        mesh = trimesh.Trimesh(v, f, process=False)
        assert mesh.is_watertight and meshes.signed_volume(v, f) > 0, shape.category
    assert seen == set(objects.CATEGORIES["glassware"])
    with pytest.raises(ValueError, match="for glassware, not metal"):
        objects.make_object(rng, "metal", "train", thin_plastic=True)


def test_thin_plastic_draws_the_same_shape_with_thinner_walls():
    glass = objects.make_object(np.random.default_rng(7), "glassware", "train", categories=("bottle",))
    plastic = objects.make_object(np.random.default_rng(7), "glassware", "train", categories=("bottle",),
                                  thin_plastic=True)
    assert plastic.params["height"] == glass.params["height"] and plastic.params["radius"] == glass.params["radius"]
    assert plastic.params["wall"] < 0.4 * glass.params["wall"]
    outer = lambda s: np.max(np.linalg.norm(s.vertices[:, :2], axis=1))  # noqa: E731
    assert abs(outer(plastic) - outer(glass)) < 1e-6  # the walls grow inwards: the same outside


def test_neck_finish_thickens_only_a_plastic_bottles_neck():
    plain = objects.make_object(np.random.default_rng(7), "glassware", "train", categories=("bottle",),
                                thin_plastic=True)
    finished = objects.make_object(np.random.default_rng(7), "glassware", "train", categories=("bottle",),
                                   thin_plastic=True, neck_finish=True)
    lo, hi = objects.NECK_FINISH_WALL_M
    assert lo <= finished.params["neck_wall"] <= hi and "neck_wall" not in plain.params
    assert finished.params["wall"] == plain.params["wall"] and finished.params["height"] == plain.params["height"]
    v, f = meshes.merge_duplicates(finished.vertices, finished.faces)
    assert trimesh.Trimesh(v, f, process=False).is_watertight
    p = finished.params
    neck_base = p["height"] - p["neck_height"]

    def innermost_radius(shape, z_lo, z_hi):  # the inner wall's radius in a height range (the axis excluded)
        r = np.linalg.norm(shape.vertices[:, :2], axis=1)
        z = shape.vertices[:, 2]
        return r[(z > z_lo) & (z < z_hi) & (r > 1e-3)].min()

    neck = (neck_base + 0.002, p["height"] - 0.001)
    assert innermost_radius(finished, *neck) == pytest.approx(p["neck_radius"] - p["neck_wall"], abs=2e-4)
    assert innermost_radius(plain, *neck) == pytest.approx(p["neck_radius"] - p["wall"], abs=2e-4)
    body = (0.01, 0.5 * neck_base)
    assert innermost_radius(finished, *body) == pytest.approx(innermost_radius(plain, *body), abs=1e-9)
    # glass bottles and the other glassware ignore it, and draw what they drew
    glass = objects.make_object(np.random.default_rng(7), "glassware", "train", categories=("bottle",),
                                neck_finish=True)
    assert "neck_wall" not in glass.params
    cup = objects.make_object(np.random.default_rng(7), "glassware", "train", categories=("cup",), thin_plastic=True,
                              neck_finish=True)
    assert np.array_equal(cup.vertices, objects.make_object(np.random.default_rng(7), "glassware", "train",
                                                            categories=("cup",), thin_plastic=True).vertices)


def as_solid(shape):
    return trimesh.Trimesh(*meshes.merge_duplicates(shape.vertices, shape.faces), process=False)


@pytest.mark.parametrize("seed", [7, 8, 9])
def test_finish_shoulder_runs_the_thick_finish_down_the_shoulder(seed):
    def bottle(**kw):
        return objects.make_object(np.random.default_rng(seed), "glassware", "train", categories=("bottle",),
                                   thin_plastic=True, neck_finish=True, **kw)

    finished, shouldered = bottle(), bottle(finish_shoulder=(0.5, 1.0))
    p, q = finished.params, shouldered.params
    for key in ("height", "radius", "neck_radius", "neck_height", "shoulder_height", "wall", "neck_wall"):
        assert q[key] == p[key]  # the same bottle: the share is drawn after everything the finish drew
    shoulder_top = p["height"] - p["neck_height"]
    assert p["neck_base"] == pytest.approx(shoulder_top, abs=1e-6)
    lowest, highest = shoulder_top - p["shoulder_height"], shoulder_top - 0.5 * p["shoulder_height"]
    assert lowest - 1e-6 <= q["neck_base"] <= highest + 1e-6
    assert as_solid(shouldered).is_watertight
    # the thicker upper shoulder holds more plastic: at least a third of what the extra thickness over that much
    # of the shoulder's outer area would add (the shoulder narrows towards the neck)
    extra = (q["neck_wall"] - q["wall"]) * 2 * np.pi * q["neck_radius"] * (shoulder_top - q["neck_base"])
    assert as_solid(shouldered).volume - as_solid(finished).volume > extra / 3
