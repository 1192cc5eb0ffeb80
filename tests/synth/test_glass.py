"""The point of the simulator: glass pixels in the raw depth are wrong or missing far more often than table
pixels, because the projector pattern lands on the table behind the glass."""

from __future__ import annotations

import contextlib
import dataclasses

import numpy as np
import pytest

from aispo.synth import frame, meshes, objects, scene, sensor
from aispo.synth.render import Renderer
from tests.synth.scenes import one_object_scene, recipe_instances


def _tumbler(radius_m: float, wall_m: float, base_m: float) -> scene.Instance:
    """A clear 12 cm tall straight tumbler standing on the table."""
    z = np.linspace(0, 0.12, 12)
    profile = meshes.thin_wall(np.stack([np.full_like(z, radius_m), z], 1), wall=wall_m, base=base_m)
    vertices, faces = meshes.revolve(profile, 64)
    shape = objects.ObjectShape("tumbler", "glassware", vertices, faces, {"height": 0.12})
    pose = np.eye(4)
    pose[2, 3] = scene.LIFT_M
    return scene.Instance(1, shape, "transparent", {"tint": [1.0, 1.0, 1.0]}, pose)


def _big_glass_scene(size: tuple[int, int]) -> scene.Scene:
    """One 12 cm wide tumbler in the middle of a textured table, seen from 0.35 m at 55 degrees."""
    return one_object_scene(_tumbler(0.06, 0.002, 0.006), size, 0.35, 55, 0.05, (0.3, 0.8), seed=3)


SIZE = (128, 128)


@contextlib.contextmanager
def _restoring(renderer: Renderer, fixture_scene: scene.Scene):
    """Lets a test load its own scenes into the module's renderer; the fixture's scene is back afterwards (the
    module's other tests render it with this renderer)."""
    try:
        yield
    finally:
        renderer.set_scene(fixture_scene)


@pytest.fixture(scope="module")
def glass_renderer() -> tuple[Renderer, scene.Scene]:
    config = sensor.StereoConfig()
    renderer = Renderer(SIZE, sensor.pattern_for(SIZE[1], config, 0), config.projector_fov_deg, rgb_spp=4)
    sc = _big_glass_scene(SIZE)
    renderer.set_scene(sc)
    return renderer, sc


@pytest.fixture(scope="module")
def glass_frame(glass_renderer) -> frame.FrameData:
    renderer, sc = glass_renderer
    return frame.render_frame(renderer, sc, 0, seed=11, config=dataclasses.replace(sensor.StereoConfig(), ir_spp=2))


def _bad_fraction(fd: frame.FrameData, pixels: np.ndarray) -> float:
    """Fraction of `pixels` whose raw depth is missing or more than 1 cm off the ground truth."""
    raw, gt = fd.raw_depth[pixels], fd.gt_depth[pixels]
    return float(np.mean((raw <= 0) | (np.abs(raw - gt) > 0.01)))


def test_glass_is_wrong_or_missing_far_more_often_than_the_table(glass_frame):
    fd = glass_frame
    glass = fd.instances == 1
    table = (fd.instances == 0) & (fd.gt_depth > 0)
    assert glass.sum() > 1000 and table.sum() > 5000  # a big object, a big table
    bad_glass, bad_table = _bad_fraction(fd, glass), _bad_fraction(fd, table)
    print(f"bad glass {bad_glass:.3f} bad table {bad_table:.3f} glass px {glass.sum()}")
    assert bad_glass > 0.7, bad_glass
    assert bad_table < 0.2, bad_table
    assert bad_glass > 4 * bad_table


def test_present_glass_depth_is_mostly_the_table_behind(glass_frame):
    """Where the sensor reports depth on the glass, it is mostly farther than the glass surface (it sees the
    pattern on the table through the glass), as real RealSense cameras do."""
    fd = glass_frame
    glass = (fd.instances == 1) & (fd.raw_depth > 0)
    assert glass.sum() > 200
    assert np.mean(fd.raw_depth[glass] > fd.gt_depth[glass] + 0.01) > 0.5


