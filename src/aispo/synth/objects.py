"""Procedural object families, and the shape-parameter split that keeps `test` shapes out of `train`.

Each category has a generator `rng, code -> (vertices, faces, params)`. `code` in [0, 1) is the category's
main shape parameter (aspect ratio, profile curvature, ...); `shape_code` draws it from bands that depend on
the split, so no `test` object has a shape parameter that `train` or `val` can produce (like DREDS-CatNovel).
Sizes are in metres; heights span ~6 mm (a lid) to 30 cm (a tall bottle).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import meshes

# Ten bands of the shape code; test owns three of them (spread over the range), train/val the other seven.
TEST_BANDS = (1, 4, 8)
TRAIN_BANDS = tuple(b for b in range(10) if b not in TEST_BANDS)
SPLITS = ("train", "val", "test")

# DREDS class labels (0 other, 1 bottle, 2 bowl, 3 camera, 4 can, 5 car, 6 mug, 7 aeroplane).
DREDS_CLASS = {"bottle": 1, "bowl": 2, "dish": 2, "plate": 2, "pot": 2, "lid": 0, "tray": 0, "clear_box": 0,
               "can": 4, "mug": 6, "cup": 6, "tumbler": 6, "wine_glass": 6, "jar": 0, "box": 0, "cylinder": 0,
               "blob": 0}


@dataclass
class ObjectShape:
    """One generated object in its own frame (standing on z = 0 unless `lying`)."""

    category: str
    family: str  # glassware | metal | diffuse
    vertices: np.ndarray  # (V, 3) float32 metres
    faces: np.ndarray  # (F, 3) int32
    params: dict[str, Any]
    lying: bool = False  # placed on its side (bottles, cans, cylinders)


def shape_code(rng: np.random.Generator, split: str) -> tuple[float, int]:
    """A shape code in [0, 1) from the split's bands; returns (code, band)."""
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; expected one of {', '.join(SPLITS)}")
    band = int(rng.choice(TEST_BANDS if split == "test" else TRAIN_BANDS))
    return (band + float(rng.uniform(0.02, 0.98))) / 10.0, band


def split_of_code(code: float) -> str:
    """Which split family ('test' or 'train/val') a shape code belongs to."""
    return "test" if int(code * 10) in TEST_BANDS else "train/val"


# Wall thickness (m): glass, and thin clear plastic (PET bottles, PP cups, clamshell boxes: 0.2-0.5 mm in real
# life; 0.4 mm at least here, as Mitsuba offsets each new ray ~0.1-0.2 mm from the surface it leaves).
GLASS_WALL_M = (0.0015, 0.003)
THIN_PLASTIC_WALL_M = (0.0004, 0.0008)
# A blow-moulded PET bottle keeps its preform's threaded neck finish (~1.5-3 mm), much thicker than its body
NECK_FINISH_WALL_M = (0.0015, 0.003)


def _lerp(lo: float, hi: float, t: float) -> float:
    return lo + (hi - lo) * t


def _vessel(rng: np.random.Generator, code: float, height: tuple[float, float], radius: tuple[float, float],
            base: tuple[float, float], wall_m: tuple[float, float] = GLASS_WALL_M) -> tuple[np.ndarray, dict]:
    """An open thin-walled vessel; `code` sets the taper/bulge of the wall (0 narrow base .. 1 bulging)."""
    h = rng.uniform(*height)
    r_top = rng.uniform(*radius)
    taper = _lerp(0.6, 1.15, code)  # bottom radius / top radius
    bulge = _lerp(-0.05, 0.12, code) * r_top
    wall = rng.uniform(*wall_m)
    b = rng.uniform(*base)
    z = np.linspace(0, h, 12)
    t = z / h
    r = r_top * (taper + (1 - taper) * t) + bulge * np.sin(np.pi * t)
    profile = meshes.thin_wall(np.stack([r, z], 1), wall, b)
    return profile, {"height": h, "radius_top": r_top, "taper": taper, "bulge": bulge, "wall": wall, "base": b}


def cup(rng, code, wall_m=GLASS_WALL_M):
    return _vessel(rng, code, (0.07, 0.14), (0.03, 0.05), (0.003, 0.008), wall_m)


def tumbler(rng, code, wall_m=GLASS_WALL_M):
    return _vessel(rng, code, (0.045, 0.10), (0.03, 0.045), (0.008, 0.016), wall_m)


