"""The training loop: both stages learn, frozen parts stay bit-identical, DDP equals one process, a SIGKILL'd
run resumes to the same weights, and bad set-ups fail with clear messages."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from aispo.checkpoint import CheckpointError, load_model, load_tensors
from aispo.cli import main
from aispo.config import ConfigError, load_config
from aispo.data.io import read_depth, write_depth
from aispo.train import Trainer, TrainingError, TrainOptions
from aispo.train.engine import build_stage_model, snapshot, train_transform
from aispo.train.state import latest_checkpoint
from tests.data.layouts import write_synthetic_frame
from tests.data.test_transforms import tilted_plane_frame

MICRO = str(Path(__file__).with_name("micro.yaml"))
REPO = Path(__file__).resolve().parents[2]


def _frame(root: Path, split: str, i: int) -> None:
    """The loader tests' three-box frame, with sloped surfaces (flat objects have no affine-invariant shape)."""
    written = write_synthetic_frame(root, split, scene_id=f"{i:05d}", with_ir=False)
    folder = written["folder"]
    gt = read_depth(folder / "0000_depth_120.exr")
    rows, cols = np.mgrid[0:gt.shape[0], 0:gt.shape[1]]
    slope = 0.002 * (1 + i % 3) * cols + 0.001 * rows
    write_depth(folder / "0000_depth_120.exr", np.where(gt > 0, gt + slope, 0).astype(np.float32))


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("synth")
    for i in range(8):
        _frame(root, "train", i)
    for i in range(2):
        _frame(root, "val", 100 + i)
    return root


def _opts(stage, data, out, **kw) -> TrainOptions:
    base = {"stage": stage, "config": MICRO, "data": f"synthetic:{data}", "out": out, "device": "cpu", "amp": "off",
                "workers": 0, "checkpoint_every": 2, "max_val_frames": 2}
    base.update(kw)
    return TrainOptions(**base)


def _losses(run: Path) -> list[float]:
    return [json.loads(line)["train_loss"] for line in (run / "log.jsonl").read_text().splitlines()]


