"""Grasp proposers working only on the target's back-projected depth points (so they isolate depth quality).

Both return a top-down parallel-jaw `Grasp` (pad centre, closing-axis yaw, opening) or raise `NoProposal`
with the reason. Neither looks at the true geometry.

top_down (primary metric, deterministic): points within 1.5 cm of the top (98th percentile height); centre =
midpoint of their extent along their principal axes; closing axis = the narrower principal axis; pad height =
top - 3 cm, at least 1.5 cm above the table. Opening = span + 1.5 cm, at most 8 cm (fully open when wider,
as a robot would try), where the span is what the open fingers must clear on the way down: twice the largest
distance, along the closing axis, of any point above the pad height from the centre. (Measuring only the top
band, as a first prototype did, puts the fingers onto anything that bulges below the rim: wine-glass bowls,
bottle shoulders, jars.)

antipodal (second metric, deterministic): normals by local PCA of the points; at each height band and each
closing direction (every 10 deg), the two extreme points must have outward normals inside a friction cone
(mu = 0.5) about the closing line, and the span above the band must fit the opening; the best-aligned, then
narrowest, pair is chosen.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .gripper import MAX_OPENING_M
from .options import PROPOSERS  # noqa: F401 - part of this module's interface

MIN_POINTS = 20
TOP_PERCENTILE = 98.0
TOP_BAND_M = 0.015
BELOW_TOP_M = 0.03
MIN_PAD_HEIGHT_M = 0.015
CLEARANCE_M = 0.015
MIN_MARGIN_M = 0.005  # antipodal: the pair must fit with at least this much to spare
CONE_MU = 0.5


class NoProposal(Exception):
    """The depth gives nothing to grasp; str(err) is the reason recorded in the trial."""


DOWN = (0.0, 0.0, -1.0)


@dataclass(frozen=True)
class Grasp:
    """A parallel-jaw grasp: where the point between the finger pads goes, along which direction the hand
    approaches it, and along which axis the fingers close.

    The top-down proposers leave `approach` at straight down and `closing` at None, which means the horizontal
    axis at `yaw`; the 6-DoF planner (`aispo.grasp.planner`) sets both.
    """

    center: tuple[float, float, float]  # pad centre in world, metres
    yaw: float  # closing axis angle in the world xy-plane, radians in [0, pi)
    opening_m: float
    width_m: float  # span the open fingers must clear along the closing axis, as the depth shows it
    too_wide: bool  # the depth says the object is wider than the gripper's opening: tried fully open
    approach: tuple[float, float, float] = DOWN  # unit vector, the direction the hand moves in
    closing: tuple[float, float, float] | None = None  # unit vector perpendicular to `approach`
    score: float = 0.0  # the planner's score (higher is better); 0 for the top-down proposers
    kind: str = "top-down"  # top-down | inclined | side

    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        """(approach, closing) as unit (3,) float64 arrays."""
        approach = np.asarray(self.approach, dtype=np.float64)
        if self.closing is None:
            return approach, np.array([np.cos(self.yaw), np.sin(self.yaw), 0.0])
        return approach, np.asarray(self.closing, dtype=np.float64)

    def to_dict(self) -> dict:
        return asdict(self)


def _check(points: np.ndarray) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must be (N, 3), got {points.shape}")
    if len(points) < MIN_POINTS:
        raise NoProposal(f"only {len(points)} valid depth points in the target's mask (need >= {MIN_POINTS})")
    return points


def span(points: np.ndarray, center_xy: np.ndarray, z: float, axis: np.ndarray) -> float:
    """Twice the largest |distance| along `axis` from `center_xy` of the points at or above height z."""
    above = points[points[:, 2] >= z, :2]
    return float(2 * np.abs((above - center_xy) @ axis).max()) if len(above) else 0.0


def _grasp(center_xy: np.ndarray, z: float, axis: np.ndarray, width: float,
           clearance: float = CLEARANCE_M) -> Grasp:
    yaw = float(np.arctan2(axis[1], axis[0]) % np.pi)
    wanted = width + clearance
    return Grasp((float(center_xy[0]), float(center_xy[1]), float(z)), yaw, float(min(wanted, MAX_OPENING_M)),
                 float(width), bool(width >= MAX_OPENING_M))


def top_down(points: np.ndarray, clearance: float = CLEARANCE_M) -> Grasp:
    """points: (N, 3) float world metres of the target (z up, table at 0). The hand opens to the span at the
    pad height + `clearance`, at most `MAX_OPENING_M`."""
    points = _check(points)
    top = float(np.percentile(points[:, 2], TOP_PERCENTILE))
    band = points[points[:, 2] >= top - TOP_BAND_M, :2]
    if len(band) < 3:
        raise NoProposal(f"only {len(band)} depth points near the top (z >= {top - TOP_BAND_M:.3f} m)")
    mean = band.mean(axis=0)
    _, vectors = np.linalg.eigh(np.cov((band - mean).T))
    minor, major = vectors[:, 0], vectors[:, 1]
    along_minor, along_major = (band - mean) @ minor, (band - mean) @ major
    center = mean + minor * (along_minor.max() + along_minor.min()) / 2 \
        + major * (along_major.max() + along_major.min()) / 2
    z = max(top - BELOW_TOP_M, MIN_PAD_HEIGHT_M)
    return _grasp(center, z, minor, span(points, center, z, minor), clearance)


def point_normals(points: np.ndarray, viewpoint: np.ndarray, neighbours: int = 12) -> np.ndarray:
    """(N, 3) unit normals by PCA of each point's neighbours, oriented towards `viewpoint` (3,)."""
    from scipy.spatial import cKDTree

    k = min(neighbours, len(points))
    _, index = cKDTree(points).query(points, k=k)
    local = points[index] - points[index].mean(axis=1, keepdims=True)
    _, vectors = np.linalg.eigh(np.einsum("nki,nkj->nij", local, local))
    normals = vectors[:, :, 0]
    flip = np.einsum("ni,ni->n", normals, viewpoint - points) < 0
    normals[flip] *= -1
    return normals


