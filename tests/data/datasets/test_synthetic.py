"""The loader of our own engine's output: the DREDS layout plus NNNN_frame.json."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from aispo.data import open_dataset
from aispo.data.io import FileFormatError

from ..layouts import SYNTH_K, write_synthetic_frame


def test_synthetic_reads_json_K_materials_poses_and_ir(tmp_path):
    expected = write_synthetic_frame(tmp_path, "train")
    write_synthetic_frame(tmp_path, "test", scene_id="00001")
    data = open_dataset(tmp_path, "synthetic", split="train", load_ir=True)
    assert len(data) == 1
    frame = data[0]
    np.testing.assert_array_equal(frame.raw_depth, expected["raw"])
    np.testing.assert_array_equal(frame.gt_depth, expected["gt"])
    np.testing.assert_array_equal(frame.instances, expected["instances"])
    np.testing.assert_array_equal(frame.mask, expected["mask"])
    np.testing.assert_array_equal(frame.K, SYNTH_K)  # from the JSON, not the DREDS default
    assert frame.material == {1: "transparent", 2: "diffuse", 3: "specular"}
    assert frame.category == {1: "cup", 2: "box", 3: "can"}
    assert frame.extra["camera_pose"].shape == (4, 4) and frame.extra["camera_pose"][2, 3] == 0.6
    assert frame.extra["object_poses"][3][0, 3] == pytest.approx(0.03)
    assert Path(frame.extra["meshes"][1]).is_file()
    assert frame.extra["family"][1] == "glassware" and frame.extra["params"][2] == {"height": 0.2}
    assert frame.extra["baseline_m"] == 0.05 and frame.extra["seed"] == 7 and frame.extra["split"] == "train"
    assert int(frame.extra["ir_left"][0, 0]) == 40 and int(frame.extra["ir_right"][0, 0]) == 90


def test_synthetic_errors_name_the_file(tmp_path):
    expected = write_synthetic_frame(tmp_path, "train", with_ir=False)
    folder, path = expected["folder"], expected["folder"] / "0000_frame.json"
    meta = expected["json"]
    data = open_dataset(tmp_path, "synthetic", split="train")
    assert "ir_left" not in data[0].extra

    path.write_text(json.dumps({**meta, "format": "dreds"}))
    with pytest.raises(FileFormatError, match="0000_frame.json.*aispo-synth"):
        data[0]
    path.write_text(json.dumps({**meta, "resolution": [9, 16]}))
    with pytest.raises(FileFormatError, match="0000_frame.json: resolution"):
        data[0]
    path.write_text(json.dumps({**meta, "split": "test"}))
    with pytest.raises(FileFormatError, match="split 'test'"):
        data[0]
    wrong = json.loads(json.dumps(meta))
    wrong["instances"][1]["material"] = "transparent"  # meta.txt says diffuse
    path.write_text(json.dumps(wrong))
    with pytest.raises(FileFormatError, match="instance 2 is 'transparent'.*0000_meta.txt"):
        data[0]
    path.write_text("{not json")
    with pytest.raises(FileFormatError, match="0000_frame.json: not valid JSON"):
        data[0]
    path.unlink()
    with pytest.raises(FileNotFoundError, match="0000_frame.json"):
        open_dataset(tmp_path, "synthetic", split="train")
    (folder / "0000_color.png").write_bytes((folder / "0000_color.png").read_bytes()[:60])  # truncated PNG
    path.write_text(json.dumps(meta))
    with pytest.raises(FileFormatError, match="0000_color.png"):
        open_dataset(tmp_path, "synthetic", split="train")[0]