@pytest.fixture(scope="module")
def prior_run(dataset, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("runs") / "prior"
    Trainer(_opts("prior", dataset, out, epochs=6, lr=2e-3)).fit()
    return out


def test_stage1_lowers_the_loss_and_writes_a_run_folder(prior_run):
    losses = _losses(prior_run)
    assert len(losses) == 6 and losses[-1] < losses[0]
    info = json.loads((prior_run / "run.json").read_text())
    assert info["stage"] == "prior" and info["data"].startswith("synthetic:") and info["commit"]
    assert (prior_run / "config.yaml").is_file() and any((prior_run / "tb").iterdir())
    model, _ = load_model(prior_run / "model", kind="shape_prior")
    assert sum(p.numel() for p in model.parameters()) > 0


def test_stage2_learns_with_the_prior_frozen(dataset, prior_run, tmp_path):
    out = tmp_path / "completion"
    result = Trainer(_opts("completion", dataset, out, prior=prior_run, epochs=6, lr=2e-3)).fit()
    losses = _losses(out)
    assert losses[-1] < losses[0]
    assert result["history"][-1]["val"]["object"]["mae"] > 0  # validation ran with real metrics
    prior = load_tensors(prior_run / "model" / "model.safetensors")
    final = load_tensors(out / "model" / "model.safetensors")
    shape_keys = [k for k in final if k.startswith("shape_encoder.")]
    assert shape_keys
    for key in shape_keys:
        assert torch.equal(final[key], prior["encoder." + key.removeprefix("shape_encoder.")]), key
    moved = [k for k in final if k.startswith("depth_encoder.")]
    start = load_tensors(sorted((out / "checkpoints").glob("step-*"))[0] / "model.safetensors")
    assert any(not torch.equal(final[k], start[k]) for k in moved)


def test_init_fine_tunes_a_model_and_starts_a_new_head_fresh(dataset, prior_run, tmp_path):
    plain = tmp_path / "plain.yaml"
    plain.write_text(f"name: micro-plain\nbase: {MICRO}\nmodel:\n  decoder:\n    confidence: false\n")
    first = tmp_path / "first"
    Trainer(_opts("completion", dataset, first, config=str(plain), prior=prior_run, epochs=2, lr=2e-3)).fit()
    second = tmp_path / "second"  # no --prior: the shape encoder comes with the initial weights
    Trainer(_opts("completion", dataset, second, init=first, max_steps=1, lr=1e-3)).fit()
    before = load_tensors(first / "model" / "model.safetensors")
    after = load_tensors(second / "model" / "model.safetensors")
    assert set(after) - set(before) and all(k.startswith("decoder.confidence_head.") for k in set(after) - set(before))
    for key, value in before.items():
        if key.startswith("shape_encoder."):
            assert torch.equal(after[key], value), key  # frozen, as trained
        elif value.is_floating_point():
            assert (after[key] - value).abs().max() < 0.01, key  # one AdamW step of lr 1e-3 away, not re-initialised
    assert json.loads((second / "run.json").read_text())["init"] == str(first)
    with pytest.raises(TrainingError, match="a 'shape_prior' model; stage completion trains 'aispo'"):
        Trainer(_opts("completion", dataset, tmp_path / "third", init=prior_run, max_steps=1)).fit()


def test_init_into_a_depth_encoder_with_more_inputs_starts_as_the_model_it_came_from(dataset, prior_run, tmp_path):
    """A model whose depth encoder also reads the fill and mask, fine-tuned from a raw-only one: the added
    input channels start at zero, so before its first step it computes exactly what the old model did."""
    first = tmp_path / "first"
    Trainer(_opts("completion", dataset, first, prior=prior_run, epochs=1, lr=2e-3)).fit()
    wider = replace(load_config(MICRO), model=replace(load_config(MICRO).model, depth_encoder=replace(
        load_config(MICRO).model.depth_encoder, inputs=("raw", "fill", "mask"))))
    model = build_stage_model("completion", wider, None, init=first)
    old, _ = load_model(first / "model")
    weight = model.depth_encoder.swin.patch_embed.proj.weight
    assert weight.shape[1] == 3 and torch.equal(weight[:, 1:], torch.zeros_like(weight[:, 1:]))
    torch.manual_seed(0)
    rgb, raw = torch.rand(1, 3, 48, 64), torch.rand(1, 1, 48, 64) + 0.4
    mask, fill = (torch.rand(1, 1, 48, 64) > 0.6).float(), torch.rand(1, 1, 48, 64) + 0.4
    with torch.no_grad():
        assert torch.equal(model.eval()(rgb, raw, mask, fill), old.eval()(rgb, raw, mask, fill))


def test_a_fine_tune_without_prior_resumes_from_its_checkpoint(dataset, prior_run, tmp_path):
    """A run seeded by --init alone (the shape encoder came with it) continues with --resume: the weights,
    the shape encoder included, come from its own checkpoint, so it needs no --prior then either."""
    first = tmp_path / "first"
    Trainer(_opts("completion", dataset, first, prior=prior_run, epochs=1, lr=2e-3)).fit()
    second = tmp_path / "second"
    Trainer(_opts("completion", dataset, second, init=first, max_steps=2, lr=1e-3, checkpoint_every=1)).fit()
    (second / "model" / "config.json").unlink()  # as if stopped after the step-2 checkpoint
    result = Trainer(_opts("completion", dataset, second, init=first, max_steps=3, lr=1e-3, resume=True)).fit()
    assert result["steps"] == 3
    before = load_tensors(first / "model" / "model.safetensors")
    after = load_tensors(second / "model" / "model.safetensors")
    for key in (k for k in before if k.startswith("shape_encoder.")):
        assert torch.equal(after[key], before[key]), key


def test_an_explicit_prior_replaces_the_shape_encoder_of_init(dataset, prior_run, tmp_path):
    first = tmp_path / "first"
    Trainer(_opts("completion", dataset, first, prior=prior_run, epochs=1, lr=2e-3)).fit()
    other_prior = tmp_path / "other-prior"  # a second stage-1 model, trained longer: other weights
    Trainer(_opts("prior", dataset, other_prior, init=prior_run, max_steps=2, lr=2e-3)).fit()
    second = tmp_path / "second"
    Trainer(_opts("completion", dataset, second, init=first, prior=other_prior, max_steps=1, lr=1e-3)).fit()
    before = load_tensors(first / "model" / "model.safetensors")
    after = load_tensors(second / "model" / "model.safetensors")
    new_prior = load_tensors(other_prior / "model" / "model.safetensors")
    shape_keys = [k for k in after if k.startswith("shape_encoder.") and after[k].is_floating_point()]
    assert shape_keys and any(not torch.equal(before[k], after[k]) for k in shape_keys)
    for key in shape_keys:
        assert torch.equal(after[key], new_prior["encoder." + key.removeprefix("shape_encoder.")]), key


def test_a_stage2_model_serves_as_the_prior_of_a_wider_preset(dataset, prior_run, tmp_path):
    narrow = tmp_path / "narrow"
    Trainer(_opts("completion", dataset, narrow, prior=prior_run, max_steps=2, lr=2e-3)).fit()
    wider = tmp_path / "wider.yaml"  # the fusion and decoder wider, the shape encoder the same: small beside tiny
    wider.write_text(f"base: {MICRO}\nmodel:\n  fusion:\n    dim: 64\n  decoder:\n    features: 32\n")
    out = tmp_path / "wide"
    Trainer(_opts("completion", dataset, out, config=str(wider), prior=narrow, max_steps=2, lr=2e-3)).fit()
    source = load_tensors(narrow / "model" / "model.safetensors")
    grown = load_tensors(out / "model" / "model.safetensors")
    assert grown["fusion.proj_rgb.0.weight"].shape != source["fusion.proj_rgb.0.weight"].shape
    shape_keys = [k for k in grown if k.startswith("shape_encoder.")]
    assert shape_keys
    for key in shape_keys:
        assert torch.equal(grown[key], source[key]), key


def test_a_prior_without_a_shape_encoder_is_refused(dataset, tmp_path):
    blind = tmp_path / "blind.yaml"
    blind.write_text(f"base: {MICRO}\nmodel:\n  use_shape_prior: false\n")
    no_prior = tmp_path / "no-prior"
    Trainer(_opts("completion", dataset, no_prior, config=str(blind), max_steps=1, lr=1e-3)).fit()
    with pytest.raises(TrainingError, match="trained without a shape prior"):
        Trainer(_opts("completion", dataset, tmp_path / "next", prior=no_prior, max_steps=1)).fit()


def test_val_data_names_the_split_validated(dataset, prior_run, tmp_path):
    other = tmp_path / "other"
    for i in range(3):
        _frame(other, "val", 200 + i)
    out = tmp_path / "run"
    result = Trainer(_opts("completion", dataset, out, prior=prior_run, max_steps=1, lr=1e-3, max_val_frames=5,
                           val_data=f"synthetic:{other}")).fit()
    assert result["history"][-1]["val"]["n_frames"] == 3  # the other set's 3 frames, not the train set's 2
    assert json.loads((out / "run.json").read_text())["val_data"] == f"synthetic:{other}"
    with pytest.raises(TrainingError, match="--val-data synthetic:.*no 'test' split"):
        Trainer(_opts("completion", dataset, tmp_path / "x", prior=prior_run, max_steps=1, val_split="test",
                      val_data=f"synthetic:{other}")).fit()


def test_a_snapshot_is_the_model_the_run_exports_at_that_checkpoint(dataset, prior_run, tmp_path):
    averaged = tmp_path / "ema.yaml"
    averaged.write_text(f"base: {MICRO}\ntrain:\n  ema_decay: 0.9\n")
    run = tmp_path / "run"
    Trainer(_opts("completion", dataset, run, config=str(averaged), prior=prior_run, max_steps=3, checkpoint_every=1,
                  lr=1e-3)).fit()
    assert main(["snapshot", "--run", str(run), "--out", str(tmp_path / "newest")]) == 0
    newest = load_tensors(tmp_path / "newest" / "model.safetensors")
    exported = load_tensors(run / "model" / "model.safetensors")
    assert newest.keys() == exported.keys() and all(torch.equal(newest[k], exported[k]) for k in exported)
    info = json.loads((tmp_path / "newest" / "config.json").read_text())["info"]
    assert (info["steps"], info["weights"]) == (3, "moving average")
    earlier = load_tensors(snapshot(run, tmp_path / "earlier", step=2) / "model.safetensors")
    assert any(not torch.equal(earlier[k], exported[k]) for k in exported if k.startswith("depth_encoder."))
    model, _ = load_model(tmp_path / "earlier", kind="aispo")
    assert sum(p.numel() for p in model.parameters()) > 0
    with pytest.raises(CheckpointError, match=r"no complete checkpoint of step 1; on disk: \[2, 3\]"):
        snapshot(run, tmp_path / "x", step=1)


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "aispo.cli", *args]


