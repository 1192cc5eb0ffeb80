"""`aispo eval` on the real ClearGrasp frames: the numbers are the per-image metrics, averaged."""

from __future__ import annotations

import json

import pytest
import torch

import aispo
from aispo.baselines import inpaint_depth
from aispo.checkpoint import save_model
from aispo.cli import main as cli
from aispo.config import load_config
from aispo.data import open_dataset
from aispo.metrics import frame_metrics, mean_over_images, silhouette_errors


@pytest.fixture()
def real(testdata_dir):
    return testdata_dir / "cleargrasp-real-d435"


@pytest.mark.parametrize("method", ["raw", "inpaint"])
def test_eval_json_matches_per_image_metrics(real, tmp_path, method):
    out = tmp_path / "r.json"
    assert cli(["eval", "--data", f"cleargrasp:{real}", "--method", method, "--protocol", "cleargrasp",
                "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert result["protocol"] == "cleargrasp" and result["method"] == method and result["n_images"] == 2
    frames = open_dataset(real, format="cleargrasp")
    depth = [f.raw_depth if method == "raw" else inpaint_depth(f.raw_depth, f.mask) for f in frames]
    expected = mean_over_images([frame_metrics(d, f.gt_depth, f.mask, "cleargrasp")["object"]
                                 for d, f in zip(depth, frames)])
    assert set(result["object"]) == {"rmse", "mae", "rel", "delta_105", "delta_110", "delta_125"}
    for key, value in expected.items():
        assert result["object"][key] == pytest.approx(value)
    assert result["all"]["mae"] < result["object"]["mae"]  # the background is measured well, glass is not
    outlines = [silhouette_errors(d, f.gt_depth, f.mask, min_depth=1e-3) for d, f in zip(depth, frames)]
    assert result["silhouette"]["n_images"] == 2
    for key in ("bleed", "erosion"):
        assert result["silhouette"][key] == pytest.approx(sum(o[key] for o in outlines) / 2)
    assert result["silhouette"]["erosion"] > 0  # neither raw depth nor inpainting finds the glass's rim


def test_inpainting_beats_raw_on_real_glass(real, tmp_path):
    scores = {}
    for method in ("raw", "inpaint", "inpaint-near"):
        cli(["eval", "--data", f"cleargrasp:{real}", "--method", method, "--protocol", "cleargrasp",
             "--json", str(tmp_path / f"{method}.json")])
        scores[method] = json.loads((tmp_path / f"{method}.json").read_text())["object"]
    assert scores["inpaint"]["mae"] < scores["raw"]["mae"]
    # Filled from the table the bottles stand on, not the far table seen past their tops.
    assert scores["inpaint-near"]["mae"] < scores["inpaint"]["mae"]
    assert scores["inpaint-near"]["delta_105"] > scores["inpaint"]["delta_105"]


def test_eval_of_a_learned_checkpoint_prints_the_table(real, tmp_path, capsys):
    torch.manual_seed(0)
    save_model(tmp_path / "ck", aispo.create_model("tiny"), load_config("tiny"))
    cli(["eval", "--data", f"cleargrasp:{real}", "--method", "aispo", "--checkpoint", str(tmp_path / "ck"),
         "--protocol", "transcg", "--limit", "1"])
    text = capsys.readouterr().out
    assert "protocol 'transcg'" in text and "| aispo | 1 |" in text and "δ1.05" in text
    assert "object outlines (frame resolution" in text and "erosion" in text


@pytest.mark.parametrize(("args", "message"), [
    (["--method", "magic", "--protocol", "cleargrasp"], "unknown depth method 'magic'"),
    (["--method", "raw", "--protocol", "kitti"], "unknown metric protocol 'kitti'"),
])
def test_bad_arguments(real, args, message, capsys):
    assert cli(["eval", "--data", f"cleargrasp:{real}", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("aispo eval: error: ") and message in err and "Traceback" not in err


def test_bad_data_spec(capsys):
    assert cli(["eval", "--data", "tests/testdata", "--protocol", "native"]) == 2
    assert "FORMAT:PATH" in capsys.readouterr().err
    with pytest.raises(ValueError, match="FORMAT:PATH"):  # --debug: the exception itself
        cli(["eval", "--debug", "--data", "tests/testdata", "--protocol", "native"])
