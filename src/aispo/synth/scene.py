"""Random tabletop scenes: objects placed on a textured table, a wall behind, lighting, camera views.

World frame: z up, table top at z = 0. Camera poses are camera-to-world 4x4 in OpenCV axes (x right,
y down, z forward). Everything is drawn from one `numpy.random.Generator`, so a seed fixes the scene.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import materials, objects

LIFT_M = 0.0005  # objects float 0.5 mm above the table so their base never z-fights with it
CAMERA_DISTANCE_M = (0.3, 1.2)  # to the look-at point (training study: 0.3-1.2 m)
CAMERA_ELEVATION_DEG = (30.0, 80.0)  # looking down
CAMERA_HFOV_DEG = (64.0, 72.0)  # RealSense D415/D435 colour: about 65-70 degrees
OBJECT_COUNT = (3, 8)
# Scene recipes. "tabletop" is the training distribution; "grasp" is for `aispo grasp-bench`: fewer objects,
# at least one glass and one metal, each narrow enough for the Panda's 8 cm opening (7 cm usable).
RECIPES = ("tabletop", "grasp")
GRASP_OBJECT_COUNT = (3, 6)
GRASP_MAX_WIDTH_M = 0.065
GRASP_CATEGORIES = {"glassware": ("cup", "tumbler", "wine_glass", "bottle", "jar"), "metal": ("can", "mug"),
                    "diffuse": ("box", "cylinder", "blob")}
MIN_CLEARANCE_M = 0.25  # nearest object point along the optical axis (RealSense minimum range ~0.2-0.3 m)


@dataclass
class Instance:
    """One object of a scene: its shape (object frame), material and pose (object-to-world)."""

    id: int
    shape: objects.ObjectShape
    material: str  # transparent | specular | diffuse
    appearance: dict[str, Any]
    pose: np.ndarray  # (4, 4) float64


@dataclass
class Camera:
    """A pinhole camera: pose (4, 4) camera-to-world (OpenCV axes), K (3, 3), size (H, W)."""

    pose: np.ndarray
    K: np.ndarray
    size: tuple[int, int]


@dataclass
class Scene:
    seed: int
    split: str
    instances: list[Instance]
    cameras: list[Camera]
    table_texture: np.ndarray  # (T, T, 3) float32 reflectance
    table_tile_m: float  # metres per texture repeat
    wall: dict[str, Any] | None  # {"texture", "center" (3,), "normal" (3,)} or None (no wall)
    environment: np.ndarray  # (h, 2h, 3) float32 HDR
    environment_scale: float
    light: dict[str, Any]  # {"center" (3,), "size" m, "radiance" (3,)}
    ir: dict[str, float] = field(default_factory=dict)  # projector power, ambient IR, noise, exposure


def sample_scene(seed: int, split: str, size: tuple[int, int], views: int = 1, recipe: str = "tabletop") -> Scene:
    """A random scene of `recipe` (see RECIPES) with `views` camera views of it at image size (H, W)."""
    if recipe not in RECIPES:
        raise ValueError(f"unknown scene recipe {recipe!r}; expected one of {', '.join(RECIPES)}")
    rng = np.random.default_rng(seed)
    instances = _place_objects(rng, split, recipe)
    centroid = np.mean([inst.pose[:3, 3] for inst in instances], axis=0)
    points = np.concatenate([inst.shape.vertices @ inst.pose[:3, :3].T + inst.pose[:3, 3] for inst in instances])
    cameras = [_sample_camera(rng, centroid, size, points) for _ in range(views)]
    wall = None
    if rng.uniform() < 0.75:
        # Behind the objects as seen from the first view, facing it.
        forward = cameras[0].pose[:3, 2].copy()
        forward[2] = 0
        forward /= np.linalg.norm(forward) + 1e-12
        wall = {"texture": materials.procedural_texture(rng, materials.TEXTURE_SIZE["wall"], (0.1, 0.8)),
                "center": centroid + forward * rng.uniform(0.35, 1.5), "normal": -forward,
                "tile_m": float(rng.uniform(0.3, 1.5))}
    light_dir = rng.normal(size=3)
    light_dir[2] = abs(light_dir[2]) + 0.8
    light_dir /= np.linalg.norm(light_dir)
    light = {"center": centroid + light_dir * rng.uniform(1.0, 2.0), "size": float(rng.uniform(0.2, 0.7)),
             "radiance": (rng.uniform(3, 25) * rng.uniform(0.85, 1.0, size=3)).tolist()}
    ir = {"projector_power": float(rng.uniform(0.6, 1.4)), "ambient": float(rng.uniform(0.02, 0.12)),
          "read_noise": float(rng.uniform(0.8, 2.0)), "gain": float(rng.uniform(0.8, 1.2)),
          "lamp_ir": float(rng.uniform(0.03, 0.25))}
    return Scene(
        seed=seed, split=split, instances=instances, cameras=cameras,
        table_texture=materials.procedural_texture(rng, materials.TEXTURE_SIZE["table"], (0.08, 0.8)),
        table_tile_m=float(rng.uniform(0.15, 1.0)), wall=wall,
        environment=materials.environment(rng), environment_scale=float(rng.uniform(0.3, 1.5)),
        light=light, ir=ir,
    )


def _families(rng: np.random.Generator, recipe: str) -> list[str]:
    if recipe == "grasp":
        count = int(rng.integers(GRASP_OBJECT_COUNT[0], GRASP_OBJECT_COUNT[1] + 1))
        return ["glassware", "metal"] + list(rng.choice(["glassware", "metal", "diffuse"], size=count - 2,
                                                        p=[0.4, 0.4, 0.2]))
    count = int(rng.integers(OBJECT_COUNT[0], OBJECT_COUNT[1] + 1))
    return ["glassware"] + list(rng.choice(["glassware", "metal", "diffuse"], size=count - 1, p=[0.5, 0.2, 0.3]))


def _make_shape(rng: np.random.Generator, family: str, split: str, recipe: str) -> objects.ObjectShape:
    if recipe != "grasp":
        return objects.make_object(rng, family, split)
    for _ in range(50):  # rejection sampling keeps each category's own size distribution below the limit
        shape = objects.make_object(rng, family, split, categories=GRASP_CATEGORIES[family])
        if objects.grasp_width(shape) <= GRASP_MAX_WIDTH_M:
            return shape
    raise RuntimeError(f"no {family} object narrower than {GRASP_MAX_WIDTH_M} m in 50 draws")


def _place_objects(rng: np.random.Generator, split: str, recipe: str = "tabletop") -> list[Instance]:
    """Non-overlapping objects (3-8 for "tabletop", 3-6 for "grasp"); at least one glass object (and one metal
    for "grasp"), at most the renderer's slots per class."""
    families = _families(rng, recipe)
    used = {m: 0 for m in materials.MATERIAL_CLASSES}
    placed: list[tuple[np.ndarray, float]] = []
    instances: list[Instance] = []
    spread = rng.uniform(0.12, 0.3)
    for family in families:
        material = materials.FAMILY_MATERIAL[str(family)]
        if used[material] >= materials.SLOT_COUNT[material]:
            continue
        shape = _make_shape(rng, str(family), split, recipe)
        rotation = _rest_rotation(rng, shape.lying)
        world = shape.vertices.astype(np.float64) @ rotation.T
        footprint = float(np.max(np.linalg.norm(world[:, :2], axis=1)))
        for _ in range(30):
            xy = rng.normal(scale=spread, size=2)
            if all(np.linalg.norm(xy - q) > footprint + r + 0.005 for q, r in placed):
                break
        else:
            continue  # no room left for this one
        pose = np.eye(4)
        pose[:3, :3] = rotation
        pose[:3, 3] = [xy[0], xy[1], LIFT_M - world[:, 2].min()]
        placed.append((xy, footprint))
        used[material] += 1
        instances.append(Instance(len(instances) + 1, shape, material,
                                  materials.sample_appearance(rng, material), pose))
    return instances


