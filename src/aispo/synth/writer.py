"""Frame files in the DREDS layout plus a JSON per frame, written so that a frame is complete iff its JSON
exists.

    OUT/<split>/<5-digit scene id>/NNNN_color.png            8-bit RGB
                                   NNNN_simDepthImage.exr    raw sensor depth, float32 m, 0 = missing
                                   NNNN_depth_120.exr        ground-truth depth, float32 m
                                   NNNN_mask.exr             R = instance id / 255, background (table) 1.0
                                   NNNN_meta.txt             "inst_id class_label material" per instance
                                   meshes/instXX.obj         object meshes (object frame, metres), once per scene
                                   NNNN_ir_l.png, _ir_r.png  optional IR pair (8-bit, padded, see JSON)
                                   NNNN_frame.json           intrinsics, poses, instances (written last)

Every file first goes to `<scene>/.partial-NNNN/` under a name no loader matches (`NNNN_color.part.png`),
then is renamed into place, the JSON last (`atomic.file_group`). The scene's meshes are one group of their own,
written with the scene's first frame (every view shares them; frames of earlier versions have `NNNN_meshes/`,
and a frame's JSON names its meshes either way).
A crash leaves at most a `.partial-*` folder and some renamed files of a frame without JSON; the next run
deletes the folder and rewrites that frame.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from aispo.data import io
from aispo.data.datasets.dreds import write_instance_mask

from .. import atomic
from . import materials, meshes, objects
from .frame import FrameData
from .scene import Scene

FORMAT = "aispo-synth"
VERSION = 1
MESH_DIR = "meshes"  # the scene's object meshes, shared by its views


def scene_dir(out: Path, split: str, scene_id: int) -> Path:
    return Path(out) / split / f"{scene_id:05d}"


def frame_json(out: Path, split: str, scene_id: int, view: int) -> Path:
    return scene_dir(out, split, scene_id) / f"{view:04d}_frame.json"


def is_complete(out: Path, split: str, scene_id: int, view: int) -> bool:
    return frame_json(out, split, scene_id, view).is_file()


def write_frame(out: Path, split: str, scene_id: int, frame: FrameData, slot_params: dict[int, dict],
                save_ir: bool, generator: dict[str, Any]) -> Path:
    """Write all files of `frame`; returns the path of its JSON. slot_params: instance id -> baked values
    of the renderer slot it used (IOR, metal)."""
    folder = scene_dir(out, split, scene_id)
    prefix = f"{frame.view:04d}"
    json_name = f"{prefix}_frame.json"
    write_scene_meshes(folder, frame.scene)
    with atomic.file_group(folder, f".partial-{prefix}", last=json_name) as stage:
        io.write_rgb(stage(f"{prefix}_color.png"), frame.rgb)
        io.write_depth(stage(f"{prefix}_simDepthImage.exr"), frame.raw_depth)
        io.write_depth(stage(f"{prefix}_depth_120.exr"), frame.gt_depth)
        write_instance_mask(stage(f"{prefix}_mask.exr"), frame.instances)
        stage(f"{prefix}_meta.txt").write_text(meta_lines(frame))
        if save_ir:
            io.write_image(stage(f"{prefix}_ir_l.png"), frame.ir_left)
            io.write_image(stage(f"{prefix}_ir_r.png"), frame.ir_right)
        record = frame_record(frame, split, slot_params, save_ir, generator)
        stage(json_name).write_text(json.dumps(record, indent=1))
    return folder / f"{prefix}_frame.json"


def write_scene_meshes(folder: Path, scene: Scene) -> None:
    """`folder/meshes/instXX.obj` for every object of `scene`, unless a complete set is there already.

    Once per scene, not per view: every view wrote its own copy before (a quarter of the mesh files at four views
    a scene, ~8 % of a data set's bytes less). The folder appears whole (renamed into place) or not at all.
    """
    if (folder / MESH_DIR).is_dir():
        return
    with atomic.file_group(folder, f".partial-{MESH_DIR}", last=MESH_DIR) as stage:
        mesh_dir = stage(MESH_DIR)
        mesh_dir.mkdir()
        for inst in scene.instances:
            write_obj(mesh_dir / mesh_name(inst.id), *meshes.merge_duplicates(inst.shape.vertices, inst.shape.faces))


def mesh_name(inst_id: int) -> str:
    return f"inst{inst_id:02d}.obj"


def frame_record(frame: FrameData, split: str, slot_params: dict[int, dict], save_ir: bool,
                 generator: dict[str, Any]) -> dict[str, Any]:
    """The frame's JSON: what the DREDS files cannot hold."""
    camera = frame.scene.cameras[frame.view]
    prefix = f"{frame.view:04d}"
    instances = []
    for inst in frame.scene.instances:
        params = dict(inst.shape.params)
        params.update(slot_params.get(inst.id, {}))
        params.update({k: v for k, v in inst.appearance.items() if k != "texture"})
        instances.append({
            "id": inst.id, "material": inst.material, "category": inst.shape.category,
            "family": inst.shape.family, "dreds_class": objects.DREDS_CLASS.get(inst.shape.category, 0),
            "mesh": f"{MESH_DIR}/{mesh_name(inst.id)}", "pose": inst.pose.tolist(), "params": params,
        })
    record: dict[str, Any] = {
        "format": FORMAT, "version": VERSION, "K": camera.K.tolist(), "resolution": list(camera.size),
        "camera_pose": camera.pose.tolist(), "baseline_m": generator["stereo"]["baseline_m"],
        "seed": int(frame.seed), "split": split, "scene_seed": int(frame.scene.seed), "view": frame.view,
        "instances": instances, "generator": generator, "glass_scatter": round(frame.glass_scatter, 4),
    }
    if frame.thin_plastic_scatter is not None:
        record["thin_plastic_scatter"] = round(frame.thin_plastic_scatter, 4)
    if frame.neck_scatter is not None:
        record["neck_scatter"] = round(frame.neck_scatter, 4)
    if save_ir:
        record["ir"] = {"left": f"{prefix}_ir_l.png", "right": f"{prefix}_ir_r.png", "K": frame.rig.K.tolist(),
                        "size": list(frame.rig.size), "invalid_left_columns": frame.rig.pad,
                        "right_pose": frame.rig.right_pose.tolist(),
                        "projector_pose": frame.rig.projector_pose.tolist()}
    return record


def meta_lines(frame: FrameData) -> str:
    """DREDS short-form meta: "inst_id class_label material" (material 1 diffuse, 2 transparent, 3 specular)."""
    lines = [f"{inst.id} {objects.DREDS_CLASS.get(inst.shape.category, 0)} "
             f"{materials.DREDS_MATERIAL_CODE[inst.material]}" for inst in frame.scene.instances]
    return "\n".join(lines) + "\n"


def write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    """A Wavefront OBJ with float32-exact coordinates (%.9g round-trips float32), 1-based faces."""
    lines = ["# aispo synthetic object, object frame, metres"]
    lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in vertices.astype(np.float32).tolist()]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces.tolist()]
    _write_text(path, "\n".join(lines) + "\n")


def read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) float32 and faces (F, 3) int32 of an OBJ written by `write_obj`."""
    vertices, faces = [], []
    for line in Path(path).read_text().splitlines():
        if line.startswith("v "):
            vertices.append([float(t) for t in line.split()[1:4]])
        elif line.startswith("f "):
            faces.append([int(t.split("/")[0]) - 1 for t in line.split()[1:4]])
    return np.asarray(vertices, np.float32), np.asarray(faces, np.int32)


def _write_text(path: Path, text: str) -> None:
    atomic.write_text(path, text)


def clean_incomplete(folder: Path) -> None:
    """Remove `.partial-*` folders left by an interrupted run in one scene folder."""
    if folder.is_dir():
        for partial in folder.glob(".partial-*"):
            shutil.rmtree(partial, ignore_errors=True)
