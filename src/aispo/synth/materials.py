"""Materials: what each object slot is made of, and the procedural textures of objects, table and wall.

The renderer keeps one persistent Mitsuba scene with a fixed number of object slots per material class, so
kernels compile once. Values that Mitsuba bakes into kernels (a dielectric's IOR, a conductor's metal) are
fixed per slot; everything else (tint, roughness, textures) is drawn per scene. A diffuse object may have a
glossy finish (plastic, lacquer: `roughplastic`), drawn from slots of its own so that the matte slots, and every
recipe without glossy objects, render as before.
"""

from __future__ import annotations

import colorsys
from typing import Any

import numpy as np

MATERIAL_CLASSES = ("transparent", "specular", "diffuse")
FAMILY_MATERIAL = {"glassware": "transparent", "metal": "specular", "diffuse": "diffuse"}
DREDS_MATERIAL_CODE = {"diffuse": 1, "transparent": 2, "specular": 3}

# Slots per material class, and the baked value of each slot (cycled).
SLOT_COUNT = {"transparent": 6, "specular": 3, "diffuse": 5}
GLASS_IOR = (1.45, 1.5, 1.55)
# Albedo of the scattering layer of hazy glass (`slot_bsdf`): what real clear plastics scatter (surface haze,
# dust, scratches, mould marks) is close to white.
HAZE_ALBEDO = 0.9
METALS = ("Al", "Cr", "Ag")
TEXTURE_SIZE = {"object": 64, "table": 256, "wall": 128}
# Glossy diffuse objects: as many slots as matte ones (any diffuse object may be glossy), after all the others.
GLOSSY_SLOT = "plastic"
PLASTIC_IOR = 1.49  # acrylic; polystyrene and polycarbonate are 1.55-1.59
DIFFUSE_BRIGHTNESS = (0.1, 0.85)  # per channel, of a diffuse object's two texture colours
DARK_BRIGHTNESS = (0.01, 0.06)  # black plastic, rubber, dark cases: what an IR projector's dots vanish on
# A recipe can draw that range's top per object and give dark objects a near-IR albedo of their own
# (`Recipe.dark_brightness_max`, `Recipe.dark_ir_albedo`): on the real D435 frames the black cases, a wallet and
# a geode are dark grey (sRGB 48-64 against the engine's black's 6) and keep depth on 51-77 % of their pixels;
# many black dyes reflect near-IR, carbon black does not.
# Vivid plastics (bowls, cups, cases, toys): one saturated sRGB colour, hue anywhere, saturation and value drawn
# here. DIFFUSE_BRIGHTNESS draws each linear channel from 0.1 up (sRGB 89 up), so no texture of the engine was
# ever as saturated as a pink bowl or a red cup (a channel near linear 0.01-0.05): the segmenter, never shown
# one, marked them as glass on the real frames.
VIVID_SATURATION = (0.65, 1.0)
VIVID_VALUE = (0.55, 1.0)
# Plain plastics and painted surfaces (white cups, grey cases, beige boxes): one unsaturated colour, as untextured
# as glass. The segmenter calls a real object glass as long as its raw depth rises from the table, whatever flat
# grey it is painted (benchmarks/dark_objects.py), and most engine opaque objects are patterned: a plain surface
# that stands up was rare among the opaque ones.
PLAIN_SATURATION = (0.0, 0.2)
PLAIN_VALUE = (0.15, 0.95)


def slot_names() -> list[tuple[str, str]]:
    """[(slot name, material class)] in a fixed order, e.g. ('transparent_0', 'transparent'); the glossy slots
    ('plastic_0', 'diffuse') last."""
    matte = [(f"{m}_{i}", m) for m in MATERIAL_CLASSES for i in range(SLOT_COUNT[m])]
    return matte + [(f"{GLOSSY_SLOT}_{i}", "diffuse") for i in range(SLOT_COUNT["diffuse"])]


def slot_kind(material: str, appearance: dict[str, Any]) -> str:
    """Which slots an object of `material` with `appearance` is drawn from: its class, or the glossy slots."""
    return GLOSSY_SLOT if material == "diffuse" and appearance.get("finish") == "glossy" else material