def mug(rng, code):
    return _vessel(rng, code, (0.07, 0.11), (0.035, 0.05), (0.004, 0.008))


def pot(rng, code):
    return _vessel(rng, code, (0.05, 0.12), (0.06, 0.10), (0.003, 0.006))


def _bowl_profile(rng, code, radius, height, wall_m=GLASS_WALL_M):
    """A curved open bowl; `code` sets the curvature exponent (0 conical .. 1 round)."""
    r_top = rng.uniform(*radius)
    h = rng.uniform(*height)
    exponent = _lerp(1.0, 3.5, code)
    r_foot = r_top * rng.uniform(0.3, 0.5)
    z = np.linspace(0, h, 12)
    r = r_foot + (r_top - r_foot) * (z / h) ** (1 / exponent)
    wall = rng.uniform(*wall_m)
    profile = meshes.thin_wall(np.stack([r, z], 1), wall, min(0.004, h / 4))
    return profile, {"height": h, "radius_top": r_top, "radius_foot": r_foot, "exponent": exponent, "wall": wall}


def bowl(rng, code, wall_m=GLASS_WALL_M):
    return _bowl_profile(rng, code, (0.05, 0.10), (0.03, 0.07), wall_m)


def dish(rng, code, wall_m=GLASS_WALL_M):
    return _bowl_profile(rng, code, (0.06, 0.12), (0.015, 0.03), wall_m)


def plate(rng, code, wall_m=GLASS_WALL_M):
    """A flat plate or saucer, 0.8-2 cm high: what a tall-object training set never shows."""
    return _bowl_profile(rng, code, (0.07, 0.13), (0.008, 0.02), wall_m)


def lid(rng, code, wall_m=GLASS_WALL_M):
    """A flat disc with a rim standing down (a jar or food-box lid lying on the table)."""
    r = rng.uniform(0.03, 0.07)
    h = rng.uniform(0.006, 0.018)
    wall = rng.uniform(*wall_m)
    outer = np.array([[r, 0.0], [r, h]])
    # Revolved upside down: an open vessel of height h, flipped so that its opening faces the table.
    profile = meshes.thin_wall(outer, wall, wall)
    profile = np.stack([profile[:, 0], h - profile[:, 1]], 1)[::-1]
    return profile, {"height": h, "radius": r, "wall": wall}


def wine_glass(rng, code, wall_m=(0.0012, 0.002)):
    """Foot, solid stem and a thin bowl; `code` sets the bowl shape (0 flute .. 1 wide balloon)."""
    r_foot = rng.uniform(0.03, 0.045)
    h_stem = rng.uniform(0.04, 0.09)
    r_stem = rng.uniform(0.0035, 0.006)
    r_bowl = _lerp(0.025, 0.05, code)
    h_bowl = rng.uniform(0.06, 0.11)
    wall = rng.uniform(*wall_m)
    foot = np.array([[0, 0], [r_foot, 0], [r_foot, 0], [r_foot, 0.003], [r_stem * 1.5, 0.008],
                     [r_stem, 0.015]])
    z = np.linspace(0, h_bowl, 12)
    t = z / h_bowl
    r = r_stem + (r_bowl - r_stem) * np.sin(np.pi / 2 * np.minimum(1, t * _lerp(1.0, 1.6, code))) ** 0.7
    profile = meshes.thin_wall(np.stack([r, z + h_stem], 1), wall, h_stem + 0.004, foot=foot)
    return profile, {"height": h_stem + h_bowl, "radius_bowl": r_bowl, "radius_foot": r_foot,
                     "stem_height": h_stem, "stem_radius": r_stem, "wall": wall}


