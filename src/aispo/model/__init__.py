"""The AISPO network, one file per part of the paper's figure."""

from .aispo import AISPO, build_model, build_shape_prior
from .dpt import DPTHead
from .encoders import DepthEncoder, RGBEncoder
from .fusion import CrossAttention, FusionBlock, HierarchicalFusion
from .shape_prior import ShapePriorAutoencoder, ShapePriorDecoder, ShapePriorEncoder

__all__ = [
    "AISPO", "build_model", "build_shape_prior", "DPTHead", "DepthEncoder", "RGBEncoder", "CrossAttention",
    "FusionBlock", "HierarchicalFusion", "ShapePriorAutoencoder", "ShapePriorDecoder", "ShapePriorEncoder",
]