def slot_bsdf(name: str, material: str, hazy_glass: bool = False) -> dict[str, Any]:
    """The Mitsuba BSDF dict of one slot (its baked values depend only on the slot's index). With `hazy_glass`
    a transparent slot is its dielectric blended with a white Lambertian layer of weight `haze` (0 until a
    scene sets it, `Renderer._set_appearance`)."""
    kind, number = name.rsplit("_", 1)
    index = int(number)
    if kind == GLOSSY_SLOT:
        return {"type": "roughplastic", "alpha": 0.1, "int_ior": PLASTIC_IOR,
                "diffuse_reflectance": {"type": "bitmap", "raw": False,
                                        "data": np.full((TEXTURE_SIZE["object"],) * 2 + (3,), 0.5, np.float32)}}
    if material == "transparent":
        glass = {"type": "dielectric", "int_ior": GLASS_IOR[index % len(GLASS_IOR)], "ext_ior": 1.000277,
                 "specular_transmittance": {"type": "rgb", "value": [1.0, 1.0, 1.0]}}
        if not hazy_glass:
            return glass
        return {"type": "blendbsdf", "weight": 0.0, "glass": glass,
                # Two-sided: a mesh's normals may face into the glass, and its inner walls scatter too.
                "haze": {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": {
                    "type": "rgb", "value": [HAZE_ALBEDO] * 3}}}}
    if material == "specular":
        return {"type": "roughconductor", "material": METALS[index % len(METALS)], "alpha": 0.05,
                "specular_reflectance": {"type": "rgb", "value": [1.0, 1.0, 1.0]}}
    if material == "diffuse":
        return {"type": "diffuse", "reflectance": {"type": "bitmap", "raw": False,
                                                   "data": np.full((TEXTURE_SIZE["object"],) * 2 + (3,), 0.5,
                                                                   np.float32)}}
    raise ValueError(f"unknown material class {material!r}; expected one of {', '.join(MATERIAL_CLASSES)}")


def slot_parameters(name: str, material: str) -> dict[str, Any]:
    """Descriptive baked values of a slot, recorded in the frame's params."""
    index = int(name.rsplit("_", 1)[1])
    if material == "transparent":
        return {"ior": GLASS_IOR[index % len(GLASS_IOR)]}
    if material == "specular":
        return {"metal": METALS[index % len(METALS)]}
    return {}


def sample_appearance(rng: np.random.Generator, material: str, dark_p: float = 0.0,
                      glossy_p: float = 0.0, vivid_p: float = 0.0,
                      dark_brightness_max: tuple[float, float] | None = None,
                      dark_ir_albedo: tuple[float, float] | None = None, plain_p: float = 0.0,
                      clear_p: float = 0.0, haze: tuple[float, float] | None = None) -> dict[str, Any]:
    """Per-scene values of one object's material: tint, roughness or texture. A diffuse object is dark with
    chance `dark_p` (texture channels in DARK_BRIGHTNESS, or up to a top drawn from `dark_brightness_max`; with
    `dark_ir_albedo`, an `ir_albedo` drawn there that its surface adds for the projector's light,
    `ir_integrator`), else one vivid colour (`vivid_texture`) with chance `vivid_p`, else one unsaturated colour
    (`plain_texture`) with chance `plain_p`, and glossy with chance `glossy_p` (then `finish` and a roughness
    `alpha`); a transparent object is clear (tint 1) with chance `clear_p`, else tinted; at 0 and None none of
    them draws a number, so recipes without them sample exactly as before. A transparent object gets a `haze`
    drawn from `haze` (the weight of its white scattering layer, `slot_bsdf`) when that is given."""
    if material == "transparent":
        tint = 1.0 - rng.uniform(0.0, 0.12) * rng.dirichlet(np.ones(3)) * 3
        # The tint is drawn either way: the scene's other draws do not depend on which objects came out clear.
        # Mitsuba applies it at every refraction, four times through a bottle's two walls: a tint of 0.9 is 0.66
        # there, where clear PET or glass loses a few per cent.
        clear = clear_p > 0 and rng.uniform() < clear_p
        appearance = {"tint": [1.0, 1.0, 1.0] if clear else np.clip(tint, 0.6, 1.0).round(4).tolist()}
        if haze is not None:
            appearance["haze"] = round(float(rng.uniform(*haze)), 4)
        return appearance
    if material == "specular":
        tint = rng.uniform(0.75, 1.0) * (1 - rng.uniform(0, 0.1, size=3))
        return {"alpha": round(float(rng.uniform(0.02, 0.15)), 4), "tint": tint.round(4).tolist()}
    if material == "diffuse":
        dark = dark_p > 0 and rng.uniform() < dark_p
        vivid = not dark and vivid_p > 0 and rng.uniform() < vivid_p
        plain = not dark and not vivid and plain_p > 0 and rng.uniform() < plain_p
        if vivid:
            texture = vivid_texture(rng, TEXTURE_SIZE["object"])
        elif plain:
            texture = plain_texture(rng, TEXTURE_SIZE["object"], PLAIN_SATURATION, PLAIN_VALUE)
        else:
            brightness = DIFFUSE_BRIGHTNESS
            if dark:
                top = DARK_BRIGHTNESS[1] if dark_brightness_max is None else rng.uniform(*dark_brightness_max)
                brightness = (DARK_BRIGHTNESS[0], top)
            texture = procedural_texture(rng, TEXTURE_SIZE["object"], brightness)
        appearance: dict[str, Any] = {"texture": texture}
        if dark:
            appearance["dark"] = True
            if dark_ir_albedo is not None:
                appearance["ir_albedo"] = round(float(rng.uniform(*dark_ir_albedo)), 4)
        if vivid:
            appearance["vivid"] = True
        if plain:
            appearance["plain"] = True
        if glossy_p > 0 and rng.uniform() < glossy_p:
            appearance.update(finish="glossy", alpha=round(float(rng.uniform(0.02, 0.3)), 4))
        return appearance
    raise ValueError(f"unknown material class {material!r}")


