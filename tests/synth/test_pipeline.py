"""A real render of two small frames through the whole pipeline, read back from disk."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from aispo.data import io, open_dataset
from aispo.data.datasets.dreds import read_instance_ids, read_meta
from aispo.synth import writer

from .conftest import TINY


def _frames(run):
    return sorted((run / "train").glob("*/0000_frame.json"))


def test_files_of_every_frame_exist_and_read_back(tiny_run):
    frames = _frames(tiny_run)
    assert len(frames) == 2
    for js in frames:
        folder = js.parent
        rgb = io.read_rgb(folder / "0000_color.png")
        raw = io.read_depth(folder / "0000_simDepthImage.exr")
        gt = io.read_depth(folder / "0000_depth_120.exr")
        assert rgb.shape == (64, 64, 3) and rgb.dtype == np.uint8
        assert raw.shape == gt.shape == (64, 64) and raw.dtype == gt.dtype == np.float32
        assert rgb.std() > 3  # a rendered image, not a constant
        assert 0.2 < np.median(gt[gt > 0]) < 3.0  # metres
        assert 0.5 < (raw > 0).mean() <= 1.0  # the stereo matcher found most of the table
        record = json.loads(js.read_text())
        assert record["format"] == "aispo-synth" and record["version"] == 1
        assert record["resolution"] == [64, 64] and record["split"] == "train"
        assert np.asarray(record["K"]).shape == (3, 3) and np.asarray(record["camera_pose"]).shape == (4, 4)
        assert record["baseline_m"] == 0.05
        ids = read_instance_ids(folder / "0000_mask.exr")
        meta = {row.inst_id: row for row in read_meta(folder / "0000_meta.txt")}
        assert {inst["id"] for inst in record["instances"]} == set(meta)
        for inst in record["instances"]:
            code = {"diffuse": 1, "transparent": 2, "specular": 3}[inst["material"]]
            assert meta[inst["id"]].material == code
            assert (folder / inst["mesh"]).is_file() and inst["mesh"].startswith("meshes/")  # one set per scene
        assert set(np.unique(ids)) <= set(meta) | {255}
        ir = io.read_image(folder / "0000_ir_l.png")
        assert ir.shape[:2] == tuple(record["ir"]["size"]) and ir.dtype == np.uint8
        assert not list(folder.glob(".partial-*")) and not list(folder.rglob("*.part.*"))


def test_synthetic_loader_reads_the_frames(tiny_run):
    dataset = open_dataset(tiny_run, format="synthetic", split="train")
    assert len(dataset) == 2
    frame = dataset[0].validate()
    assert frame.rgb.shape == (64, 64, 3)
    assert set(frame.material.values()) <= {"transparent", "specular", "diffuse"}
    assert frame.mask.any()  # every scene has at least one glass object
    assert frame.extra["baseline_m"] == 0.05


def test_saved_mesh_and_pose_reproduce_the_ground_truth(tiny_run):
    """Ray-cast the saved OBJ meshes at their poses: the depth matches the renderer's GT on object pixels."""
    js = _frames(tiny_run)[0]
    record = json.loads(js.read_text())
    gt = io.read_depth(js.parent / "0000_depth_120.exr")
    ids = read_instance_ids(js.parent / "0000_mask.exr")
    parts = []
    for inst in record["instances"]:
        v, f = writer.read_obj(js.parent / inst["mesh"])
        mesh = trimesh.Trimesh(v, f, process=False)
        assert mesh.is_watertight and mesh.volume > 0
        mesh.apply_transform(np.asarray(inst["pose"]))
        parts.append(mesh)
    scene = trimesh.util.concatenate(parts)
    K, pose = np.asarray(record["K"]), np.asarray(record["camera_pose"])
    v, u = np.nonzero((ids > 0) & (ids < 255))
    local = np.stack([(u + 0.5 - K[0, 2]) / K[0, 0], (v + 0.5 - K[1, 2]) / K[1, 1], np.ones(len(u))], 1)
    local /= np.linalg.norm(local, axis=1, keepdims=True)
    origins = np.repeat(pose[None, :3, 3], len(u), 0)
    locations, index, _ = scene.ray.intersects_location(origins, local @ pose[:3, :3].T, multiple_hits=True)
    depth = np.full(len(u), np.inf)
    z = (locations - origins[index]) @ pose[:3, 2]
    np.minimum.at(depth, index, z)
    hit = np.isfinite(depth)
    assert hit.mean() > 0.95
    assert np.abs(depth[hit] - gt[v, u][hit]).max() < 1e-4