def _env() -> dict:
    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONPATH=str(REPO))
    return env


def test_ddp_two_processes_match_one(dataset, prior_run, tmp_path):
    common = ["--config", MICRO, "--data", f"synthetic:{dataset}", "--prior", str(prior_run), "--device", "cpu",
              "--amp", "off", "--workers", "0", "--max-steps", "3", "--batch-size", "4", "--val-split", ""]
    single = tmp_path / "single"
    subprocess.run(_cli("train", *common, "--out", str(single)), check=True, env=_env(), timeout=300)
    ddp = tmp_path / "ddp"
    torchrun = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node", "2",
                "-m", "aispo.train", "train", *common, "--out", str(ddp)]
    subprocess.run(torchrun, check=True, env=_env(), timeout=300)
    a = load_tensors(single / "model" / "model.safetensors")
    b = load_tensors(ddp / "model" / "model.safetensors")
    assert a.keys() == b.keys()
    # Gloo all-reduce sums in another order than one process does: equal to float32 rounding, after 3 steps.
    worst = max(float((a[k] - b[k]).abs().max()) for k in a)
    assert worst < 1e-4, worst
    assert any(not torch.equal(a[k], b[k]) for k in a) or worst == 0.0


def test_sigkill_then_resume_gives_the_uninterrupted_weights(dataset, prior_run, tmp_path):
    common = ["--config", MICRO, "--data", f"synthetic:{dataset}", "--prior", str(prior_run), "--device", "cpu",
              "--amp", "off", "--workers", "0", "--max-steps", "10", "--checkpoint-every", "2",
              "--val-split", ""]
    reference = tmp_path / "reference"
    subprocess.run(_cli("train", *common, "--out", str(reference)), check=True, env=_env(), timeout=300)

    killed = tmp_path / "killed"
    proc = subprocess.Popen(_cli("train", *common, "--out", str(killed)), env=_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 240
    while time.time() < deadline:
        ckpt = latest_checkpoint(killed) if (killed / "checkpoints" / "latest").exists() else None
        if ckpt is not None and ckpt.name >= "step-00000004":
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (killed / "model").exists(), "the run finished before it was killed; the test proves nothing"
    # whatever the kill interrupted, the checkpoint that `latest` names loads
    folder = latest_checkpoint(killed)
    load_tensors(folder / "model.safetensors")
    json.loads((folder / "state.json").read_text())

    subprocess.run(_cli("train", *common, "--out", str(killed), "--resume"), check=True, env=_env(), timeout=300)
    a = load_tensors(reference / "model" / "model.safetensors")
    b = load_tensors(killed / "model" / "model.safetensors")
    for key in a:
        assert torch.equal(a[key], b[key]), key



def _ema_config(tmp_path: Path, decay: float) -> str:
    cfg = tmp_path / f"ema-{decay}.yaml"
    cfg.write_text(f"base: {MICRO}\ntrain:\n  ema_decay: {decay}\n")
    return str(cfg)


def test_the_exported_weights_are_the_moving_average_of_the_trained_ones(dataset, prior_run, tmp_path):
    out = tmp_path / "ema"
    Trainer(_opts("completion", dataset, out, config=_ema_config(tmp_path, 0.5), prior=prior_run, max_steps=3,
                  lr=2e-3, checkpoint_every=1)).fit()
    step2, step3 = out / "checkpoints" / "step-00000002", out / "checkpoints" / "step-00000003"
    trained, average = load_tensors(step3 / "model.safetensors"), load_tensors(step3 / "ema.safetensors")
    before = load_tensors(step2 / "ema.safetensors")
    exported = load_tensors(out / "model" / "model.safetensors")
    moved = [k for k in trained if trained[k].is_floating_point() and not torch.equal(trained[k], before[k])]
    assert moved  # the trained weights left the average behind
    for key in moved:
        torch.testing.assert_close(average[key], 0.5 * before[key] + 0.5 * trained[key], rtol=0, atol=1e-6)
        assert torch.equal(exported[key], average[key]), key
    record = json.loads((out / "log.jsonl").read_text().splitlines()[-1])
    assert record["val"]["loss"] != record["val_trained"]["loss"]  # both sets of weights were validated
    info = json.loads((out / "model" / "config.json").read_text())
    assert "moving average, decay 0.5" in json.dumps(info)


def test_a_resumed_run_continues_its_moving_average(dataset, prior_run, tmp_path):
    config = _ema_config(tmp_path, 0.7)
    straight = tmp_path / "straight"
    Trainer(_opts("completion", dataset, straight, config=config, prior=prior_run, max_steps=4, lr=2e-3,
                  val_split="")).fit()
    stopped = tmp_path / "stopped"
    Trainer(_opts("completion", dataset, stopped, config=config, prior=prior_run, max_steps=4, lr=2e-3,
                  val_split="", checkpoint_every=2)).fit()
    # as if killed after step 2's checkpoint: step 4's checkpoint and the model were never written
    shutil.rmtree(stopped / "checkpoints" / "step-00000004")
    (stopped / "checkpoints" / "latest").write_text("step-00000002\n")
    shutil.rmtree(stopped / "model")
    Trainer(_opts("completion", dataset, stopped, config=config, prior=prior_run, max_steps=4, lr=2e-3,
                  val_split="", checkpoint_every=2, resume=True)).fit()
    a = load_tensors(straight / "model" / "model.safetensors")
    b = load_tensors(stopped / "model" / "model.safetensors")
    for key in a:
        assert torch.equal(a[key], b[key]), key
    (stopped / "checkpoints" / "step-00000004" / "ema.safetensors").unlink()
    with pytest.raises(CheckpointError, match="no ema.safetensors"):
        Trainer(_opts("completion", dataset, stopped, config=config, prior=prior_run, max_steps=5, lr=2e-3,
                      val_split="", resume=True)).fit()


def test_a_decay_outside_zero_to_one_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="train.ema_decay.*got 1.0"):
        load_config(_ema_config(tmp_path, 1.0))