def bottle(rng, code, wall_m=(0.0015, 0.0025), neck_wall_m=None, finish_shoulder=None):
    """Body, shoulder, neck; `code` sets the body's slenderness. `neck_wall_m`: the neck's own wall range (a
    plastic bottle's thick neck finish); None: the neck has the body's wall. `finish_shoulder` (lo, hi), with a
    neck finish: the share of the shoulder, from the neck down, that is as thick as the finish (one more draw);
    None: the finish ends at the neck."""
    h = rng.uniform(0.12, 0.30)
    r = h * _lerp(0.10, 0.26, code)
    r = min(r, 0.055)
    r_neck = rng.uniform(0.010, 0.016)
    h_neck = rng.uniform(0.02, 0.07)
    h_shoulder = min(rng.uniform(0.02, 0.05), 0.3 * h)
    h_body = h - h_neck - h_shoulder
    z_body = np.linspace(0, h_body, 5)
    s = np.linspace(0, 1, 7)[1:]
    z_sh = h_body + h_shoulder * s
    r_sh = r_neck + (r - r_neck) * np.cos(np.pi / 2 * s)
    z_neck = h_body + h_shoulder + h_neck * np.linspace(0, 1, 4)[1:]
    outer = np.concatenate([np.stack([np.full(5, r), z_body], 1), np.stack([r_sh, z_sh], 1),
                            np.stack([np.full(3, r_neck), z_neck], 1)])
    wall = rng.uniform(*wall_m)
    base = rng.uniform(0.003, 0.008)
    params = {"height": h, "radius": r, "neck_radius": r_neck, "neck_height": h_neck, "shoulder_height": h_shoulder,
              "wall": wall}
    walls = wall
    if neck_wall_m is not None:
        params["neck_wall"] = neck_wall = rng.uniform(*neck_wall_m)
        # With `finish_shoulder` the thick finish runs down into the shoulder, which a blow mould stretches least
        # next to the neck (recipe varied-pet-shoulder: measured less like the real bottles, docs/data-engine.md).
        thick_shoulder = rng.uniform(*finish_shoulder) if finish_shoulder is not None else 0.0
        params["neck_base"] = h_body + h_shoulder * (1 - thick_shoulder)  # where the finish starts (render.neck_plane)
        walls = np.where(outer[:, 1] >= params["neck_base"] - 1e-9, neck_wall, wall)
    return meshes.thin_wall(outer, walls, base), params


def jar(rng, code, wall_m=GLASS_WALL_M):
    """A short wide container with rounded shoulders (like the ClearGrasp plastic containers)."""
    h = rng.uniform(0.04, 0.10)
    r = rng.uniform(0.03, 0.06)
    rounding = _lerp(0.05, 0.45, code) * min(h, r)
    s = np.linspace(0, 1, 5)
    bottom = np.stack([r - rounding * (1 - np.sin(np.pi / 2 * s)), rounding * (1 - np.cos(np.pi / 2 * s))], 1)
    top = np.stack([r - rounding * (1 - np.cos(np.pi / 2 * s)), h - rounding + rounding * np.sin(np.pi / 2 * s)], 1)
    top[:, 0] = np.maximum(top[:, 0], r * 0.7)
    outer = np.concatenate([bottom, top])
    wall = rng.uniform(*wall_m)
    profile = meshes.thin_wall(outer, wall, rng.uniform(0.002, 0.005))
    return profile, {"height": h, "radius": r, "rounding": rounding, "wall": wall}


def can(rng, code):
    """A closed metal can; `code` sets height / diameter."""
    r = rng.uniform(0.026, 0.05)
    h = 2 * r * _lerp(0.5, 2.4, code)
    rim = 0.003
    outer = np.array([[r - rim, 0], [r, rim], [r, h - rim], [r - rim, h]])
    return meshes.solid(outer), {"height": h, "radius": r}


def cylinder(rng, code):
    r = rng.uniform(0.015, 0.06)
    h = 2 * r * _lerp(0.3, 4.0, code)
    h = min(h, 0.28)
    return meshes.solid(np.array([[r, 0], [r, h]])), {"height": h, "radius": r}


def _box_object(rng: np.random.Generator, category: str, code: float, wall_m: tuple[float, float] = GLASS_WALL_M):
    """Rectangular containers: an open tray (low) or a closed clear box; `code` sets how tall they are."""
    wall = rng.uniform(*wall_m)
    if category == "tray":
        size = (rng.uniform(0.08, 0.2), rng.uniform(0.06, 0.15), _lerp(0.012, 0.04, code))
        vertices, faces = meshes.hollow_box(size, wall, open_top=True)
    else:
        size = (rng.uniform(0.05, 0.14), rng.uniform(0.04, 0.12), _lerp(0.03, 0.12, code))
        vertices, faces = meshes.hollow_box(size, wall, open_top=False)
    return vertices, faces, {"size": [float(x) for x in size], "wall": wall}


