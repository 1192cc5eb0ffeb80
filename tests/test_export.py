"""ONNX export and the ONNX Runtime backend: same depth as PyTorch at several input sizes, clear errors."""

from __future__ import annotations

import os

import numpy as np
import pytest
import torch

pytest.importorskip("onnxruntime")

from aispo.backends import ONNX_NAME, OnnxNetwork  # noqa: E402
from aispo.checkpoint import CheckpointError, save_model  # noqa: E402
from aispo.config import load_config  # noqa: E402
from aispo.data import open_dataset  # noqa: E402
from aispo.export import export_onnx  # noqa: E402
from aispo.infer import DepthCompleter  # noqa: E402
from aispo.registry import create_model  # noqa: E402


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A tiny model whose head gives centimetre corrections (an untrained one would only echo its fill)."""
    torch.manual_seed(0)
    config = load_config("tiny")
    model = create_model(config.model)
    torch.nn.init.normal_(model.decoder.head[-1].weight, std=0.05)
    torch.nn.init.normal_(model.decoder.confidence_head[-1].weight, std=5.0)  # a confidence that varies
    checkpoint = save_model(tmp_path_factory.mktemp("ckpt"), model, config)
    out = tmp_path_factory.mktemp("onnx")
    export_onnx(checkpoint, out)
    return checkpoint, out


@pytest.mark.parametrize("size", [(240, 320), (240, 432), (320, 240)])
def test_onnx_runtime_gives_the_pytorch_depth_at_any_multiple_of_16(exported, size):
    checkpoint, out = exported
    torch_completer = DepthCompleter.from_pretrained(checkpoint, bf16=False)
    network = OnnxNetwork(out / ONNX_NAME)
    g = torch.Generator().manual_seed(1)
    h, w = size
    raw = 0.4 + 0.6 * torch.rand(1, 1, h, w, generator=g)
    mask = torch.zeros(1, 1, h, w)
    mask[..., h // 4: h // 2, w // 4: w // 2] = 1
    arrays = {"rgb": torch.rand(1, 3, h, w, generator=g).numpy(), "raw_depth": raw.numpy(), "mask": mask.numpy(),
              "fill": (raw * 0.98).numpy()}
    expected = torch_completer.network(arrays)
    got = network(arrays)
    assert list(got) == ["depth", "confidence"] == list(expected)
    assert got["depth"].shape == (1, 1, h, w) and got["depth"].dtype == np.float32
    assert np.abs(expected["depth"] - arrays["fill"]).max() > 0.005  # the head does change the fill (by mm)
    assert np.abs(got["depth"] - expected["depth"]).max() < 1e-4  # 0.1 mm; float32 reassociation only
    assert expected["confidence"].std() > 0.002  # a map, not a constant
    assert np.abs(got["confidence"] - expected["confidence"]).max() < 1e-4


def test_the_export_pools_onto_the_fusion_grid_with_matrix_products_not_index_arithmetic(exported):
    # Adaptive pooling with sizes that need not divide exports as GatherND / Where chains (slow in ONNX Runtime);
    # `fusion.average_pool_to` exports as MatMuls instead. What is left are the encoders' own gathers.
    onnx = pytest.importorskip("onnx")
    _, out = exported
    ops = [node.op_type for node in onnx.load(out / ONNX_NAME, load_external_data=False).graph.node]
    assert "GatherND" not in ops and ops.count("Where") <= 2


def test_the_onnxruntime_backend_completes_a_real_frame_as_pytorch_does(exported, testdata_dir):
    checkpoint, out = exported
    frame = open_dataset(testdata_dir / "cleargrasp-real-d435", format="cleargrasp")[0]
    mask = frame.mask.astype(bool)
    by_torch = DepthCompleter.from_pretrained(checkpoint, bf16=False).complete(frame.rgb, frame.raw_depth, mask)
    by_onnx = DepthCompleter.from_pretrained(out, backend="onnxruntime").complete(frame.rgb, frame.raw_depth, mask)
    assert by_onnx.depth.shape == frame.raw_depth.shape
    assert np.abs(by_onnx.depth - by_torch.depth).max() < 1e-4
    assert by_onnx.confidence.shape == frame.raw_depth.shape
    assert np.abs(by_onnx.confidence - by_torch.confidence).max() < 1e-4


def test_the_optimised_graph_is_cached_once_per_model_file_and_rebuilt_when_broken(exported, tmp_path, monkeypatch):
    _, out = exported
    model = tmp_path / "export" / ONNX_NAME
    model.parent.mkdir()
    model.write_bytes((out / ONNX_NAME).read_bytes())
    monkeypatch.setenv("AISPO_CACHE_DIR", str(tmp_path / "cache"))
    g = torch.Generator().manual_seed(2)
    raw = 0.4 + 0.6 * torch.rand(1, 1, 64, 96, generator=g)
    arrays = {"rgb": torch.rand(1, 3, 64, 96, generator=g).numpy(), "raw_depth": raw.numpy(),
              "mask": (raw > 0.7).float().numpy(), "fill": (raw * 0.98).numpy()}
    expected = OnnxNetwork(model, cache=False)(arrays)["depth"]
    folder = tmp_path / "cache" / "onnxruntime"
    assert not folder.exists()  # cache=False writes nothing

    built = OnnxNetwork(model)
    entries = sorted(folder.iterdir())
    assert [p.suffix for p in entries] == [".onnx"]  # one whole file, no .partial left behind
    loaded = OnnxNetwork(model)
    assert sorted(folder.iterdir()) == entries  # the second session read it, built nothing
    for network in (built, loaded):
        np.testing.assert_allclose(network(arrays)["depth"], expected, atol=1e-5)

    entries[0].write_bytes(entries[0].read_bytes()[:2000])  # a truncated entry is deleted and rebuilt
    np.testing.assert_allclose(OnnxNetwork(model)(arrays)["depth"], expected, atol=1e-5)
    assert entries[0].stat().st_size > 100_000

    os.utime(model, ns=(1, 1))  # another model file under the same name: its own entry
    OnnxNetwork(model)
    assert len(list(folder.iterdir())) == 2

    blocker = tmp_path / "not-a-folder"
    blocker.write_text("")
    monkeypatch.setenv("AISPO_CACHE_DIR", str(blocker))  # a cache that cannot be made: run uncached
    np.testing.assert_allclose(OnnxNetwork(model)(arrays)["depth"], expected, atol=1e-5)


def test_missing_corrupt_or_misused_onnx_models_are_clear_errors(exported, tmp_path):
    checkpoint, out = exported
    with pytest.raises(CheckpointError, match="no model.onnx; export one with `aispo export"):
        DepthCompleter.from_pretrained(checkpoint, backend="onnxruntime")
    (tmp_path / "config.json").write_bytes((out / "config.json").read_bytes())
    (tmp_path / ONNX_NAME).write_bytes((out / ONNX_NAME).read_bytes()[:5000])
    with pytest.raises(CheckpointError, match="not a loadable ONNX model"):
        DepthCompleter.from_pretrained(tmp_path, backend="onnxruntime")
    with pytest.raises(ValueError, match="backend: expected one of"):
        DepthCompleter.from_pretrained(out, backend="tensorrt")
    with pytest.raises(ValueError, match=r"needs the input\(s\) \['fill'\]"):
        OnnxNetwork(out / ONNX_NAME)({"rgb": np.zeros((1, 3, 32, 32), np.float32),
                                      "raw_depth": np.ones((1, 1, 32, 32), np.float32),
                                      "mask": np.zeros((1, 1, 32, 32), np.float32)})


def test_the_onnxruntime_path_does_not_import_torch(exported, testdata_dir):
    """What makes its start-up fast: PyTorch and timm stay unimported from the command line to the depth."""
    import subprocess
    import sys

    _, out = exported
    frame = testdata_dir / "cleargrasp-real-d435"
    code = ("import sys; from aispo.data import open_dataset; from aispo.infer import DepthCompleter; "
            f"f = open_dataset({str(frame)!r}, format='cleargrasp')[0]; "
            f"c = DepthCompleter.from_pretrained({str(out)!r}, backend='onnxruntime'); "
            "c.complete(f.rgb, f.raw_depth, f.mask); "
            "print(sorted(m for m in ('torch', 'timm', 'torchvision') if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]"


def test_the_segmenter_exports_and_predicts_the_same_mask_on_onnx_runtime(tmp_path, testdata_dir):
    from aispo.segment import MaskPredictor

    torch.manual_seed(0)
    config = load_config("segmenter")
    model = create_model(config.model)
    frame = open_dataset(testdata_dir / "cleargrasp-real-d435", format="cleargrasp")[1]
    torch.nn.init.normal_(model.head.weight, std=0.5)
    with torch.no_grad():  # centre the logits on this frame: a mask with edges to match
        rgb = torch.from_numpy(frame.rgb[::3, ::4].copy()).permute(2, 0, 1)[None].float() / 255
        raw = torch.from_numpy(frame.raw_depth[::3, ::4].copy())[None, None]
        logits = model.eval()(rgb[..., :240, :320], raw[..., :240, :320])
        model.head.bias -= logits.flatten(2).median(dim=2).values[0]
    folder = save_model(tmp_path / "seg", model, config, kind="segmenter")
    export_onnx(folder, folder)  # next to the weights: one folder serves both backends
    by_torch = MaskPredictor.from_pretrained(folder).predict(frame.rgb, frame.raw_depth)
    by_onnx = MaskPredictor.from_pretrained(folder, backend="onnxruntime").predict(frame.rgb, frame.raw_depth)
    assert 0.01 < by_torch.mask.mean() < 0.99
    assert np.abs(by_onnx.transparent - by_torch.transparent).max() < 0.02  # bf16 torch against float32 ONNX
    assert (by_onnx.mask != by_torch.mask).mean() < 0.005


def test_backend_auto_takes_onnx_runtime_on_the_cpu_for_an_exported_model(exported):
    from aispo.cli.options import resolve_backend

    checkpoint, out = exported
    assert resolve_backend("auto", out) == "onnxruntime"
    assert resolve_backend("auto", out, "cuda") == "torch"  # ONNX Runtime runs on the CPU here
    assert resolve_backend("auto", checkpoint) == "torch"  # no model.onnx there
    assert resolve_backend("torch", out) == "torch"


def test_the_bundled_onnx_files_are_exports_of_the_bundled_weights(testdata_dir):
    """`aispo complete` runs the bundled model.onnx by default; a re-trained model.safetensors without a fresh
    export would silently run the old network."""
    from aispo.bundled import bundled
    from aispo.segment import MaskPredictor

    frame = open_dataset(testdata_dir / "cleargrasp-real-d435", format="cleargrasp")[0]
    mask = frame.mask.astype(bool)
    folder = bundled("aispo-tiny-synth")
    by_torch = DepthCompleter.from_pretrained(folder, bf16=False, segmenter=None).complete(frame.rgb, frame.raw_depth,
                                                                                           mask)
    by_onnx = DepthCompleter.from_pretrained(folder, backend="onnxruntime", segmenter=None).complete(
        frame.rgb, frame.raw_depth, mask)
    assert np.abs(by_onnx.depth - by_torch.depth).max() < 1e-4  # 0.1 mm (measured 1e-6 m)
    assert np.abs(by_onnx.confidence - by_torch.confidence).max() < 1e-4

    folder = bundled("segmenter-tiny-synth")
    by_torch = MaskPredictor.from_pretrained(folder).predict(frame.rgb, frame.raw_depth)
    by_onnx = MaskPredictor.from_pretrained(folder, backend="onnxruntime").predict(frame.rgb, frame.raw_depth)
    assert np.abs(by_onnx.transparent - by_torch.transparent).max() < 1e-3  # measured 7e-5
    assert (by_onnx.mask != by_torch.mask).mean() < 1e-4


def test_aispo_export_names_the_bundled_models_when_the_checkpoint_is_none_of_them(tmp_path, capsys):
    from aispo.cli import main

    assert main(["export", "--checkpoint", "aispo-huge-synth", "--out", str(tmp_path / "onnx")]) == 2
    err = capsys.readouterr().err
    assert "checkpoint folder not found: aispo-huge-synth (nor is it the name of a bundled model:" in err, err
    assert not (tmp_path / "onnx").exists()
