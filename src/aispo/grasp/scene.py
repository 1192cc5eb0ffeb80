"""Rebuild a frame's objects in pybullet: meshes -> cached compound collision OBJ -> URDF -> bodies.

Each object's URDF link frame sits at its centre of mass with the object's axes (the collision mesh is
offset by -com), so `getBasePositionAndOrientation` (which reports the inertial frame) is the COM. Mass comes
from the frame's params ("mass_kg") or volume x density; inertia from trimesh, written with
URDF_USE_INERTIA_FROM_FILE so pybullet does not replace it with a bounding-box guess. The table is a static
box whose top is the world plane z = 0.
"""

from __future__ import annotations

import hashlib
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as p
import trimesh
from scipy.spatial.transform import Rotation

from .. import atomic
from .decomposition import collision_obj
from .frames import SceneObject

DENSITY_KG_M3 = 1000.0
MASS_RANGE_KG = (0.02, 1.0)
MAX_EXTENT_M = 1.0  # a tabletop object larger than this is almost surely not in metres
TABLE_HALF_EXTENTS = (0.6, 0.6, 0.025)
TABLE_FRICTION = 1.0  # Bullet multiplies coefficients: object-table friction = object friction x 1.0


@dataclass(frozen=True)
class ObjectAsset:
    """What a worker needs to load one object: picklable, no pybullet state."""

    id: int
    material: str
    category: str
    urdf: str
    position: tuple[float, float, float]  # COM in world, metres
    orientation: tuple[float, float, float, float]  # xyzw (pybullet order)
    mass_kg: float
    parts: int


def load_mesh(path: Path) -> trimesh.Trimesh:
    """A single triangle mesh in metres; errors name the file and the problem."""
    try:
        mesh = trimesh.load(path, force="mesh", process=True)
    except Exception as err:  # noqa: BLE001 - trimesh raises many types for broken files
        raise ValueError(f"{path}: cannot read mesh ({err})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ValueError(f"{path}: no triangles in mesh")
    extent = float(np.max(mesh.extents))
    if not np.isfinite(mesh.vertices).all() or extent > MAX_EXTENT_M or extent <= 0:
        raise ValueError(f"{path}: mesh extent {extent:.3g} is not a tabletop object in metres")
    return mesh


def decompose_meshes(paths: list[Path], cache_dir: Path, mode: str, workers: int, progress: bool = True) -> None:
    """Fill the decomposition cache for every mesh, `workers` at a time (CoACD takes seconds per mesh). With
    workers > 1 the processes are spawned, which re-imports the calling script: a script must call this under
    `if __name__ == "__main__":`, or its workers die at start-up and this raises a RuntimeError saying so."""
    from tqdm import tqdm

    jobs = [(str(path), str(cache_dir), mode) for path in paths]
    bar = tqdm(total=len(jobs), desc="collision geometry", unit="mesh", disable=not progress)
    if workers <= 1 or len(jobs) < 2:
        for job in jobs:
            _decompose(job)
            bar.update()
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed
        from concurrent.futures.process import BrokenProcessPool

        # An executor, not multiprocessing.Pool: a worker that dies is reported (BrokenProcessPool) where a Pool
        # starts another and waits for ever.
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = [pool.submit(_decompose, job) for job in jobs]
            try:
                for done in as_completed(futures):
                    done.result()
                    bar.update()
            except BrokenProcessPool:
                raise RuntimeError("decompose_meshes: its worker processes died (killed, out of memory, or "
                                   "started from a script without an `if __name__ == \"__main__\":` guard, "
                                   "which spawned workers re-import)") from None
            finally:  # a mesh that fails (or Ctrl-C) stops the queue: only the running jobs are waited for
                for future in futures:
                    future.cancel()
    bar.close()


def _decompose(job: tuple[str, str, str]) -> None:
    path, cache_dir, mode = job
    collision_obj(load_mesh(Path(path)), Path(cache_dir), mode)


def world_mesh(obj: SceneObject) -> trimesh.Trimesh:
    mesh = load_mesh(obj.mesh)
    mesh.apply_transform(obj.pose)
    return mesh


def prepare_assets(objects: list[SceneObject], cache_dir: Path, collision_mode: str = "auto") -> list[ObjectAsset]:
    """Collision OBJ + URDF for every object (cached by content), with its COM pose in world."""
    return [_prepare(obj, Path(cache_dir), collision_mode) for obj in objects]


def _prepare(obj: SceneObject, cache_dir: Path, collision_mode: str) -> ObjectAsset:
    mesh = load_mesh(obj.mesh)
    solid = mesh if mesh.is_watertight and mesh.volume > 0 else mesh.convex_hull
    mass = float(obj.params.get("mass_kg", np.clip(solid.volume * DENSITY_KG_M3, *MASS_RANGE_KG)))
    com = np.asarray(solid.center_mass, dtype=np.float64)
    inertia = np.asarray(solid.moment_inertia, dtype=np.float64) * (mass / solid.mass)
    obj_path, parts = collision_obj(mesh, cache_dir, collision_mode)
    urdf = _write_urdf(cache_dir / "urdf", obj_path, com, mass, inertia)
    rotation = obj.pose[:3, :3]
    position = rotation @ com + obj.pose[:3, 3]
    quat = Rotation.from_matrix(rotation).as_quat()  # scipy is xyzw, as pybullet
    return ObjectAsset(obj.id, obj.material, obj.category, str(urdf), tuple(map(float, position)),
                       tuple(map(float, quat)), mass, parts)


def _write_urdf(folder: Path, collision: Path, com: np.ndarray, mass: float, inertia: np.ndarray) -> Path:
    """A one-link URDF, principal axes of inertia as the inertial frame; cached by its own text."""
    moments, axes = np.linalg.eigh(inertia)
    if np.linalg.det(axes) < 0:
        axes[:, 0] = -axes[:, 0]
    with warnings.catch_warnings():  # symmetric objects: any rpy of the degenerate axes is right
        warnings.simplefilter("ignore", UserWarning)
        rpy = Rotation.from_matrix(axes).as_euler("xyz")  # URDF rpy = extrinsic x, y, z
    ixx, iyy, izz = (max(float(m), 1e-9) for m in moments)
    text = f"""<?xml version="1.0"?>
<robot name="object">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="{rpy[0]:.9f} {rpy[1]:.9f} {rpy[2]:.9f}"/>
      <mass value="{mass:.9g}"/>
      <inertia ixx="{ixx:.9g}" iyy="{iyy:.9g}" izz="{izz:.9g}" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <collision>
      <origin xyz="{-com[0]:.9f} {-com[1]:.9f} {-com[2]:.9f}" rpy="0 0 0"/>
      <geometry><mesh filename="{collision.resolve()}"/></geometry>
    </collision>
  </link>
</robot>
"""
    path = folder / f"{hashlib.sha256(text.encode()).hexdigest()[:24]}.urdf"
    if not path.is_file():
        folder.mkdir(parents=True, exist_ok=True)
        atomic.write_text(path, text)
    return path


def add_table(client: int) -> int:
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=TABLE_HALF_EXTENTS, physicsClientId=client)
    body = p.createMultiBody(0, shape, basePosition=(0, 0, -TABLE_HALF_EXTENTS[2]), physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=TABLE_FRICTION, physicsClientId=client)
    return body


