"""Random tabletop scenes: objects placed on a textured table, a wall behind, lighting, camera views.

World frame: z up, table top at z = 0. Camera poses are camera-to-world 4x4 in OpenCV axes (x right,
y down, z forward). Everything is drawn from one `numpy.random.Generator`, so a seed fixes the scene.
What is drawn, and from which ranges, is a `Recipe`; `RECIPES` names the ones `aispo synth --scenes` offers.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import materials, objects

LIFT_M = 0.0005  # objects float 0.5 mm above the table so their base never z-fights with it
WALL_CLEARANCE_M = 0.15  # a camera stands at least this far in front of the wall (its IR rig is ~5 cm wide)
LIGHT_CLEARANCE_M = 0.1  # and the area light's edge at least this far from its line of sight to the objects

# Colour-camera models the intrinsics are sampled around: horizontal field of view (degrees) of the colour
# stream that depth is aligned to, from the makers' data sheets. A frame draws one model, then +-2 degrees.
CAMERA_MODELS_HFOV_DEG = {"d415": 65.0, "d435": 69.0, "l515": 70.0, "kinect_v1": 62.0, "kinect_v2": 84.0,
                          "azure_kinect": 88.0}


@dataclass(frozen=True)
class CameraLook:
    """The colour-camera pipeline a frame's RGB goes through (`frame.camera_look`); ranges sampled uniformly.

    Calibrated against real RealSense / Kinect colour frames (`benchmarks/engine_variety.py`).
    """

    exposure_log_sigma: float = 0.45  # exposure = target * exp(N(0, sigma)): the spread of real frames
    white_balance_sigma: float = 0.06  # per-channel gains exp(N(0, sigma))
    contrast: tuple[float, float] = (1.2, 2.2)  # about the image mean, in sRGB
    saturation: tuple[float, float] = (0.8, 1.3)
    motion_blur_p: float = 0.2
    sharpen: tuple[float, float] = (0.5, 2.0)  # unsharp-mask amount (in-camera sharpening)
    noise_sigma: tuple[float, float] = (0.004, 0.02)  # sensor noise, fraction of full scale
    jpeg_p: float = 0.7
    jpeg_quality: tuple[int, int] = (60, 95)


# The first look, measured against 4 real colour frames on 200 val frames (benchmarks/engine_variety.py):
# luminance and its spread match (0.45 +- 0.10 vs 0.44 +- 0.10), saturation 0.49 (real 0.38) and sharpness
# 742 (real 411) are too high, contrast 0.12 (real 0.19) too low. LOOK_V2, on 48 val frames: sharpness 355,
# colourfulness 0.21 (real 0.19), contrast 0.13, saturation 0.47 (the textures' colours, not the camera).
LOOK_V1 = CameraLook()
LOOK_V2 = CameraLook(contrast=(1.4, 2.6), saturation=(0.6, 1.05), sharpen=(0.2, 1.0), noise_sigma=(0.002, 0.01))


@dataclass(frozen=True)
class Recipe:
    """The distributions a scene is drawn from. Ranges are (low, high), sampled uniformly."""

    object_count: tuple[int, int]
    family_p: tuple[float, float, float]  # glassware, metal, diffuse (after the first, always glassware)
    camera_distance_m: tuple[float, float]  # camera to its look-at point on the table
    camera_pitch_deg: tuple[float, float]  # 90 = looking straight down
    camera_hfov_deg: tuple[float, float] | None  # None: sample around CAMERA_MODELS_HFOV_DEG
    spread_m: tuple[float, float]  # standard deviation of the object positions around the centre
    touching_p: float = 0.0  # chance that an object is placed against one already placed
    lying_p: float = 0.25  # chance that an object which can lie on its side does
    wall_p: float = 0.75
    wall_distance_m: tuple[float, float] = (0.35, 1.5)
    categories: dict[str, tuple[str, ...]] | None = None  # per family; None = all of objects.CATEGORIES
    max_grasp_width_m: float | None = None  # rejection-sample objects wider than this (gripper opening)
    first_families: tuple[str, ...] = ("glassware",)  # families every scene starts with
    min_clearance_m: float = 0.25  # nearest object point along the optical axis (sensor minimum range)
    log_distance: bool = False  # camera distance log-uniform (as many close views as far ones)
    look: CameraLook | None = None  # a sampled colour-camera pipeline; None: plain auto-exposure and sRGB
    dark_diffuse_p: float = 0.0  # chance that a diffuse object is near-black (IR-absorbing: holes, not glass)
    dark_brightness_max: tuple[float, float] | None = None  # a dark object's channel top (None: DARK_BRIGHTNESS's)
    dark_ir_albedo: tuple[float, float] | None = None  # near-IR albedo a dark object adds (None: none)
    glossy_diffuse_p: float = 0.0  # chance that a diffuse object has a glossy plastic finish
    vivid_diffuse_p: float = 0.0  # chance that a diffuse object that is not dark has one saturated colour
    plain_diffuse_p: float = 0.0  # chance that one neither dark nor vivid has one unsaturated colour
    thin_plastic_p: float = 0.0  # chance that a glassware object has clear plastic's thin walls (PET, PP)
    clear_glass_p: float = 0.0  # chance that a transparent object is untinted (materials.sample_appearance)
    glass_haze: tuple[float, float] | None = None  # weight of a transparent object's white scattering layer
    neck_finish: bool = False  # thin plastic bottles keep a thick neck finish, which scatters as glass does
    finish_shoulder: tuple[float, float] | None = None  # share of the shoulder the finish runs down (None: none)

    def as_json(self) -> dict[str, Any]:
        return json_ready(dataclasses.asdict(self))


def json_ready(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    return value


GRASP_MAX_WIDTH_M = 0.065
GRASP_TRIES = 1000  # object draws for one narrow enough (a miss is then ~1e-65 per object)
GRASP_CATEGORIES = {"glassware": ("cup", "tumbler", "wine_glass", "bottle", "jar"), "metal": ("can", "mug"),
                    "diffuse": ("box", "cylinder", "blob")}
RECIPES: dict[str, Recipe] = {
    # The first training distribution (kept so that its runs resume unchanged).
    "tabletop": Recipe(object_count=(3, 8), family_p=(0.5, 0.2, 0.3), camera_distance_m=(0.3, 1.2),
                       camera_pitch_deg=(30.0, 80.0), camera_hfov_deg=(64.0, 72.0), spread_m=(0.12, 0.3),
                       categories=objects.FIRST_CATEGORIES),
    # For `aispo grasp-bench`: fewer objects, at least one glass and one metal, each narrow enough for the
    # Panda's 8 cm opening (7 cm usable).
    "grasp": Recipe(object_count=(3, 6), family_p=(0.4, 0.4, 0.2), camera_distance_m=(0.3, 1.2),
                    camera_pitch_deg=(30.0, 80.0), camera_hfov_deg=(64.0, 72.0), spread_m=(0.12, 0.3),
                    categories=GRASP_CATEGORIES, max_grasp_width_m=GRASP_MAX_WIDTH_M,
                    first_families=("glassware", "metal")),
    # The harder grasp scenes of a bin-picking user: 5-10 objects packed closer, half of them touching a
    # neighbour, half of those that can lie (bottles, cans, cylinders) on their side; same widths as "grasp".
    "grasp-hard": Recipe(object_count=(5, 10), family_p=(0.4, 0.4, 0.2), camera_distance_m=(0.3, 1.2),
                         camera_pitch_deg=(30.0, 80.0), camera_hfov_deg=(64.0, 72.0), spread_m=(0.06, 0.15),
                         touching_p=0.5, lying_p=0.5, categories=GRASP_CATEGORIES,
                         max_grasp_width_m=GRASP_MAX_WIDTH_M, first_families=("glassware", "metal")),
    # What real cameras see: close and far, oblique to top-down, the field of view of several camera models,
    # 1-12 objects (flat, low and lying ones included), objects touching, colour like a real sensor's.
    "varied": Recipe(object_count=(1, 12), family_p=(0.5, 0.2, 0.3), camera_distance_m=(0.25, 1.5),
                     camera_pitch_deg=(25.0, 90.0), camera_hfov_deg=None, spread_m=(0.06, 0.3),
                     touching_p=0.3, lying_p=0.35, wall_p=0.6, wall_distance_m=(0.15, 1.5),
                     min_clearance_m=0.2, log_distance=True, look=LOOK_V2),
}
# What real transparent-object frames hold most (ClearGrasp, TransCG): upright bottles, jars, cups and tumblers. The
# `varied` scenes with those four drawn three times as often among the glassware (63 % of it instead of 36 %), and
# fewer objects lying down.
UPRIGHT_GLASSWARE = objects.CATEGORIES["glassware"] + ("bottle", "jar", "cup", "tumbler") * 2
RECIPES["varied-upright"] = dataclasses.replace(
    RECIPES["varied"], categories={**objects.CATEGORIES, "glassware": UPRIGHT_GLASSWARE}, lying_p=0.2)
# `varied` with the opaque objects real frames hold and the engine lacked: black and glossy plastics (cases, lids,
# wallets), whose IR dots vanish or glint so the raw depth has holes where nothing is transparent. Without them
# the segmenter took every dark object with holes for glass (real D435 frames, docs/results.md).
RECIPES["varied-plastics"] = dataclasses.replace(
    RECIPES["varied"], family_p=(0.45, 0.2, 0.35), dark_diffuse_p=0.3, glossy_diffuse_p=0.5)
# What the real frames' clear objects mostly are: PET bottles and plastic cups, boxes and clamshells, with walls of
# 0.2-0.5 mm against glass's 1.5-3. They bend the view behind them almost not at all (nearly invisible bodies,
# faint outlines) and the IR dots pass straight through to the table. `varied-plastics` with the upright
# glassware of `varied-upright`, half of the glassware thin-walled.
RECIPES["varied-pet"] = dataclasses.replace(
    RECIPES["varied-plastics"], categories=RECIPES["varied-upright"].categories, lying_p=0.2, thin_plastic_p=0.5)
# The real D435 frames' PET bottles return depth on their threaded necks (89 % of the top band, 98 % of it right)
# and almost none on their upper bodies (docs/data-engine.md): `varied-pet` whose plastic bottles keep a thick neck
# finish that scatters the dots as glass does. Meant with `aispo synth --thin-plastic-scatter 0` (bodies that do not).
RECIPES["varied-pet-finish"] = dataclasses.replace(RECIPES["varied-pet"], neck_finish=True)
# On those real bottles the top third returns its own surface (47 % of it with depth, median error +8 mm) where
# `varied-pet-finish`'s tall thin-walled objects return on 31 % of theirs, mostly the table behind (+68 mm; `python
# benchmarks/object_errors.py`, benchmarks/results/session32/). Here the finish's thickness runs half to all of the
# way down the shoulder. Measured, a negative: bands 2-4 return where the real bottles do not, and a model
# fine-tuned on it did worse on the real frames (docs/data-engine.md); kept so that the finding reproduces.
RECIPES["varied-pet-shoulder"] = dataclasses.replace(RECIPES["varied-pet-finish"], finish_shoulder=(0.5, 1.0))
# The segmenter's false positives on the real D435 frames are vivid opaque plastics (a pink bowl, a pink-and-black
# case, red cups on the Kinect frame): `varied-pet-finish` with more opaque objects, half of those not dark in one
# saturated colour (`materials.vivid_texture`).
RECIPES["varied-pet-vivid"] = dataclasses.replace(RECIPES["varied-pet-finish"], family_p=(0.4, 0.15, 0.45),
                                                  vivid_diffuse_p=0.5)
# What is left of those false positives is dark grey (two black cases, a wallet, a geode: sRGB 48-64, 51-77 % of
# their pixels with depth), called transparent with depth or without; the engine's dark objects are black (sRGB 6)
# and lose half their depth, and the segmenter calls the real ones opaque only when they are darkened to that
# (benchmarks/dark_objects.py). `varied-pet-vivid` with half of the diffuse objects dark, from black to mid grey,
# each with a near-IR albedo of its own (materials.DARK_BRIGHTNESS).
RECIPES["varied-pet-dark"] = dataclasses.replace(RECIPES["varied-pet-vivid"], dark_diffuse_p=0.5,
                                                 dark_brightness_max=(0.06, 0.4), dark_ir_albedo=(0.0, 0.3))
# `varied-pet-dark` with plain opaque objects (materials.PLAIN_SATURATION): of the diffuse ones 30 % dark, 21 %
# vivid, 24.5 % one unsaturated colour, the rest patterned.
RECIPES["varied-pet-plain"] = dataclasses.replace(RECIPES["varied-pet-dark"], dark_diffuse_p=0.3, vivid_diffuse_p=0.3,
                                                  plain_diffuse_p=0.5)
# The engine's transparent objects render darker than what lies around them (median CIELAB L* -6.5 to -9.3 in
# the training recipes' frames) where the real D435 frames' clear objects are brighter (+5.6 and +25.2;
# `benchmarks/glass_brightness.py`, session 38): the tint, which Mitsuba applies at every refraction, darkens them.
# `varied-pet-plain` with 70 % of the transparent objects clear (-1.8 there); the rest keep a tint (tinted glass is
# real too).
RECIPES["varied-pet-clear"] = dataclasses.replace(RECIPES["varied-pet-plain"], clear_glass_p=0.7)
# Clear glass there is still darker than its surroundings (median L* -1.8) and real clear plastic brighter: what
# whitens it (surface haze, dust, reflections of a bright room) the engine lacked. `varied-pet-clear` with a white
# scattering layer on each transparent object (`materials.slot_bsdf`), its weight drawn per object from 0 (clear)
# to 0.3 (milky), so that glass ranges from darker to brighter than what lies around it in colour; the IR render
# leaves the layer out (`Renderer._haze_off`).
RECIPES["varied-pet-haze"] = dataclasses.replace(RECIPES["varied-pet-clear"], glass_haze=(0.0, 0.3))
# Kept as names for the grasp recipe's bounds (tests and docs refer to them).
GRASP_OBJECT_COUNT = RECIPES["grasp"].object_count
OBJECT_COUNT = RECIPES["tabletop"].object_count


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
    model: str = ""  # the camera model its intrinsics were sampled around ("" = a fixed range)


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
    look: CameraLook | None = None  # the colour-camera pipeline of the recipe (frame.camera_look)


def recipe_of(name: str) -> Recipe:
    if name not in RECIPES:
        raise ValueError(f"unknown scene recipe {name!r}; expected one of {', '.join(RECIPES)}")
    return RECIPES[name]


def sample_scene(seed: int, split: str, size: tuple[int, int], views: int = 1, recipe: str = "tabletop") -> Scene:
    """A random scene of `recipe` (see RECIPES) with `views` camera views of it at image size (H, W)."""
    spec = recipe_of(recipe)
    rng = np.random.default_rng(seed)
    instances = _place_objects(rng, split, spec)
    centroid = np.mean([inst.pose[:3, 3] for inst in instances], axis=0)
    points = np.concatenate([inst.shape.vertices @ inst.pose[:3, :3].T + inst.pose[:3, 3] for inst in instances])
    cameras = [_sample_camera(rng, centroid, size, points, spec) for _ in range(views)]
    wall = None
    if rng.uniform() < spec.wall_p:
        # Behind the objects as seen from the first view, facing it.
        forward = cameras[0].pose[:3, 2].copy()
        forward[2] = 0
        forward /= np.linalg.norm(forward) + 1e-12
        wall = {"texture": materials.procedural_texture(rng, materials.TEXTURE_SIZE["wall"], (0.1, 0.8)),
                "center": centroid + forward * rng.uniform(*spec.wall_distance_m), "normal": -forward,
                "tile_m": float(rng.uniform(0.3, 1.5))}
        in_front = _views_in_front_of(wall, cameras, seed, centroid, size, points, spec)
        if in_front is None:  # a view with no place in front of this wall: the scene goes without it
            wall = None
        else:
            cameras = in_front
    light = _sample_light(rng, centroid)
    redraw = np.random.default_rng([seed, 37])  # its own stream: the scene's other draws stay as they were
    for _ in range(50):  # (1,200 scenes of three recipes needed at most 4 draws; after 50 the last stands)
        if not _light_in_the_way(light, cameras, centroid):
            break
        light = _sample_light(redraw, centroid)
    ir = {"projector_power": float(rng.uniform(0.6, 1.4)), "ambient": float(rng.uniform(0.02, 0.12)),
          "read_noise": float(rng.uniform(0.8, 2.0)), "gain": float(rng.uniform(0.8, 1.2)),
          "lamp_ir": float(rng.uniform(0.03, 0.25))}
    return Scene(
        seed=seed, split=split, instances=instances, cameras=cameras,
        table_texture=materials.procedural_texture(rng, materials.TEXTURE_SIZE["table"], (0.08, 0.8)),
        table_tile_m=float(rng.uniform(0.15, 1.0)), wall=wall,
        environment=materials.environment(rng), environment_scale=float(rng.uniform(0.3, 1.5)),
        light=light, ir=ir, look=spec.look,
    )


def _families(rng: np.random.Generator, spec: Recipe) -> list[str]:
    count = int(rng.integers(spec.object_count[0], spec.object_count[1] + 1))
    first = list(spec.first_families[:count])
    rest = rng.choice(["glassware", "metal", "diffuse"], size=count - len(first), p=list(spec.family_p))
    return first + list(rest)


def _make_shape(rng: np.random.Generator, family: str, split: str, spec: Recipe) -> objects.ObjectShape:
    categories = spec.categories[family] if spec.categories else None
    # Drawn only where the recipe has thin plastics, so that the other recipes draw what they always drew.
    thin = family == "glassware" and spec.thin_plastic_p > 0 and bool(rng.uniform() < spec.thin_plastic_p)
    options = {"categories": categories, "lying_p": spec.lying_p, "thin_plastic": thin,
               "neck_finish": spec.neck_finish, "finish_shoulder": spec.finish_shoulder}
    if spec.max_grasp_width_m is None:
        return objects.make_object(rng, family, split, **options)
    # Rejection sampling keeps each category's own size distribution below the limit. Only ~14 % of the grasp
    # recipes' glassware draws pass (cups and jars are mostly wider), so 50 tries failed about one scene in 200;
    # the scenes that passed before draw the same objects with more tries.
    for _ in range(GRASP_TRIES):
        shape = objects.make_object(rng, family, split, **options)
        if objects.grasp_width(shape) <= spec.max_grasp_width_m:
            return shape
    raise RuntimeError(f"no {family} object narrower than {spec.max_grasp_width_m} m in {GRASP_TRIES} draws")


def _place_objects(rng: np.random.Generator, split: str, spec: Recipe) -> list[Instance]:
    """Non-overlapping objects; the recipe's first families always, at most the renderer's slots per class.
    With `touching_p`, an object may be set against one already placed (footprint circles in contact)."""
    families = _families(rng, spec)
    used = dict.fromkeys(materials.MATERIAL_CLASSES, 0)
    placed: list[tuple[np.ndarray, float]] = []
    instances: list[Instance] = []
    spread = rng.uniform(*spec.spread_m)
    for family in families:
        material = materials.FAMILY_MATERIAL[str(family)]
        if used[material] >= materials.SLOT_COUNT[material]:
            continue
        shape = _make_shape(rng, str(family), split, spec)
        rotation = _rest_rotation(rng, shape.lying)
        world = shape.vertices.astype(np.float64) @ rotation.T
        footprint = float(np.max(np.linalg.norm(world[:, :2], axis=1)))
        xy = _free_position(rng, placed, footprint, spread, spec.touching_p)
        if xy is None:
            continue  # no room left for this one
        pose = np.eye(4)
        pose[:3, :3] = rotation
        pose[:3, 3] = [xy[0], xy[1], LIFT_M - world[:, 2].min()]
        placed.append((xy, footprint))
        used[material] += 1
        instances.append(Instance(len(instances) + 1, shape, material,
                                  materials.sample_appearance(
                                      rng, material, dark_p=spec.dark_diffuse_p, glossy_p=spec.glossy_diffuse_p,
                                      vivid_p=spec.vivid_diffuse_p, dark_brightness_max=spec.dark_brightness_max,
                                      dark_ir_albedo=spec.dark_ir_albedo, plain_p=spec.plain_diffuse_p,
                                      clear_p=spec.clear_glass_p, haze=spec.glass_haze),
                                  pose))
    return instances


def _free_position(rng: np.random.Generator, placed: list[tuple[np.ndarray, float]], footprint: float,
                   spread: float, touching_p: float) -> np.ndarray | None:
    """A table position whose footprint circle overlaps no placed one; None after 30 tries."""
    def free(xy: np.ndarray, gap: float) -> bool:
        return all(np.linalg.norm(xy - q) > footprint + r + gap for q, r in placed)

    if touching_p > 0 and placed and rng.uniform() < touching_p:
        q, r = placed[int(rng.integers(len(placed)))]
        angle = rng.uniform(0, 2 * np.pi)
        xy = q + (footprint + r + 0.001) * np.array([np.cos(angle), np.sin(angle)])
        if free(xy, 0.0):
            return xy
    for _ in range(30):
        xy = rng.normal(scale=spread, size=2)
        if free(xy, 0.005):
            return xy
    return None


def _rest_rotation(rng: np.random.Generator, lying: bool) -> np.ndarray:
    """A random yaw, after laying the object on its side (axis horizontal) when `lying`."""
    yaw = rng.uniform(0, 2 * np.pi)
    c, s = np.cos(yaw), np.sin(yaw)
    rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    if not lying:
        return rz
    rx = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], dtype=float)  # z axis -> y axis
    return rz @ rx


def _sample_light(rng: np.random.Generator, centroid: np.ndarray) -> dict[str, Any]:
    """The area light: a square 0.2-0.7 m wide, 1-2 m from the objects' centroid, above the table."""
    direction = rng.normal(size=3)
    direction[2] = abs(direction[2]) + 0.8
    direction /= np.linalg.norm(direction)
    return {"center": centroid + direction * rng.uniform(1.0, 2.0), "size": float(rng.uniform(0.2, 0.7)),
            "radiance": (rng.uniform(3, 25) * rng.uniform(0.85, 1.0, size=3)).tolist()}


