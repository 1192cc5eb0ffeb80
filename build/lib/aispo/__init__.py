"""AISPO: depth completion for transparent and specular objects.

    import aispo
    completer = aispo.DepthCompleter.from_pretrained("checkpoints/aispo-tiny-synth")
    result = completer.complete(rgb, raw_depth, mask, K)
    net = aispo.create_model("tiny")
"""

from .config import Config, ConfigError, load_config
from .infer import Completion, DepthCompleter
from .model import AISPO, ShapePriorAutoencoder
from .registry import available_models, create_model, create_shape_prior, register_model

__version__ = "0.1.0"
__all__ = ["AISPO", "Completion", "Config", "ConfigError", "DepthCompleter", "ShapePriorAutoencoder",
           "available_models", "create_model", "create_shape_prior", "load_config", "register_model",
           "__version__"]