def test_scattering_glass_shows_the_dots_on_its_surface(glass_renderer, glass_frame):
    """With `glass_scatter` the projector's dots also appear on the glass itself: the IR camera sees more light
    on it, and more of its raw depth is the glass's own (within 1 cm), less the table behind."""
    renderer, sc = glass_renderer
    config = dataclasses.replace(sensor.StereoConfig(), ir_spp=2, glass_scatter=(0.5, 0.5))
    scattering = frame.render_frame(renderer, sc, 0, seed=11, config=config)
    assert scattering.glass_scatter == 0.5 and glass_frame.glass_scatter == 0.0
    glass = glass_frame.instances == 1
    right = [np.mean(np.abs(fd.raw_depth[glass] - fd.gt_depth[glass]) <= 0.01) for fd in (glass_frame, scattering)]
    print(f"glass pixels within 1 cm: {right[0]:.3f} without scattering, {right[1]:.3f} with")
    assert right[1] > right[0] + 0.1
    table = (glass_frame.instances == 0) & (glass_frame.gt_depth > 0)
    assert abs(_bad_fraction(scattering, table) - _bad_fraction(glass_frame, table)) < 0.05  # the table as before


def _table_depth_by_metering(renderer: Renderer, fixture_scene: scene.Scene, sc: scene.Scene
                             ) -> tuple[np.ndarray, dict[str, float]]:
    """The left IR camera's lamp pixels for `sc`'s view, and the share of its table pixels with raw depth when
    the exposure is metered without them, on everything, and as `render_frame` does."""
    config = dataclasses.replace(sensor.StereoConfig(), ir_spp=2)
    rig = sensor.ir_rig(sc.cameras[0], config)
    with _restoring(renderer, fixture_scene):
        renderer.set_scene(sc)
        lamps = renderer.lamp_pixels(rig)
        fd = frame.render_frame(renderer, sc, 0, seed=11, config=config)
        ir = renderer.render_ir_pair(rig, sc.ir["projector_power"], sc.ir["ambient"], config.ir_spp, 23,
                                     sc.ir["lamp_ir"])
    table = (fd.instances == 0) & (fd.gt_depth > 0) & (fd.gt_depth < 2.5)  # not the lamp
    assert table.mean() > 0.5
    shares = {}
    for name, metering in (("without lamps", lamps), ("on everything", None)):
        left, right = sensor.expose(ir[0], ir[1], np.random.default_rng(3), 1.0, 1.0, config, metering)
        shares[name] = float((sensor.stereo_depth(left, right, rig, config, SIZE)[table] > 0).mean())
    shares["render_frame"] = float((fd.raw_depth[table] > 0).mean())
    print(f"table pixels with depth: {shares}")
    return lamps, shares


def test_a_lamp_in_view_leaves_the_table_its_depth(glass_renderer):
    """A low lamp behind the scene, seen by the IR camera: its pixels (and the sky's) are found by ray casting and
    left out of the auto-exposure, so the table keeps its depth; metered on them too, the projector's dots sink
    toward the noise and most of the table loses its depth (frames without depth in the engine's data before)."""
    renderer, fixture_scene = glass_renderer
    camera = scene.Camera(scene.look_at(np.array([-1.2, 0, 0.7]), np.zeros(3)), fixture_scene.cameras[0].K, SIZE)
    sc = dataclasses.replace(fixture_scene, cameras=[camera], ir={**fixture_scene.ir, "lamp_ir": 0.2},
                             light={"center": [1.0, 0.0, 0.45], "size": 0.5, "radiance": [16.0] * 3})
    lamps, shares = _table_depth_by_metering(renderer, fixture_scene, sc)  # measured: 0.80 / 0.40 / 0.81
    assert 0.1 < lamps.mean() < 0.5
    assert shares["render_frame"] > 0.7 and shares["without lamps"] > 0.7
    assert shares["on everything"] < shares["without lamps"] - 0.2


