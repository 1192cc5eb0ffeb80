"""`aispo serve` runs the model as `aispo complete` does: the same backend choice and flip averaging."""

import torch

import aispo
from aispo.backends import TorchNetwork
from aispo.checkpoint import save_model
from aispo.cli import build_parser
from aispo.cli.options import open_completer, segmenter_option
from aispo.config import load_config


def test_serve_opens_the_completer_that_complete_opens(tmp_path):
    torch.manual_seed(0)
    folder = save_model(tmp_path / "tiny", aispo.create_model("tiny"), load_config("tiny"))
    parser = build_parser()
    for command in ("serve", "complete"):
        extra = ["--rgb", "a.png", "--depth", "b.png", "--out", str(tmp_path / "o")] if command == "complete" else []
        args = parser.parse_args([command, "--checkpoint", str(folder), "--segmenter", "none", *extra])
        completer, checkpoint = open_completer(args, segmenter_option(args))
        assert completer.flip_average and completer.support_plane and completer.segmenter is None
        assert checkpoint == str(folder)
        assert isinstance(completer.network, TorchNetwork)  # no model.onnx yet: auto is PyTorch
    args = parser.parse_args(["serve", "--checkpoint", str(folder), "--segmenter", "none", "--no-flip-average"])
    assert not open_completer(args, None)[0].flip_average
    live = parser.parse_args(["live", "--checkpoint", str(folder), "--segmenter", "none", "--out", str(tmp_path)])
    assert not open_completer(live, None)[0].support_plane  # a stream keeps its frame rate
    # (auto -> ONNX Runtime for a folder with model.onnx: tests/test_export.py, without a second minute of export)