def _rest_rotation(rng: np.random.Generator, lying: bool) -> np.ndarray:
    """A random yaw, after laying the object on its side (axis horizontal) when `lying`."""
    yaw = rng.uniform(0, 2 * np.pi)
    c, s = np.cos(yaw), np.sin(yaw)
    rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    if not lying:
        return rz
    rx = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], dtype=float)  # z axis -> y axis
    return rz @ rx


def _sample_camera(rng: np.random.Generator, centroid: np.ndarray, size: tuple[int, int],
                   points: np.ndarray) -> Camera:
    """A view of the objects from 0.3-1.2 m, looking down 30-80 degrees, no object closer than
    MIN_CLEARANCE_M (a tall bottle under a close camera would be inside the sensor's minimum range)."""
    h, w = size
    for _ in range(20):
        distance = rng.uniform(*CAMERA_DISTANCE_M)
        elevation = np.radians(rng.uniform(*CAMERA_ELEVATION_DEG))
        azimuth = rng.uniform(0, 2 * np.pi)
        target = centroid + np.append(rng.normal(scale=0.03, size=2), 0.0)
        target[2] = rng.uniform(0.0, 0.05)
        eye = target + distance * np.array([np.cos(elevation) * np.cos(azimuth),
                                            np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])
        pose = look_at(eye, target, roll=np.radians(rng.normal(scale=3.0)))
        if float(np.min((points - eye) @ pose[:3, 2])) >= MIN_CLEARANCE_M:
            break
    fx = w / 2 / np.tan(np.radians(rng.uniform(*CAMERA_HFOV_DEG)) / 2)
    K = np.array([[fx, 0, w / 2 + rng.normal(scale=0.01 * w)], [0, fx, h / 2 + rng.normal(scale=0.01 * h)],
                  [0, 0, 1]])
    return Camera(pose, K, (h, w))


def look_at(eye: np.ndarray, target: np.ndarray, roll: float = 0.0) -> np.ndarray:
    """Camera-to-world (4, 4) in OpenCV axes (z towards target, y down in the image, world z up)."""
    z = target - eye
    z = z / np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x = x / np.linalg.norm(x)
    y = np.cross(z, x)
    c, s = np.cos(roll), np.sin(roll)
    x, y = c * x + s * y, -s * x + c * y
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, y, z, eye
    return pose