def procedural_texture(rng: np.random.Generator, size: int, brightness: tuple[float, float]) -> np.ndarray:
    """A random tileable colour texture, (size, size, 3) float32 linear reflectance.

    One of: plain with noise, stripes, checker, wood grain, blotches.
    """
    y, x = np.mgrid[0:size, 0:size] / size * 2 * np.pi
    base = rng.uniform(*brightness, size=3)
    other = rng.uniform(*brightness, size=3)
    kind = int(rng.integers(5))
    k = int(rng.integers(1, 6))
    if kind == 0:
        t = np.zeros_like(x)
    elif kind == 1:
        t = (np.sin(k * x + rng.uniform(0, 6)) > rng.uniform(-0.5, 0.5)).astype(float)
    elif kind == 2:
        t = ((np.sin(k * x) > 0) ^ (np.sin(k * y) > 0)).astype(float)
    elif kind == 3:
        t = 0.5 + 0.5 * np.sin(3 * k * x + 2.0 * np.sin(y + rng.uniform(0, 6)) + np.sin(2 * x))
    else:
        t = _smooth_noise(rng, size, cells=int(rng.integers(2, 8)))
        t = (t - t.min()) / (np.ptp(t) + 1e-9)
    t = t + rng.uniform(0.02, 0.15) * _smooth_noise(rng, size, cells=size // 4)
    texture = base[None, None] * (1 - t[..., None]) + other[None, None] * t[..., None]
    return np.clip(texture, 0.01, 0.95).astype(np.float32)


def vivid_texture(rng: np.random.Generator, size: int) -> np.ndarray:
    """One saturated colour (saturation `VIVID_SATURATION`, value `VIVID_VALUE`): `plain_texture`."""
    return plain_texture(rng, size, VIVID_SATURATION, VIVID_VALUE)


def plain_texture(rng: np.random.Generator, size: int, saturation: tuple[float, float],
                  value: tuple[float, float]) -> np.ndarray:
    """One colour (HSV hue uniform, saturation and value drawn in these ranges, in sRGB) with a faint mottle of
    1-3 %, as moulded plastic has; (size, size, 3) float32 linear reflectance."""
    hue, saturation, value = rng.uniform(0, 1), rng.uniform(*saturation), rng.uniform(*value)
    rgb = np.array(colorsys.hsv_to_rgb(hue, saturation, value))
    linear = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    mottle = 1 + rng.uniform(0.01, 0.03) * _smooth_noise(rng, size, cells=size // 8)
    return np.clip(linear[None, None] * mottle[..., None], 0.002, 0.95).astype(np.float32)


def _smooth_noise(rng: np.random.Generator, size: int, cells: int) -> np.ndarray:
    """Tileable value noise: random values on a `cells` grid, bilinearly upsampled, (size, size)."""
    grid = rng.normal(size=(cells, cells))
    coords = np.arange(size) / size * cells
    i0 = np.floor(coords).astype(int)
    f = coords - i0
    i1 = (i0 + 1) % cells
    rows = grid[i0] * (1 - f)[:, None] + grid[i1] * f[:, None]
    return rows[:, i0] * (1 - f)[None, :] + rows[:, i1] * f[None, :]


def environment(rng: np.random.Generator, height: int = 32) -> np.ndarray:
    """A procedural HDR environment (equirectangular, (height, 2*height, 3) float32): sky-to-floor gradient,
    a few bright windows/lamps, coloured tint."""
    w = 2 * height
    theta = (np.arange(height) + 0.5) / height * np.pi
    sky = rng.uniform(0.3, 1.2) * rng.uniform(0.8, 1.0, size=3)
    floor = rng.uniform(0.05, 0.3) * rng.uniform(0.7, 1.0, size=3)
    blend = (0.5 + 0.5 * np.cos(theta))[:, None, None]
    env = np.broadcast_to(floor * (1 - blend) + sky * blend, (height, w, 3)).copy()
    yy, xx = np.mgrid[0:height, 0:w]
    for _ in range(int(rng.integers(1, 5))):
        cy, cx = rng.uniform(0.1, 0.45) * height, rng.uniform(0, w)
        ry, rx = rng.uniform(1, 4), rng.uniform(1, 6)
        dx = np.minimum(np.abs(xx - cx), w - np.abs(xx - cx))
        spot = np.exp(-((yy - cy) / ry) ** 2 - (dx / rx) ** 2)
        env += spot[..., None] * rng.uniform(3, 20) * rng.uniform(0.8, 1.0, size=3)
    return env.astype(np.float32)
