"""Small tabletop frames in the `synthetic` layout, made from trimesh geometry without the renderer.

For tests, benchmarks and smoke runs of the grasp benchmark: depth is exact ray casting of the triangle
meshes (pybullet's rayTestBatch) through pixel centres at integer coordinates, the convention of
`backproject`. The raw depth imitates the two failure modes of active stereo on non-Lambertian objects:
"see-through" (the pixel shows what lies behind the object, e.g. the table through glass) or "holes"
(no depth); "exact" keeps the ground truth.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from aispo import atomic
from aispo.data import io
from aispo.data.datasets.dreds import write_instance_mask

RAW_MODES = ("see-through", "holes", "exact")
MATERIAL_CODES = {"diffuse": 1, "transparent": 2, "specular": 3}
MAX_RANGE_M = 5.0
RAY_BATCH = 8192  # pybullet returns at most 16383 results per rayTestBatch call


def cup_mesh(radius: float = 0.032, height: float = 0.10, wall: float = 0.002, bottom: float = 0.005,
             sections: int = 32) -> trimesh.Trimesh:
    """A thin-walled open cup standing on z = 0 (watertight, revolved profile)."""
    inner = radius - wall
    profile = np.array([[0, 0], [radius, 0], [radius, height], [inner, height], [inner, bottom], [0, bottom]])
    return trimesh.creation.revolve(profile, sections=sections)


def can_mesh(radius: float = 0.033, height: float = 0.12, sections: int = 32) -> trimesh.Trimesh:
    """A closed cylinder standing on z = 0."""
    mesh = trimesh.creation.cylinder(radius=radius, height=height, sections=sections)
    mesh.apply_translation((0, 0, height / 2))
    return mesh


def box_mesh(extents: tuple[float, float, float]) -> trimesh.Trimesh:
    mesh = trimesh.creation.box(extents=extents)
    mesh.apply_translation((0, 0, extents[2] / 2))
    return mesh


@dataclass
class ToyObject:
    mesh: trimesh.Trimesh  # object frame, base on z = 0
    material: str
    category: str
    xy: tuple[float, float] = (0.0, 0.0)
    yaw: float = 0.0
    z: float = 0.0  # height of the object frame's origin; > 0 leaves it hanging in the air

    def pose(self) -> np.ndarray:
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        pose = np.eye(4)
        pose[:2, :2] = [[c, -s], [s, c]]
        pose[:3, 3] = (*self.xy, self.z)
        return pose


def look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(4, 4) camera-to-world, OpenCV axes (x right, y down, z forward), world z up."""
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, (0.0, 0.0, 1.0))
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    pose = np.eye(4)
    pose[:3, :3] = np.stack([right, down, forward], axis=1)
    pose[:3, 3] = eye
    return pose


def orbit_camera(distance: float = 0.66, elevation_deg: float = 42.0, azimuth_deg: float = -90.0,
                 target: tuple[float, float, float] = (0.0, 0.0, 0.05)) -> np.ndarray:
    e, a = np.deg2rad(elevation_deg), np.deg2rad(azimuth_deg)
    target = np.asarray(target, dtype=np.float64)
    eye = target + distance * np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    return look_at(eye, target)


def intrinsics(height: int, width: int, focal: float) -> np.ndarray:
    return np.array([[focal, 0, (width - 1) / 2], [0, focal, (height - 1) / 2], [0, 0, 1.0]])