def test_run_settings_are_recorded_and_a_different_resume_is_refused(tiny_run):
    import dataclasses

    from aispo.synth.generate import generate

    other = dataclasses.replace(TINY, seed=TINY.seed + 1)
    with pytest.raises(ValueError, match="other settings.*seed"):
        generate(tiny_run, 2, other, show_progress=False)
    assert generate(tiny_run, 2, TINY, show_progress=False) == 0  # all complete: nothing to do


def test_a_run_recorded_before_the_scene_recipe_existed_still_resumes(tiny_run):
    """A run file from before recipes, denoiser quality and SGBM mode were recorded: it was a tabletop run
    with the high-quality denoiser and full SGBM, and resumes as one."""
    import dataclasses
    import json

    from aispo.synth.generate import RUN_FILE, generate

    run_file = tiny_run / TINY.split / RUN_FILE
    recorded = json.loads(run_file.read_text())
    old = {k: v for k, v in recorded.items() if k not in ("scenes", "recipe", "denoise")}
    old["stereo"] = {k: v for k, v in old["stereo"].items() if k != "sgbm_mode"}
    run_file.write_text(json.dumps(old))
    try:
        legacy = dataclasses.replace(TINY, scenes="tabletop", denoise="high",
                                     stereo=dataclasses.replace(TINY.stereo, sgbm_mode="sgbm"))
        assert generate(tiny_run, 2, legacy, show_progress=False) == 0
        with pytest.raises(ValueError, match="other settings.*scenes"):
            generate(tiny_run, 2, dataclasses.replace(TINY, scenes="grasp"), show_progress=False)
    finally:
        run_file.write_text(json.dumps(recorded))


def test_a_run_recorded_before_a_recipe_field_existed_still_resumes(tiny_run):
    """Recipe fields added later (thin plastics, neck finishes, dark objects, clear and hazy glass: every field with
    a default) take their defaults in an older run's record."""
    import json

    from aispo.synth.generate import RECIPE_DEFAULTS, RUN_FILE, generate

    run_file = tiny_run / TINY.split / RUN_FILE
    recorded = json.loads(run_file.read_text())
    # Fields at their default are what a record from before they existed lacks.
    at_default = {k for k, v in recorded["recipe"].items() if RECIPE_DEFAULTS.get(k, object()) == v}
    assert {"thin_plastic_p", "neck_finish", "clear_glass_p", "glass_haze"} <= at_default
    old = {**recorded, "recipe": {k: v for k, v in recorded["recipe"].items() if k not in at_default}}
    old["stereo"] = {k: v for k, v in old["stereo"].items() if k != "thin_plastic_scatter"}
    run_file.write_text(json.dumps(old))
    try:
        assert generate(tiny_run, 2, TINY, show_progress=False) == 0
    finally:
        run_file.write_text(json.dumps(recorded))


def test_shards_build_the_same_frames_and_merge_checks_them(tmp_path):
    """Two shards into one folder = the unsharded run, frame for frame; --merge names a missing shard."""
    import dataclasses
    import json

    from aispo.synth.generate import MANIFEST, Shard, generate, merge

    settings = dataclasses.replace(TINY, size=(48, 48), views=2, save_ir=False)
    n = 6  # 3 scenes of 2 views
    sharded, whole = tmp_path / "sharded", tmp_path / "whole"
    assert generate(sharded, n, settings, show_progress=False, shard=Shard.parse("1/2")) == 2  # scene 1
    with pytest.raises(ValueError, match=r"shard\(s\) 0/2 of 2 have not finished"):
        merge(sharded, n, settings, 2)
    assert generate(sharded, n, settings, show_progress=False, shard=Shard(0, 2)) == 4  # scenes 0 and 2
    manifest = json.loads(merge(sharded, n, settings, 2).read_text())
    assert manifest["frames"] == ["00000/0000", "00000/0001", "00001/0000", "00001/0001", "00002/0000",
                                  "00002/0001"] and (sharded / settings.split / MANIFEST).is_file()
    generate(whole, n, settings, show_progress=False)
    for js in sorted((whole / settings.split).glob("*/*_frame.json")):
        assert js.read_text() == (sharded / js.relative_to(whole)).read_text()
    with pytest.raises(ValueError, match="expected 0 <= I < N"):
        Shard.parse("2/2")
    with pytest.raises(ValueError, match="I/N"):
        Shard.parse("half")