def _light_in_the_way(light: dict[str, Any], cameras: list[Camera], centroid: np.ndarray) -> bool:
    """Whether the area light comes within LIGHT_CLEARANCE_M of a view's line of sight to the objects (a lamp
    between a camera and the table, or around the camera: a frame of the lamp's back, without depth)."""
    center = np.asarray(light["center"])
    reach = light["size"] / np.sqrt(2) + LIGHT_CLEARANCE_M
    for camera in cameras:
        eye = camera.pose[:3, 3]
        sight = centroid - eye
        along = np.clip(np.dot(center - eye, sight) / np.dot(sight, sight), 0.0, 1.0)
        if np.linalg.norm(eye + along * sight - center) < reach:
            return True
    return False


def _views_in_front_of(wall: dict[str, Any], cameras: list[Camera], seed: int, centroid: np.ndarray,
                       size: tuple[int, int], points: np.ndarray, spec: Recipe) -> list[Camera] | None:
    """`cameras` with each view that stands behind `wall`'s plane, or nearer it than WALL_CLEARANCE_M, drawn
    again (its own random stream, so that the scene's other draws stay as they were); None when one cannot be.

    The wall faces the first view only; another view drawn around the objects could stand behind it and see
    its back, or straddle it with its IR rig (the projector behind the wall: a frame without depth).
    """
    def clear(camera: Camera) -> bool:
        return float(np.dot(camera.pose[:3, 3] - wall["center"], wall["normal"])) >= WALL_CLEARANCE_M

    out = []
    for view, camera in enumerate(cameras):
        redraw = np.random.default_rng([seed, 31, view])
        for _ in range(50):
            if clear(camera):
                break
            camera = _sample_camera(redraw, centroid, size, points, spec)
        if not clear(camera):
            return None
        out.append(camera)
    return out