MICRO_SEGMENTER = str(Path(__file__).with_name("micro-segmenter.yaml"))


def test_the_segmenter_learns_the_transparent_and_specular_boxes(dataset, tmp_path):
    out = tmp_path / "segmenter"
    Trainer(_opts("segmentation", dataset, out, config=MICRO_SEGMENTER, epochs=15, lr=3e-3)).fit()
    records = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    assert records[-1]["train_loss"] < records[0]["train_loss"]
    assert records[-1]["val"]["iou"] > max(0.5, records[0]["val"]["iou"])
    model, config = load_model(out / "model", kind="segmenter")
    assert config.model.arch == "segmenter"


def test_training_frames_are_jittered_as_the_config_says(tmp_path):
    segmenter, depth = train_transform(load_config("segmenter")), train_transform(load_config("tiny"))
    assert (segmenter.hue, segmenter.saturation) == (0.5, 0.5) and (depth.hue, depth.saturation) == (0.02, 0.2)
    frame = tilted_plane_frame(48, 64)
    frame = replace(frame, rgb=np.broadcast_to(np.array([200, 30, 30], np.uint8), frame.rgb.shape).copy())

    def hues(transform) -> np.ndarray:  # the red frame's hue after each of 40 draws, OpenCV degrees / 2
        rgbs = [transform(frame, np.random.default_rng(i)).rgb for i in range(40)]
        return np.array([cv2.cvtColor(rgb[:1, :1], cv2.COLOR_RGB2HSV)[0, 0, 0] for rgb in rgbs])

    red = np.minimum(hues(depth), 180 - hues(depth))  # distance from red on the hue circle
    assert red.max() <= 5  # 0.02 turns: red stays red
    assert np.unique(hues(segmenter) // 30).size >= 5  # any hue: the red frame visits most sixths of the circle
    cfg = tmp_path / "still.yaml"
    cfg.write_text(f"base: {MICRO}\ntrain:\n  colour_jitter: {{brightness: 0, contrast: 0, saturation: 0, hue: 0}}\n")
    assert (hues(train_transform(load_config(cfg))) == hues(replace(depth, hue=0.0))[0]).all()


def test_a_stage_and_an_architecture_that_do_not_match_are_refused(dataset, tmp_path):
    with pytest.raises(TrainingError, match="stage completion cannot train model.arch 'segmenter'"):
        Trainer(_opts("completion", dataset, tmp_path / "x", config=MICRO_SEGMENTER, max_steps=1)).fit()


def test_missing_prior_is_a_clear_error(dataset, tmp_path):
    with pytest.raises(TrainingError, match="needs --prior"):
        Trainer(_opts("completion", dataset, tmp_path / "a", max_steps=1)).fit()
    with pytest.raises(TrainingError, match="no stage-1 or stage-2 model found"):
        Trainer(_opts("completion", dataset, tmp_path / "b", max_steps=1, prior=tmp_path)).fit()


def test_prior_from_another_config_is_refused(dataset, prior_run, tmp_path):
    cfg = tmp_path / "other.yaml"
    cfg.write_text(f"base: {MICRO}\nmodel:\n  shape_encoder:\n    embed_dim: 48\n")
    with pytest.raises(TrainingError, match="model.shape_encoder"):
        Trainer(_opts("completion", dataset, tmp_path / "c", config=str(cfg), prior=prior_run, max_steps=1)).fit()


def test_resume_with_a_changed_config_is_refused(dataset, prior_run, tmp_path):
    cfg = tmp_path / "lr.yaml"
    cfg.write_text(f"base: {MICRO}\ntrain:\n  weight_decay: 0.5\n")
    with pytest.raises(TrainingError, match="train.weight_decay"):
        Trainer(_opts("prior", dataset, prior_run, config=str(cfg), resume=True, max_steps=1)).fit()
    with pytest.raises(TrainingError, match="already holds a run"):
        Trainer(_opts("prior", dataset, prior_run, max_steps=1)).fit()


def test_empty_dataset_is_a_clear_error(tmp_path):
    (tmp_path / "empty" / "train").mkdir(parents=True)
    with pytest.raises((TrainingError, ValueError, FileNotFoundError), match="(no frames|empty|found no)"):
        Trainer(_opts("prior", tmp_path / "empty", tmp_path / "run", max_steps=1)).fit()