REVOLVED: dict[str, tuple[str, Callable]] = {
    "cup": ("glassware", cup), "tumbler": ("glassware", tumbler), "wine_glass": ("glassware", wine_glass),
    "bottle": ("glassware", bottle), "bowl": ("glassware", bowl), "dish": ("glassware", dish),
    "jar": ("glassware", jar), "plate": ("glassware", plate), "lid": ("glassware", lid), "can": ("metal", can),
    "mug": ("metal", mug), "pot": ("metal", pot),
    "cylinder": ("diffuse", cylinder),
}
# The first categories (the "tabletop" recipe draws from these only, so its runs stay reproducible).
FIRST_CATEGORIES = {
    "glassware": ("cup", "tumbler", "wine_glass", "bottle", "bowl", "dish", "jar"),
    "metal": ("can", "mug", "pot", "bowl"),
    "diffuse": ("box", "cylinder", "blob"),
}
# Flat, low and rectangular ones added for the variety real scenes have.
CATEGORIES = {
    "glassware": FIRST_CATEGORIES["glassware"] + ("plate", "lid", "tray", "clear_box"),
    "metal": FIRST_CATEGORIES["metal"] + ("plate", "tray"),
    "diffuse": FIRST_CATEGORIES["diffuse"] + ("plate",),
}
BOXES = ("tray", "clear_box")
# Categories that may lie on their side.
CAN_LIE = {"bottle", "cup", "tumbler", "can", "cylinder", "jar"}


def make_object(rng: np.random.Generator, family: str, split: str, segments: int = 48,
                categories: tuple[str, ...] | None = None, lying_p: float = 0.25,
                thin_plastic: bool = False, neck_finish: bool = False,
                finish_shoulder: tuple[float, float] | None = None) -> ObjectShape:
    """A random object of `family` whose shape code lies in `split`'s bands; `categories` narrows the
    family's categories (default: all of them). `thin_plastic`: a glassware object gets the walls of clear
    plastic (THIN_PLASTIC_WALL_M) instead of glass; the same random draws either way. `neck_finish`: a thin plastic
    bottle gets a thick neck (NECK_FINISH_WALL_M, one more draw), `params["neck_wall"]`, which runs down the
    shoulder by a share drawn from `finish_shoulder` (one more draw; None: it does not)."""
    if family not in CATEGORIES:
        raise ValueError(f"unknown family {family!r}; expected one of {', '.join(CATEGORIES)}")
    choices = categories or CATEGORIES[family]
    if not set(choices) <= set(CATEGORIES[family]):
        raise ValueError(f"categories {sorted(set(choices) - set(CATEGORIES[family]))} are not in family {family}")
    if thin_plastic and family != "glassware":
        raise ValueError(f"thin plastic walls are for glassware, not {family}")
    category = str(rng.choice(choices))
    code, band = shape_code(rng, split)
    walls = {"wall_m": THIN_PLASTIC_WALL_M} if thin_plastic else {}  # else each generator's own glass walls
    if thin_plastic and neck_finish and category == "bottle":
        walls["neck_wall_m"] = NECK_FINISH_WALL_M
        if finish_shoulder is not None:
            walls["finish_shoulder"] = finish_shoulder
    if category == "box":
        size = (rng.uniform(0.03, 0.16), rng.uniform(0.03, 0.16), 0.03 + 0.22 * code)
        vertices, faces = meshes.box(size)
        params: dict[str, Any] = {"size": [float(s) for s in size]}
    elif category == "blob":
        radius = rng.uniform(0.025, 0.06)
        squash, rough = _lerp(0.4, 1.3, code), rng.uniform(0.2, 1.0)
        vertices, faces = meshes.blob(rng, radius, squash, rough)
        params = {"radius": radius, "squash": squash, "roughness": rough}
    elif category in BOXES:
        vertices, faces, params = _box_object(rng, category, code, **walls)
    else:
        profile, params = REVOLVED[category][1](rng, code, **walls)
        vertices, faces = meshes.revolve(profile, segments)
    lying = category in CAN_LIE and rng.uniform() < lying_p
    params = {k: (round(float(v), 6) if np.isscalar(v) else v) for k, v in params.items()}
    params.update(shape_code=round(code, 6), band=band, lying=lying)
    if thin_plastic:
        params["thin_plastic"] = True
    return ObjectShape(category, family, vertices, faces, params, lying)


def grasp_width(shape: ObjectShape) -> float:
    """How wide the object is across its narrowest horizontal direction as it rests (metres): what a top-down
    parallel-jaw grasp has to span at most."""
    extent = shape.vertices.max(axis=0) - shape.vertices.min(axis=0)
    # Lying objects rest with their axis (object z) along world y: across them is object x.
    return float(extent[0] if shape.lying else min(extent[0], extent[1]))
