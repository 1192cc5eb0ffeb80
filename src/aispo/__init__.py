"""AISPO: depth completion for transparent and specular objects.

    import aispo
    completer = aispo.DepthCompleter.from_pretrained("checkpoints/aispo-tiny-synth")
    result = completer.complete(rgb, raw_depth, mask, K)
    net = aispo.create_model("tiny")

The names below are imported on first use (PEP 562), so `import aispo.<module>` and the command line load
PyTorch and timm only when a command needs the PyTorch network.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_EXPORTS = {
    "Config": "config", "ConfigError": "config", "load_config": "config",
    "Completion": "infer", "DepthCompleter": "infer",
    "AISPO": "model", "ShapePriorAutoencoder": "model",
    "available_models": "registry", "create_model": "registry", "create_shape_prior": "registry",
    "register_model": "registry",
}
__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value  # the next lookup is a plain attribute
        return value
    raise AttributeError(f"module 'aispo' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