def test_a_lamps_glint_on_metal_is_left_out_of_the_exposure(glass_renderer):
    """A polished metal plate on the table seen from above, the lamp mirrored in it: the plate's pixels that mirror
    the lamp are lamp pixels too (one mirror bounce), so the glint does not set the IR exposure."""
    renderer, fixture_scene = glass_renderer
    profile = np.array([[0.0, 0.0], [0.15, 0.0], [0.15, 0.004], [0.0, 0.004]])
    vertices, faces = meshes.revolve(profile, 48)
    plate = scene.Instance(1, objects.ObjectShape("plate", "metal", vertices, faces, {"height": 0.004}),
                           "specular", {"alpha": 0.02, "tint": [1.0, 1.0, 1.0]}, np.eye(4))
    camera = scene.Camera(scene.look_at(np.array([0.05, 0.0, 1.2]), np.zeros(3)), fixture_scene.cameras[0].K,
                          SIZE)
    sc = dataclasses.replace(fixture_scene, instances=[plate], cameras=[camera],
                             ir={**fixture_scene.ir, "lamp_ir": 0.2},
                             light={"center": [-0.08, 0.0, 2.0], "size": 0.7, "radiance": [25.0] * 3})
    lamps, shares = _table_depth_by_metering(renderer, fixture_scene, sc)  # measured: 1.00 / 0.05 / 1.00
    assert lamps.mean() > 0.01
    assert shares["render_frame"] > 0.7 and shares["without lamps"] > 0.7
    assert shares["on everything"] < shares["without lamps"] - 0.2


def test_scatter_range_is_drawn_per_frame_and_recorded():
    config = dataclasses.replace(sensor.StereoConfig(), glass_scatter=(0.1, 0.4))
    draws = {frame.glass_scatter(config, seed) for seed in range(20)}
    assert len(draws) == 20 and all(0.1 <= d <= 0.4 for d in draws)
    assert frame.glass_scatter(config, 3) == frame.glass_scatter(config, 3)
    assert frame.glass_scatter(sensor.StereoConfig(), 3) == 0.0


def _tumbler_scene(wall_m: float) -> scene.Scene:
    """A 9 cm wide tumbler with `wall_m` walls seen from 0.4 m at 45 degrees."""
    return one_object_scene(_tumbler(0.045, wall_m, max(wall_m, 0.001)), SIZE, 0.4, 45, 0.05, (0.3, 0.8), seed=3)


def test_thin_plastic_reads_through_to_the_table_more_exactly_and_shows_less_than_glass(glass_renderer):
    """Clear plastic's 0.4-0.8 mm walls bend the projector's rays and the view behind less than 2 mm glass."""
    renderer, big_glass = glass_renderer
    config = dataclasses.replace(sensor.StereoConfig(), ir_spp=2)
    glass = _tumbler_scene(0.002)
    scenes = {"table": dataclasses.replace(glass, instances=[]), "glass": glass,
              "plastic": _tumbler_scene(objects.THIN_PLASTIC_WALL_M[0])}
    frames = {}
    with _restoring(renderer, big_glass):
        for name, sc in scenes.items():
            renderer.set_scene(sc)
            frames[name] = frame.render_frame(renderer, sc, 0, seed=11, config=config)
    table = frames["table"]
    stats = {}
    for name in ("glass", "plastic"):
        fd = frames[name]
        pixels = fd.instances == 1
        present = pixels & (fd.raw_depth > 0)
        through = np.mean(np.abs(fd.raw_depth[present] - table.gt_depth[present]) < 0.01)
        shows = np.abs(fd.rgb[pixels].astype(np.float32) - table.rgb[pixels]).mean()
        stats[name] = (float(through), float(shows))
    print("read through within 1 cm, RGB difference to the empty table (DN):", stats)
    # measured: glass 0.66 / 9.7 DN, plastic 0.81 / 8.4 DN
    assert stats["plastic"][0] > stats["glass"][0] + 0.08
    assert stats["plastic"][1] < 0.95 * stats["glass"][1]


def test_thin_plastic_scatter_applies_to_thin_walled_objects_only(glass_renderer, glass_frame):
    """`thin_plastic_scatter` sets the projector-light albedo of the thin-walled plastic objects alone: a glass
    tumbler renders as before, a plastic one as if nothing scattered, while glass keeps scattering."""
    renderer, big_glass = glass_renderer
    scattering = dataclasses.replace(sensor.StereoConfig(), ir_spp=2, glass_scatter=(0.5, 0.5))
    plastic_off = dataclasses.replace(scattering, thin_plastic_scatter=(0.0, 0.0))
    glass = frame.render_frame(renderer, big_glass, 0, seed=11, config=scattering)
    glass_plastic_off = frame.render_frame(renderer, big_glass, 0, seed=11, config=plastic_off)
    assert np.array_equal(glass.ir_left, glass_plastic_off.ir_left)  # no thin-walled object in the scene
    assert glass_plastic_off.thin_plastic_scatter == 0.0 and glass.thin_plastic_scatter is None
    plastic = _tumbler_scene(objects.THIN_PLASTIC_WALL_M[0])
    plastic.instances[0].shape.params["thin_plastic"] = True
    no_scatter = dataclasses.replace(scattering, glass_scatter=(0.0, 0.0))
    with _restoring(renderer, big_glass):
        renderer.set_scene(plastic)
        frames = {name: frame.render_frame(renderer, plastic, 0, seed=11, config=config)
                  for name, config in (("scatters", scattering), ("off", plastic_off), ("none", no_scatter))}
    assert np.array_equal(frames["off"].ir_left, frames["none"].ir_left)
    pixels = frames["none"].instances == 1
    right = {name: float(np.mean(np.abs(fd.raw_depth[pixels] - fd.gt_depth[pixels]) <= 0.01))
             for name, fd in frames.items()}
    print(f"plastic tumbler pixels within 1 cm: {right}")
    assert right["scatters"] > right["off"] + 0.1