def load_objects(client: int, assets: list[ObjectAsset], friction: float) -> dict[int, int]:
    """Load every object at its pose with the given lateral friction; returns {instance id: body id}."""
    bodies = {}
    for asset in assets:
        body = p.loadURDF(asset.urdf, asset.position, asset.orientation, flags=p.URDF_USE_INERTIA_FROM_FILE,
                          physicsClientId=client)
        p.changeDynamics(body, -1, lateralFriction=friction, rollingFriction=0.0, spinningFriction=0.0,
                         restitution=0.0, physicsClientId=client)
        bodies[asset.id] = body
    return bodies


def narrowest_top_width(mesh: trimesh.Trimesh, below_top_m: float = 0.03, min_height_m: float = 0.015) -> float:
    """Narrowest horizontal width (metres) of a world-frame mesh at and above the top-down grasp height.

    This is what a parallel jaw closing horizontally near the top must span; used from the true geometry to
    decide whether a target is graspable at all, independently of any depth method.
    """
    top = float(mesh.vertices[:, 2].max())
    level = max(top - below_top_m, min_height_m)
    points = [mesh.vertices[mesh.vertices[:, 2] >= level][:, :2]]
    section = mesh.section(plane_origin=(0, 0, level), plane_normal=(0, 0, 1))
    if section is not None:
        points.append(np.asarray(section.vertices)[:, :2])
    xy = np.concatenate(points)
    angles = np.deg2rad(np.arange(0.0, 180.0, 1.0))
    directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    projected = xy @ directions.T
    return float((projected.max(axis=0) - projected.min(axis=0)).min())
