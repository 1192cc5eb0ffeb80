"""Typed configuration: presets as YAML files, read into dataclasses with strict key and type checks.

A config file has two sections, ``model`` and ``train``. Every key is declared below; an unknown key or a
value of the wrong type is an error naming the key, so a typo never silently falls back to a default.
The dataclasses hold no architecture or training numbers: those live in the presets. `paper.yaml` is the
only place with the paper's numbers; it must set every key, and a config without a `base:` key starts from it.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

PRESET_DIR = Path(__file__).parent / "configs"


@dataclass
class ViTConfig:
    """A plain ViT (the DINOv2 RGB encoder and the shape-prior encoder/decoder)."""

    embed_dim: int
    depth: int
    num_heads: int
    patch_size: int
    out_indices: tuple[int, ...]


@dataclass
class SwinConfig:
    embed_dim: int
    depths: tuple[int, ...]
    num_heads: tuple[int, ...]
    window_size: int
    patch_size: int
    drop_path_rate: float
    # The channels the raw-depth encoder reads, in order: "raw" (the raw depth), "fill" (the hole fill a
    # fill_residual decoder corrects, so that the network sees what it adds its correction to), "mask" (the
    # object mask). Models before v17 read the raw depth alone. "raw" comes first, so that a model fine-tuned
    # from one with fewer channels starts as that model (`--init` zero-initialises the added channels).
    inputs: tuple[str, ...] = ("raw",)


@dataclass
class FusionConfig:
    dim: int
    num_heads: int
    mlp_ratio: float
    # Every stream is resampled to one token grid before the cross-attention, one token per `stride` input
    # pixels: the shape-prior grid (16 x 16 at 256 px, 15 x 20 at 240 x 320).
    stride: int


DECODER_OUTPUTS = ("metric", "fill_residual")
DEPTH_ENCODER_INPUTS = ("raw", "fill", "mask")
CONFIDENCE_RESOLUTIONS = ("full", "half")


@dataclass
class DPTConfig:
    branch_channels: tuple[int, int, int, int]
    features: int
    # "metric": sigmoid(x) * max_depth, as the paper. "fill_residual": a correction added to a hole fill of the
    # raw depth (measured pixels outside the mask, pulled into the holes), zero at initialisation, so training
    # starts from inpainting instead of from a constant.
    output: str = "metric"
    # A second head: per pixel, the probability that the depth is within 5 % of the truth (delta 1.05), trained
    # on detached decoder features (it cannot change the depth); `temperature` divides its logit, fitted on a
    # held-out split after training (benchmarks/confidence_calibration.py).
    confidence: bool = False
    confidence_temperature: float = 1.0
    # Where the confidence head runs: "full" (the input resolution, as models before v13 were trained) or
    # "half" (the decoder's last feature map, its logits upsampled): a quarter of the pixels for its two 3x3
    # convolutions, a fifth of the tiny network's multiply-adds, and a per-pixel probability needs no finer grid.
    confidence_resolution: str = "full"


# No tabletop RGB-D camera reports more than this; a larger value is almost always millimetres.
MAX_PLAUSIBLE_DEPTH_M = 20.0

INPUT_FITS = ("aspect", "squeeze")
# What a `fill_residual` output corrects. "push_pull": the network fills the raw depth's holes itself
# (`model.hole_fill`, plain tensor code). "inpaint": the input pipeline hands it OpenCV's Navier-Stokes
# inpainting of the holes and the mask (`baselines.inpaint_depth`), computed on the network-size frame: on
# real frames that fill is the stronger start (ClearGrasp D435 frame 123 at 240x320, object pixels: MAE 43 mm,
# delta1.05 57 %, against 50 mm, 40 % for push-pull; it costs 13-30 ms there). "inpaint_near": the same, each
# object filled only from the near side of what surrounds it (`baselines.inpaint_near_side`): the wall behind a
# bottle's neck no longer pulls the fill metres back (object pixels of the engine's splits, as a method of its
# own: val 42 mm against 52, test 47 against 56; benchmarks/results/session29/fill_*.json). "inpaint_near_tight":
# the same with sources at most 4 % (not 8 %) behind the near side: the tops of tall objects, still filled too far
# (their fill's top third 68 mm farther than its bottom third, relative to the truth, on the val split of
# data/varied2), come nearer (tilt 53 mm; benchmarks/results/session30/fill_objects_varied2_val.json).
INPUT_FILLS = ("push_pull", "inpaint", "inpaint_near", "inpaint_near_tight")


@dataclass
class InputConfig:
    """How a frame becomes the network's input (`aispo.preprocess`); travels in every checkpoint's config.

    fit "aspect": the frame is scaled so that its short side matches the short side of `size`, keeping its
    aspect, and padded up to a multiple of `multiple` (training frames are cropped to `size`'s aspect first).
    fit "squeeze": resized to `size` whatever its aspect (the first bundled models were trained so).
    """

    size: tuple[int, int]  # (H, W) of the training input
    fit: str = "aspect"
    multiple: int = 16  # input sides are padded to this (the ViT patch; Swin pads its own windows)
    fill: str = "push_pull"  # INPUT_FILLS: the hole fill a fill_residual output corrects

    @property
    def takes_fill(self) -> bool:
        """Whether the input pipeline computes the fill and hands it to the network (its `fill` argument)."""
        return self.fill != "push_pull"


@dataclass
class AISPOConfig:
    """The paper's network (`aispo.model.AISPO`); the paper's numbers are in paper.yaml."""

    input: InputConfig
    max_depth: float
    rgb_encoder: ViTConfig
    shape_encoder: ViTConfig
    shape_decoder_depth: int
    depth_encoder: SwinConfig
    fusion: FusionConfig
    decoder: DPTConfig
    arch: str = "aispo"
    use_rgb: bool = True
    use_shape_prior: bool = True
    freeze_rgb: bool = True
    # pretrained: ask timm for the public DINOv2 and Swin weights (needs network or a filled HF cache).
    pretrained: bool = False
    rgb_weights: str | None = None
    depth_weights: str | None = None


@dataclass
class UNetConfig:
    """The learned baseline of the comparison tables (`aispo.baselines.DepthUNet`)."""

    input: InputConfig
    max_depth: float
    channels: tuple[int, ...]
    arch: str = "unet"
    output: str = "metric"  # as DPTConfig.output


@dataclass
class SegmenterConfig:
    """The mask predictor for completion without a user mask (`aispo.segmenter.MaterialSegmenter`): which
    pixels are transparent and which specular, from RGB and raw depth. `max_depth` only scales its depth input."""

    input: InputConfig
    max_depth: float
    channels: tuple[int, ...]
    arch: str = "segmenter"
    # A pixel is masked when its larger class probability exceeds this. Chosen for completion, not for IoU
    # (`benchmarks/segmenter_threshold.py`, on a validation split): a missed glass pixel keeps the sensor's
    # wrong depth, a false alarm on an opaque one is completed from depth the network mostly keeps.
    threshold: float = 0.5


MODEL_CONFIGS: dict[str, type] = {"aispo": AISPOConfig, "unet": UNetConfig, "segmenter": SegmenterConfig}
ModelConfig = AISPOConfig | UNetConfig | SegmenterConfig


@dataclass
class GlassReturnsConfig:
    """What a real stereo camera returns on glass that the engine's sensor does not (`data.glass_returns`), drawn
    per transparent object of each training frame; the default changes nothing.

    drop_wrong_p: chance that the object's returns more than `wrong_tolerance` (relative) off are removed. rim_p:
    chance that the top `rim_height_m` of an upright vessel returns its true depth on a `rim_fraction` of its
    pixels, with relative noise `rim_noise` (real D435 rims: 85-94 % present, within 1 cm). Off in the presets:
    both at 0.5 cost real-frame accuracy (docs/data-engine.md).
    """

    drop_wrong_p: float = 0.0
    wrong_tolerance: float = 0.03
    rim_p: float = 0.0
    rim_height_m: tuple[float, float] = (0.004, 0.015)
    rim_fraction: tuple[float, float] = (0.5, 0.95)
    rim_noise: float = 0.004


@dataclass
class OpaqueHolesConfig:
    """Holes punched into the raw depth of opaque objects during training (`aispo.data.opaque_holes`), so that a
    hole is not taken for glass: each opaque instance of a frame, with chance `p`, loses a share drawn from
    `fraction` of its measured pixels in blobs about `blob_px` pixels across (at the frame's own resolution).
    The default changes nothing."""

    p: float = 0.0
    fraction: tuple[float, float] = (0.2, 0.6)
    blob_px: float = 12.0


@dataclass
class TrueReturnsConfig:
    """True depth returned on part of the transparent and specular objects during training
    (`aispo.data.true_returns`), so that a measured depth is not taken for an opaque surface: each such instance of
    a frame, with chance `p`, gets its ground truth (relative noise `noise`) as raw depth on a share drawn from
    `fraction` of its pixels, in patches about `blob_px` pixels across. The default changes nothing."""

    p: float = 0.0
    fraction: tuple[float, float] = (0.3, 1.0)
    blob_px: float = 12.0
    noise: float = 0.005


@dataclass
class ColourJitterConfig:
    """Training-time colour augmentation (`data.transforms.jitter_colour`): brightness, contrast and saturation
    factors drawn in [1 - s, 1 + s], a hue shift of up to `hue` turns (0.5: any hue). The segmenter preset turns
    the hue all the way round so that no object colour can stand for a material."""

    brightness: float = 0.2
    contrast: float = 0.2
    saturation: float = 0.2
    hue: float = 0.02


@dataclass
class TrainConfig:
    lr: float
    weight_decay: float
    batch_size: int
    epochs: int
    warmup_steps: int
    grad_clip: float
    prior_batch_size: int
    prior_epochs: int
    # stage-1 loss weights (alpha) and stage-2 loss weights (beta), as in the paper
    alpha_full: float
    alpha_masked: float
    alpha_sobel: float
    beta_full: float
    beta_masked: float
    num_workers: int
    seed: int
    confidence_weight: float = 0.1  # of the confidence head's loss (binary cross-entropy), when it has one
    beta_silhouette: float = 0.0  # stage 2: L1 on the band either side of the mask's outline (not in the paper)
    silhouette_radius: int = 2  # that band's half-width in pixels of the network's input
    beta_gradient: float = 0.0  # stage 2: L1 of the error's gradient over the object pixels (not in the paper)
    # When > 0, the weights validated and exported are an exponential moving average of the trained ones
    # (timm's ModelEmaV3, updated after every step; 0.998 averages over about the last 500 steps). Not in the paper.
    ema_decay: float = 0.0
    # Chance that a training frame's raw depth is dropped whole (every pixel missing), so that a segmenter learns
    # the colour image's evidence beside the holes' (modality dropout; not in the paper). 0 changes nothing.
    depth_dropout: float = 0.0
    glass_returns: GlassReturnsConfig = dataclasses.field(default_factory=GlassReturnsConfig)
    opaque_holes: OpaqueHolesConfig = dataclasses.field(default_factory=OpaqueHolesConfig)
    true_returns: TrueReturnsConfig = dataclasses.field(default_factory=TrueReturnsConfig)
    colour_jitter: ColourJitterConfig = dataclasses.field(default_factory=ColourJitterConfig)


@dataclass
class Config:
    model: AISPOConfig | UNetConfig | SegmenterConfig
    train: TrainConfig
    name: str = "custom"

    def to_dict(self) -> dict[str, Any]:
        return _to_plain(dataclasses.asdict(self))


class ConfigError(ValueError):
    pass


def _to_plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _to_plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_to_plain(v) for v in value]
    return value


def _convert(value: Any, annotation: Any, key: str) -> Any:
    """Check `value` against a (resolved) type annotation and convert lists to tuples."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(annotation)
        if value is None and type(None) in options:
            return None
        for option in options:
            if option is type(None):
                continue
            try:
                return _convert(value, option, key)
            except ConfigError:
                pass
        raise ConfigError(f"config key '{key}': expected {annotation}, got {value!r}")
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(f"config key '{key}': expected a list, got {value!r}")
        args = typing.get_args(annotation)
        if len(args) == 2 and args[1] is Ellipsis:
            args = (args[0],) * len(value)
        if len(args) != len(value):
            raise ConfigError(f"config key '{key}': expected {len(args)} values, got {len(value)}")
        return tuple(_convert(v, a, f"{key}[{i}]") for i, (a, v) in enumerate(zip(args, value)))
    if dataclasses.is_dataclass(annotation):
        if not isinstance(value, dict):
            raise ConfigError(f"config key '{key}': expected a mapping, got {value!r}")
        return _build(annotation, value, key)
    if annotation is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"config key '{key}': expected a number, got {value!r}")
        return float(value)
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"config key '{key}': expected an integer, got {value!r}")
        return value
    if annotation in (bool, str):
        if not isinstance(value, annotation):
            raise ConfigError(f"config key '{key}': expected {annotation.__name__}, got {value!r}")
        return value
    raise ConfigError(f"config key '{key}': unsupported type {annotation}")


