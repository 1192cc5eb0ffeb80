"""Hand-built one-object scenes for the data-engine tests: an object in the middle of a textured table, one
camera looking at it, fixed light and sensor settings."""

from __future__ import annotations

import numpy as np

from aispo.synth import materials, scene


def one_object_scene(instance: scene.Instance, size: tuple[int, int], distance_m: float, elevation_deg: float,
                     target_z_m: float, table_brightness: tuple[float, float], seed: int) -> scene.Scene:
    """`instance` on a table seen from `distance_m` at `elevation_deg`, 68 degree horizontal field of view."""
    rng = np.random.default_rng(seed)
    elevation = np.radians(elevation_deg)
    eye = np.array([distance_m * np.cos(elevation), 0.0, distance_m * np.sin(elevation)])
    h, w = size
    fx = w / 2 / np.tan(np.radians(68) / 2)
    K = np.array([[fx, 0, w / 2], [0, fx, h / 2], [0, 0, 1]])
    camera = scene.Camera(scene.look_at(eye, np.array([0, 0, target_z_m])), K, size)
    return scene.Scene(
        seed=seed, split="train", instances=[instance], cameras=[camera],
        table_texture=materials.procedural_texture(rng, materials.TEXTURE_SIZE["table"], table_brightness),
        table_tile_m=0.4, wall=None, environment=materials.environment(rng), environment_scale=1.0,
        light={"center": [0.3, 0.3, 1.5], "size": 0.5, "radiance": [10.0, 10.0, 10.0]},
        ir={"projector_power": 1.0, "ambient": 0.05, "read_noise": 1.0, "gain": 1.0})


def recipe_instances(recipe: str, scenes: int, material: str | None = None) -> list[scene.Instance]:
    """The instances (of `material`, or all) of the first `scenes` training scenes of `recipe`, sampled at 64x64."""
    drawn = (scene.sample_scene(seed, "train", (64, 64), recipe=recipe) for seed in range(scenes))
    return [inst for sc in drawn for inst in sc.instances if material is None or inst.material == material]