def _sample_camera(rng: np.random.Generator, centroid: np.ndarray, size: tuple[int, int],
                   points: np.ndarray, spec: Recipe) -> Camera:
    """A view of the objects from the recipe's distances and pitches, no object closer than its
    `min_clearance_m` (a tall bottle under a close camera would be inside the sensor's minimum range)."""
    h, w = size
    for _ in range(20):
        distance = rng.uniform(*spec.camera_distance_m)
        if spec.log_distance:
            lo, hi = spec.camera_distance_m
            distance = lo * (hi / lo) ** ((distance - lo) / (hi - lo))
        elevation = np.radians(rng.uniform(*spec.camera_pitch_deg))
        azimuth = rng.uniform(0, 2 * np.pi)
        target = centroid + np.append(rng.normal(scale=0.03, size=2), 0.0)
        target[2] = rng.uniform(0.0, 0.05)
        eye = target + distance * np.array([np.cos(elevation) * np.cos(azimuth),
                                            np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])
        pose = look_at(eye, target, roll=np.radians(rng.normal(scale=3.0)), azimuth=azimuth)
        if float(np.min((points - eye) @ pose[:3, 2])) >= spec.min_clearance_m:
            break
    model = ""
    if spec.camera_hfov_deg is None:
        model = str(rng.choice(sorted(CAMERA_MODELS_HFOV_DEG)))
        hfov = float(np.clip(CAMERA_MODELS_HFOV_DEG[model] + rng.uniform(-2.0, 2.0), 58.0, 90.0))
    else:
        hfov = rng.uniform(*spec.camera_hfov_deg)
    fx = w / 2 / np.tan(np.radians(hfov) / 2)
    K = np.array([[fx, 0, w / 2 + rng.normal(scale=0.01 * w)], [0, fx, h / 2 + rng.normal(scale=0.01 * h)],
                  [0, 0, 1]])
    return Camera(pose, K, (h, w), model)


def look_at(eye: np.ndarray, target: np.ndarray, roll: float = 0.0, azimuth: float = 0.0) -> np.ndarray:
    """Camera-to-world (4, 4) in OpenCV axes (z towards target, y down in the image, world z up).

    Looking straight down, "up in the image" is undefined; the image's up then points away from
    the direction `azimuth` the camera came from, as it does just short of vertical.
    """
    z = target - eye
    z = z / np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    if np.linalg.norm(x) < 1e-6:
        x = np.array([-np.sin(azimuth), np.cos(azimuth), 0.0])
    x = x / np.linalg.norm(x)
    y = np.cross(z, x)
    c, s = np.cos(roll), np.sin(roll)
    x, y = c * x + s * y, -s * x + c * y
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, y, z, eye
    return pose