def _build(cls: type, values: dict[str, Any], prefix: str = "", base: Any = None) -> Any:
    """Build `cls` from `values`, each key merged over `base`, so a file may set only some keys. Without a base
    (the paper preset itself) every field without a default must be given."""
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - set(fields))
    if unknown:
        where = f"{prefix}.{unknown[0]}" if prefix else unknown[0]
        raise ConfigError(f"unknown config key '{where}' (known: {', '.join(sorted(fields))})")
    if base is None:
        missing = [n for n, f in fields.items() if n not in values
                   and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
        if missing:
            raise ConfigError(f"config section '{prefix or '<top>'}' lacks the key(s) {missing} (start from a "
                              f"preset with 'base:')")
    built = {}
    for key, value in values.items():
        where = f"{prefix}.{key}" if prefix else key
        under = getattr(base, key) if base is not None else None
        if cls is Config and key == "model":
            built[key] = _build_model(value, where, under)
        elif dataclasses.is_dataclass(hints[key]):
            if not isinstance(value, dict):
                raise ConfigError(f"config key '{where}': expected a mapping, got {value!r}")
            built[key] = _build(hints[key], value, where, under)
        else:
            built[key] = _convert(value, hints[key], where)
    return dataclasses.replace(base, **built) if base is not None else cls(**built)


def _build_model(values: Any, where: str, base: Any) -> Any:
    """The model section: its `arch` picks the config type; keys are merged over `base` of the same arch."""
    if not isinstance(values, dict):
        raise ConfigError(f"config key '{where}': expected a mapping, got {values!r}")
    arch = values.get("arch", base.arch if base is not None else "aispo")
    if arch not in MODEL_CONFIGS:
        raise ConfigError(f"config key '{where}.arch': expected one of {tuple(MODEL_CONFIGS)}, got {arch!r}")
    cls = MODEL_CONFIGS[arch]
    if base is not None and not isinstance(base, cls):  # another architecture: only the input contract carries over
        shared = {k: _to_plain(dataclasses.asdict(base))[k] for k in ("input", "max_depth") if k not in values}
        return _build(cls, {**shared, **values}, where)
    return _build(cls, values, where, base)


def _upgrade(values: dict[str, Any]) -> dict[str, Any]:
    """Configs written before `model.input` and `fusion.stride` existed: a square `resolution` that frames
    were squeezed to, and a fusion `grid` of tokens per side."""
    model = values.get("model")
    if not isinstance(model, dict):
        return values
    model = dict(model)
    if "unet_channels" in model:  # one flat section for both architectures
        channels = model.pop("unet_channels")
        if model.get("arch") == "unet":
            flat = model
            model = {k: flat[k] for k in ("arch", "resolution", "input", "max_depth") if k in flat}
            model["channels"] = channels
            if isinstance(flat.get("decoder"), dict) and "output" in flat["decoder"]:
                model["output"] = flat["decoder"]["output"]
    if "resolution" not in model:
        return {**values, "model": model}
    resolution = model.pop("resolution")
    if isinstance(resolution, int) and not isinstance(resolution, bool):
        model.setdefault("input", {"size": [resolution, resolution], "fit": "squeeze"})
        fusion = model.get("fusion")
        if isinstance(fusion, dict) and "grid" in fusion:
            fusion = dict(fusion)
            grid = fusion.pop("grid")
            if isinstance(grid, int) and grid > 0:
                fusion["stride"] = resolution // grid
            model["fusion"] = fusion
    else:
        model["resolution"] = resolution  # left for the type check to report
    return {**values, "model": model}


PAPER = "paper"


def config_from_dict(values: dict[str, Any], source: str = "<dict>", complete: bool = False) -> Config:
    """A config from a mapping, merged over the config its `base: <preset or path>` names (default: the paper
    preset). With `complete`, the mapping is the whole config (the paper preset itself)."""
    if not isinstance(values, dict):
        raise ConfigError(f"{source}: a config must be a mapping with 'model' and/or 'train' sections")
    values = _upgrade(dict(values))
    base = values.pop("base", None)
    if base is not None and not isinstance(base, str):
        raise ConfigError(f"{source}: config key 'base': expected a preset name or path, got {base!r}")
    try:
        if complete and base is None:
            config = _build(Config, values)
        else:
            config = _build(Config, values, base=load_config(base or PAPER))
        _check_choices(config)
        return config
    except ConfigError as err:
        raise ConfigError(f"{source}: {err}") from None


def _check_choices(config: Config) -> None:
    model = config.model
    if model.input.fit not in INPUT_FITS:
        raise ConfigError(f"config key 'model.input.fit': expected one of {INPUT_FITS}, got {model.input.fit!r}")
    if model.input.fill not in INPUT_FILLS:
        raise ConfigError(f"config key 'model.input.fill': expected one of {INPUT_FILLS}, got {model.input.fill!r}")
    output, key = (model.decoder.output, "decoder.output") if model.arch == "aispo" else \
        (getattr(model, "output", "metric"), "output")
    if output not in DECODER_OUTPUTS:
        raise ConfigError(f"config key 'model.{key}': expected one of {DECODER_OUTPUTS}, got {output!r}")
    if model.arch == "aispo":
        _check_depth_encoder_inputs(model.depth_encoder.inputs)
    if model.arch == "segmenter" and not 0 < model.threshold < 1:
        raise ConfigError(f"config key 'model.threshold': expected a probability in (0, 1), got {model.threshold}")
    if model.arch == "aispo" and model.decoder.confidence_resolution not in CONFIDENCE_RESOLUTIONS:
        raise ConfigError(f"config key 'model.decoder.confidence_resolution': expected one of "
                          f"{CONFIDENCE_RESOLUTIONS}, got {model.decoder.confidence_resolution!r}")
    _check_colour_jitter(config.train.colour_jitter)
    if not 0.0 <= config.train.ema_decay < 1.0:
        raise ConfigError(f"config key 'train.ema_decay': expected a decay in [0, 1) (0: no moving average), got "
                          f"{config.train.ema_decay}")
    if not 0.0 <= config.train.depth_dropout < 1.0:
        raise ConfigError(f"config key 'train.depth_dropout': expected a chance in [0, 1), got "
                          f"{config.train.depth_dropout}")
    _check_patches("train.opaque_holes", config.train.opaque_holes)
    _check_patches("train.true_returns", config.train.true_returns)
    if not 0.0 <= config.train.true_returns.noise < 0.5:
        raise ConfigError(f"config key 'train.true_returns.noise': expected a relative noise in [0, 0.5), got "
                          f"{config.train.true_returns.noise}")
    h, w = model.input.size
    if (min(h, w) < 32 or h % model.input.multiple or w % model.input.multiple) and model.input.fit == "aspect":
        raise ConfigError(f"config key 'model.input.size': {h}x{w} must be multiples of "
                          f"model.input.multiple ({model.input.multiple})")


def _check_depth_encoder_inputs(inputs: tuple[str, ...]) -> None:
    unknown = [name for name in inputs if name not in DEPTH_ENCODER_INPUTS]
    if unknown or not inputs or inputs[0] != "raw" or len(set(inputs)) != len(inputs):
        raise ConfigError(f"config key 'model.depth_encoder.inputs': expected 'raw' first, then any of 'fill' and "
                          f"'mask' once each, got {list(inputs)}")


def _check_colour_jitter(jitter: ColourJitterConfig) -> None:
    for name in ("brightness", "contrast", "saturation"):
        value = getattr(jitter, name)
        if not 0.0 <= value < 1.0:  # a factor of 1 - s must stay positive
            raise ConfigError(f"config key 'train.colour_jitter.{name}': expected a value in [0, 1), got {value}")
    if not 0.0 <= jitter.hue <= 0.5:
        raise ConfigError(f"config key 'train.colour_jitter.hue': expected turns in [0, 0.5], got {jitter.hue}")


def _check_patches(key: str, patches: OpaqueHolesConfig | TrueReturnsConfig) -> None:
    """The settings both per-object patch edits of the raw depth share (chance, share range, patch size)."""
    low, high = patches.fraction
    if not 0.0 <= patches.p <= 1.0:
        raise ConfigError(f"config key '{key}.p': expected a probability in [0, 1], got {patches.p}")
    if not 0.0 <= low <= high <= 1.0:
        raise ConfigError(f"config key '{key}.fraction': expected shares 0 <= low <= high <= 1, got "
                          f"{list(patches.fraction)}")
    if not patches.blob_px > 0:
        raise ConfigError(f"config key '{key}.blob_px': expected a positive size in pixels, got {patches.blob_px}")


def load_config(preset_or_path: str | Path | Config) -> Config:
    """Load a preset by name (``paper``, ``tiny``, ...) or a YAML/JSON file by path."""
    if isinstance(preset_or_path, Config):
        return preset_or_path
    path = Path(preset_or_path)
    if not path.suffix and not path.exists():
        path = PRESET_DIR / f"{preset_or_path}.yaml"
        if not path.exists():
            known = ", ".join(sorted(p.stem for p in PRESET_DIR.glob("*.yaml")))
            raise ConfigError(f"unknown preset '{preset_or_path}' (known presets: {known})")
    if not path.is_file():
        raise ConfigError(f"config file not found: {path}")
    try:
        values = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: not valid YAML/JSON: {err}") from None
    is_paper = path.resolve() == (PRESET_DIR / f"{PAPER}.yaml").resolve()
    config = config_from_dict(values or {}, str(path), complete=is_paper)
    if "name" not in (values or {}):
        config.name = path.stem
    return config