def ray_cast(meshes: list[trimesh.Trimesh], K: np.ndarray, camera_pose: np.ndarray,
             size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """z-depth (H, W) float32 metres (0 = no hit) and index of the mesh hit first (H, W) int32 (-1 = none).

    Exact ray-triangle tests against static concave triangle meshes in a private pybullet DIRECT world
    (Bullet's batch ray test is ~100x faster than trimesh's pure-Python intersector).
    """
    import pybullet as p

    h, w = size
    v, u = np.mgrid[0:h, 0:w]
    rays = np.linalg.solve(K, np.stack([u.ravel(), v.ravel(), np.ones(h * w)]).astype(np.float64)).T
    directions = rays @ camera_pose[:3, :3].T
    origin = camera_pose[:3, 3]
    ends = origin + directions * (MAX_RANGE_M / np.linalg.norm(directions, axis=1, keepdims=True))
    client = p.connect(p.DIRECT)
    try:
        owner = {}
        for k, mesh in enumerate(meshes):
            shape = p.createCollisionShape(p.GEOM_MESH, vertices=np.asarray(mesh.vertices).tolist(),
                                           indices=np.asarray(mesh.faces).ravel().tolist(),
                                           flags=p.GEOM_FORCE_CONCAVE_TRIMESH, physicsClientId=client)
            owner[p.createMultiBody(0, shape, physicsClientId=client)] = k
        starts = np.broadcast_to(origin, ends.shape)
        hits = []
        for lo in range(0, len(ends), RAY_BATCH):
            hits.extend(p.rayTestBatch(starts[lo:lo + RAY_BATCH].tolist(), ends[lo:lo + RAY_BATCH].tolist(),
                                       physicsClientId=client))
    finally:
        p.disconnect(client)
    if len(hits) != len(ends):
        raise RuntimeError(f"rayTestBatch returned {len(hits)} results for {len(ends)} rays")
    which = np.array([owner.get(hit[0], -1) for hit in hits], dtype=np.int32)
    points = np.array([hit[3] for hit in hits], dtype=np.float64)
    depth = ((points - origin) @ camera_pose[:3, 2]).astype(np.float32)
    depth[which < 0] = 0
    return depth.reshape(h, w), which.reshape(h, w)


def table_mesh(half: float = 0.6) -> trimesh.Trimesh:
    return box_mesh((2 * half, 2 * half, 0.05)).apply_translation((0, 0, -0.05))


def write_toy_frame(scene_dir: Path, index: int, objects: list[ToyObject], *, camera_pose: np.ndarray | None = None,
                    size: tuple[int, int] = (120, 160), focal: float = 153.75,
                    raw: dict[str, str] | None = None, save_geometry: bool = True) -> Path:
    """Write frame `index` of `scene_dir`; returns the path of its NNNN_frame.json.

    raw: material -> one of RAW_MODES (default transparent "see-through", specular "holes").
    """
    raw = {"transparent": "see-through", "specular": "holes", **(raw or {})}
    for material, mode in raw.items():
        if mode not in RAW_MODES:
            raise ValueError(f"raw mode for {material!r} must be one of {RAW_MODES}, got {mode!r}")
    scene_dir = Path(scene_dir)
    scene_dir.mkdir(parents=True, exist_ok=True)
    prefix = scene_dir / f"{index:04d}"
    camera_pose = orbit_camera() if camera_pose is None else camera_pose
    K = intrinsics(*size, focal)
    world = [table_mesh()] + [o.mesh.copy().apply_transform(o.pose()) for o in objects]
    gt, which = ray_cast(world, K, camera_pose, size)
    ids = which.copy()  # mesh index 0 = table -> instance 0, object k -> instance k
    ids[ids < 0] = 0
    raw_depth = gt.copy()
    for material, mode in raw.items():
        affected = [k + 1 for k, o in enumerate(objects) if o.material == material]
        pixels = np.isin(ids, affected)
        if mode == "holes":
            raw_depth[pixels] = 0
        elif mode == "see-through" and affected:
            keep = [m for k, m in enumerate(world) if k not in affected]
            behind, _ = ray_cast(keep, K, camera_pose, size)
            raw_depth[pixels] = behind[pixels]
    io.write_depth(f"{prefix}_depth_120.exr", gt)
    io.write_depth(f"{prefix}_simDepthImage.exr", raw_depth)
    write_instance_mask(Path(f"{prefix}_mask.exr"), ids)
    shade = np.clip(255 * (1.2 - gt / max(float(gt.max()), 1e-6)), 0, 255).astype(np.uint8)
    io.write_rgb(f"{prefix}_color.png", np.dstack([shade] * 3))
    instances = []
    meta_lines = []
    for k, obj in enumerate(objects, start=1):
        entry = {"id": k, "material": obj.material, "category": obj.category, "family": obj.category,
                 "pose": obj.pose().tolist(), "params": {}}
        if save_geometry:
            mesh_rel = f"{prefix.name}_meshes/inst{k:02d}.obj"
            (scene_dir / mesh_rel).parent.mkdir(exist_ok=True)
            with atomic.writing(scene_dir / mesh_rel) as tmp:
                obj.mesh.export(tmp, file_type="obj")
            entry["mesh"] = mesh_rel
        instances.append(entry)
        meta_lines.append(f"{k} 0 {MATERIAL_CODES[obj.material]}")
    atomic.write_text(f"{prefix}_meta.txt", "\n".join(meta_lines) + "\n")
    frame = {"format": "aispo-synth", "version": 1, "K": K.tolist(), "resolution": list(size),
             "camera_pose": camera_pose.tolist(), "split": scene_dir.parent.name, "seed": None,
             "instances": instances}
    path = Path(f"{prefix}_frame.json")
    atomic.write_json(path, frame)  # last: a frame whose JSON exists is complete
    return path
