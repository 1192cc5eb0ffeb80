"""Non-learned and learned baselines for the comparison tables."""

from .inpaint import inpaint_depth

__all__ = ["inpaint_depth"]
