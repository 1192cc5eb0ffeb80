"""The PyTorch backend's compiled path: the same function as the eager one, and refused where it cannot run."""

import numpy as np
import pytest
import torch

import aispo
from aispo.backends import TorchNetwork
from aispo.checkpoint import save_model
from aispo.config import load_config
from aispo.infer import DepthCompleter


def test_a_compiled_network_gives_the_eager_outputs():
    """torch.compile on the segmenter (the smallest network: ~15 s of compiling on 2 cores; the tiny depth model
    takes a minute or more, `benchmarks/latency.py --compile tiny`)."""
    torch.manual_seed(0)
    model = aispo.create_model("segmenter")
    rng = np.random.default_rng(0)
    arrays = {"rgb": rng.standard_normal((1, 3, 64, 96)).astype(np.float32),
              "raw_depth": rng.uniform(0.3, 1.2, (1, 1, 64, 96)).astype(np.float32)}
    eager = TorchNetwork(model)(arrays)
    compiled_network = TorchNetwork(model, compile=True)
    assert compiled_network.forward is not model.inference
    compiled = compiled_network(arrays)
    assert set(compiled) == set(eager) == {"logits"}
    assert compiled["logits"].shape == (1, 2, 64, 96)
    np.testing.assert_allclose(compiled["logits"], eager["logits"], atol=1e-5)
    assert np.abs(eager["logits"]).max() > 1e-3  # not a trivially equal pair of zeros


def test_compile_is_refused_on_onnxruntime(tmp_path):
    folder = tmp_path / "tiny"
    save_model(folder, aispo.create_model("tiny"), load_config("tiny"))
    with pytest.raises(ValueError, match="compile=True is for the torch backend"):
        DepthCompleter.from_pretrained(folder, backend="onnxruntime", segmenter=None, compile=True)
