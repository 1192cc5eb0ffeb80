"""The AISPO network, one file per part of the paper's figure (build one with `aispo.create_model`)."""

from .aispo import AISPO
from .dpt import DPTHead
from .encoders import DepthEncoder, RGBEncoder
from .fusion import CrossAttention, FusionBlock, HierarchicalFusion
from .hole_fill import push_pull_fill
from .shape_prior import ShapePriorAutoencoder, ShapePriorDecoder, ShapePriorEncoder

__all__ = [
    "AISPO", "DPTHead", "DepthEncoder", "RGBEncoder", "CrossAttention", "FusionBlock", "HierarchicalFusion",
    "push_pull_fill", "ShapePriorAutoencoder", "ShapePriorDecoder", "ShapePriorEncoder",
]