def _pet_bottle_scene(finish: bool) -> scene.Scene:
    """A thin-walled plastic bottle (with or without a thick neck finish) from 0.35 m at 35 degrees."""
    neck_wall = objects.NECK_FINISH_WALL_M if finish else None
    profile, params = objects.bottle(np.random.default_rng(5), 0.5, objects.THIN_PLASTIC_WALL_M, neck_wall)
    vertices, faces = meshes.revolve(profile, 48)
    shape = objects.ObjectShape("bottle", "glassware", vertices, faces, {**params, "thin_plastic": True})
    pose = np.eye(4)
    pose[2, 3] = scene.LIFT_M
    inst = scene.Instance(1, shape, "transparent", {"tint": [1.0, 1.0, 1.0]}, pose)
    return one_object_scene(inst, SIZE, 0.35, 35, 0.08, (0.3, 0.8), seed=3)


def _neck_and_body_right(renderer, sc: scene.Scene, config: sensor.StereoConfig) -> list[float]:
    """Fractions of the bottle's top quarter (in the image) and of the rest whose raw depth is within 1 cm."""
    fd = frame.render_frame(renderer, sc, 0, seed=11, config=config)
    pixels = fd.instances == 1
    rows = np.flatnonzero(pixels.any(axis=1))
    neck = pixels.copy()
    neck[rows[0] + (rows[-1] - rows[0]) // 4:] = False
    right = np.abs(fd.raw_depth - fd.gt_depth) <= 0.01
    return [float(right[m].mean()) for m in (neck, pixels & ~neck)]


def test_a_plastic_bottles_neck_finish_returns_its_own_depth_where_its_body_does_not(glass_renderer):
    """`varied-pet-finish`: a thin PET bottle whose body does not scatter the dots (thin plastic scatter 0) but
    whose thick neck finish does (the glass's draw, or its own `neck_scatter`) returns depth on its neck, as the
    real D435 does."""
    renderer, big_glass = glass_renderer
    config = dataclasses.replace(sensor.StereoConfig(), ir_spp=2, glass_scatter=(0.5, 0.5),
                                 thin_plastic_scatter=(0.0, 0.0))
    stats = {}
    with _restoring(renderer, big_glass):
        for finish in (False, True):
            renderer.set_scene(sc := _pet_bottle_scene(finish))
            stats[finish] = _neck_and_body_right(renderer, sc, config)
        for name, albedo in (("neck off", 0.0), ("neck 1.0", 1.0)):
            stats[name] = _neck_and_body_right(renderer, sc, dataclasses.replace(config, neck_scatter=(albedo, albedo)))
    print("within 1 cm (top quarter, rest): without the neck finish, with it, its scatter 0 and 1:", stats)
    # measured: without 0.0 / 0.02, with 0.43 / 0.02
    assert stats[True][0] > stats[False][0] + 0.25
    assert abs(stats[True][1] - stats[False][1]) < 0.03 and stats[True][1] < 0.1
    assert stats["neck off"][0] < stats[True][0] - 0.25  # --neck-scatter 0: the finish scatters nothing
    assert stats["neck 1.0"][0] > stats[True][0]  # albedo 1 against the glass's 0.5: measured 0.45 against 0.43
    assert frame.neck_scatter(config, 3) is None
    assert 0.3 <= frame.neck_scatter(dataclasses.replace(config, neck_scatter=(0.3, 0.8)), 3) <= 0.8


def test_a_tint_darkens_glass_at_every_refraction_and_the_clear_recipe_leaves_most_glass_untinted(glass_renderer):
    """Mitsuba applies a dielectric's `specular_transmittance` at every refraction, four times through a tumbler's
    two walls: tint 0.85 shows as ~0.85**4 of the light (0.52, sRGB ~0.74;
    measured 0.80 here) where clear glass loses a few per cent.
    The engine's glass rendered darker than what lay around it, real clear plastic brighter
    (`benchmarks/glass_brightness.py`); `varied-pet-clear` draws 70 % of its transparent objects untinted."""
    renderer, fixture_scene = glass_renderer
    brightness = {}
    config = dataclasses.replace(sensor.StereoConfig(), ir_spp=2)
    with _restoring(renderer, fixture_scene):
        for tint in (1.0, 0.85):
            tumbler = dataclasses.replace(_tumbler(0.06, 0.002, 0.006), appearance={"tint": [tint] * 3})
            sc = one_object_scene(tumbler, SIZE, 0.35, 55, 0.05, (0.3, 0.8), seed=3)
            renderer.set_scene(sc)
            fd = frame.render_frame(renderer, sc, 0, seed=11, config=config)
            brightness[tint] = float(fd.rgb[fd.instances == 1].mean())
    print(f"mean sRGB of the glass: clear {brightness[1.0]:.1f}, tint 0.85 {brightness[0.85]:.1f}")
    assert brightness[0.85] < 0.9 * brightness[1.0]

    def clear_share(recipe: str) -> float:
        tints = [i.appearance["tint"] for i in recipe_instances(recipe, 40, "transparent")]
        assert len(tints) > 60
        return float(np.mean([t == [1.0, 1.0, 1.0] for t in tints]))

    assert 0.55 < clear_share("varied-pet-clear") < 0.85
    assert clear_share("varied-pet-plain") == 0.0


def test_hazy_glass_whitens_in_colour_and_leaves_the_ir_as_it_was(glass_renderer):
    """`varied-pet-haze`: a white scattering layer of weight `haze` on glass (`Renderer(hazy_glass=True)`) makes
    clear glass on a dark table brighter than the table in colour, as real clear plastic is; the IR pair, and so
    the raw depth, stay those of clear glass. At haze 0 the hazy renderer draws what the plain one does."""
    plain, fixture_scene = glass_renderer
    config = dataclasses.replace(sensor.StereoConfig(), ir_spp=2)
    hazy = Renderer(SIZE, sensor.pattern_for(SIZE[1], config, 0), config.projector_fov_deg, rgb_spp=4,
                    hazy_glass=True)
    frames = {}
    with _restoring(plain, fixture_scene):
        for name, renderer, haze in (("plain", plain, None), ("haze 0", hazy, 0.0), ("haze 0.2", hazy, 0.2)):
            appearance = {"tint": [1.0] * 3, **({} if haze is None else {"haze": haze})}
            tumbler = dataclasses.replace(_tumbler(0.06, 0.002, 0.006), appearance=appearance)
            sc = one_object_scene(tumbler, SIZE, 0.35, 55, 0.05, (0.05, 0.15), seed=3)
            renderer.set_scene(sc)
            frames[name] = frame.render_frame(renderer, sc, 0, seed=11, config=config)
    glass = frames["plain"].instances == 1
    contrast = {name: float(fd.rgb[glass].mean() - fd.rgb[~glass].mean()) for name, fd in frames.items()}
    print(f"mean sRGB of the glass minus the rest: {contrast}")  # measured: -1.4, -1.4, +57.6
    assert abs(contrast["haze 0"] - contrast["plain"]) < 0.5
    assert contrast["haze 0.2"] > contrast["plain"] + 30
    for name in ("haze 0", "haze 0.2"):
        assert np.array_equal(frames[name].ir_left, frames["plain"].ir_left)
        assert np.array_equal(frames[name].raw_depth, frames["plain"].raw_depth)
    hazes = [i.appearance["haze"] for i in recipe_instances("varied-pet-haze", 30, "transparent")]
    assert len(hazes) > 40 and min(hazes) >= 0.0 and max(hazes) <= 0.3 and np.std(hazes) > 0.06
    assert all("haze" not in i.appearance for i in recipe_instances("varied-pet-clear", 3))
