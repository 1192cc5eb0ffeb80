"""AISPO: depth completion for transparent and specular objects."""

from .config import Config, ConfigError, load_config
from .model import AISPO, ShapePriorAutoencoder, build_model, build_shape_prior

__version__ = "0.1.0"
__all__ = ["AISPO", "Config", "ConfigError", "ShapePriorAutoencoder", "build_model", "build_shape_prior",
           "load_config", "__version__"]