def antipodal(points: np.ndarray, viewpoint: np.ndarray) -> Grasp:
    """points: (N, 3) world metres; viewpoint: (3,) camera centre in world (orients the normals)."""
    points = _check(points)
    normals = point_normals(points, np.asarray(viewpoint, dtype=np.float64))
    top = float(np.percentile(points[:, 2], TOP_PERCENTILE))
    cone = np.cos(np.arctan(CONE_MU))
    angles = np.deg2rad(np.arange(0.0, 180.0, 10.0))
    best: tuple[float, float] | None = None
    choice = None
    for z in np.arange(max(MIN_PAD_HEIGHT_M, top - 0.08), top - 0.005 + 1e-9, 0.01):
        band = np.abs(points[:, 2] - z) < 0.005
        if band.sum() < 6:
            continue
        xy, nxy = points[band, :2], normals[band, :2]
        for angle in angles:
            axis = np.array([np.cos(angle), np.sin(angle)])
            projection = xy @ axis
            low, high = int(np.argmin(projection)), int(np.argmax(projection))
            width = float(projection[high] - projection[low])
            if width <= 0 or width > MAX_OPENING_M - MIN_MARGIN_M:
                continue
            # outward normals at the two ends must lie within the cone about -axis and +axis
            align = min(_cosine(nxy[low], -axis), _cosine(nxy[high], axis))
            key = (round(align, 3), -width)
            if align < cone or (best is not None and key <= best):
                continue
            center = (xy[low] + xy[high]) / 2
            clear = span(points, center, z, axis)
            if clear <= MAX_OPENING_M - MIN_MARGIN_M:
                best, choice = key, (center, z, axis, clear)
    if choice is None:
        raise NoProposal("no antipodal pair of depth points inside the friction cone and the 8 cm opening")
    center, z, axis, width = choice
    return _grasp(center, z, axis, width)


def _cosine(vector: np.ndarray, axis: np.ndarray) -> float:
    norm = float(np.linalg.norm(vector))
    return float(vector @ axis / norm) if norm > 1e-9 else -1.0
