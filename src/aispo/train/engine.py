"""One training loop for both stages, on one CPU or many GPUs (PyTorch DDP through `torchrun`).

Stage 1 (`prior`) trains the shape-prior autoencoder; stage 2 (`completion`) trains the full network with the
stage-1 encoder (and, in the paper preset, DINOv2) frozen. Both share: AdamW, linear warm-up then cosine decay,
gradient clipping, bf16 autocast where it pays, a seeded data order that does not depend on the number of
workers, validation each epoch, atomic resumable checkpoints and a run folder that says what made it. With
`train.ema_decay` the weights validated and exported are a moving average of the trained ones.
"""

from __future__ import annotations

import json
import math
import random
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml
from timm.utils import ModelEmaV3
from torch import nn
from torch.utils.data import DataLoader
from tqdm import tqdm

from .. import atomic
from ..checkpoint import (
    WEIGHTS_NAME,
    CheckpointError,
    build_untrained,
    load_model,
    load_state,
    load_tensors,
    read_checkpoint_config,
    save_model,
)
from ..config import Config, load_config
from ..data import data_sources, open_data_spec
from ..data.loader import FrameTensorDataset, ShardSampler
from ..data.transforms import FrameTransform
from ..losses import completion_loss, confidence_loss, shape_prior_loss
from ..metrics import frame_metrics, mask_iou, mean_over_images
from ..registry import create_model, create_shape_prior
from ..runtime import git_commit
from ..segmenter import material_targets, segmentation_loss
from .distributed import Distributed, init_distributed
from .state import checkpoint_at, latest_checkpoint, load_training_state, save_training_state, snapshot_weights

STAGES = ("prior", "completion", "segmentation")
KINDS = {"prior": "shape_prior", "completion": "aispo", "segmentation": "segmenter"}


@dataclass
class TrainOptions:
    stage: str
    config: str | Path | Config
    data: str  # "FORMAT:PATH"
    out: Path
    prior: Path | None = None
    init: Path | None = None  # start from this model's weights (fine-tuning); new parts start fresh
    resume: bool = False
    epochs: int | None = None
    max_steps: int | None = None
    batch_size: int | None = None  # global batch, split across ranks
    lr: float | None = None
    workers: int | None = None
    device: str = "auto"
    amp: str = "auto"  # auto | bf16 | off
    checkpoint_every: int = 200  # steps
    log_every: int = 10
    val_split: str | None = "val"
    val_data: str | None = None  # "FORMAT:PATH" whose val_split is validated; None: the first --data source's
    max_val_frames: int | None = 64
    extra: dict[str, Any] = field(default_factory=dict)


class TrainingError(ValueError):
    pass


# -- models ----------------------------------------------------------------------------------------------
def _model_folder(path: Path, flag: str, what: str, hint: str) -> Path:
    """A run folder (its `model/`) or a checkpoint folder."""
    if (path / "model" / "config.json").is_file():
        return path / "model"
    if (path / "config.json").is_file():
        return path
    raise TrainingError(f"{flag} {path}: no {what} found (expected {path / 'model' / 'config.json'}); {hint}")


def initialise_from(model: nn.Module, init: Path, stage: str) -> list[str]:
    """Load the weights of the model `init` names into `model` (a run or checkpoint folder of the same stage);
    weights this config adds (a new head) keep their initial values. Returns their names."""
    folder = _model_folder(Path(init), "--init", "model", "give a run folder or a checkpoint folder")
    found, _, _ = read_checkpoint_config(folder)
    if found != KINDS[stage]:
        raise TrainingError(f"--init {init}: a '{found}' model; stage {stage} trains '{KINDS[stage]}' models")
    state = widen_input_channels(model, load_tensors(folder / WEIGHTS_NAME), f"--init {folder}")
    return load_state(model, state, f"--init {folder}", allow_missing=True)


def widen_input_channels(model: nn.Module, state: dict[str, torch.Tensor], source: str) -> dict[str, torch.Tensor]:
    """Convolutions of `model` that read more input channels than the same weights in `state` (a depth encoder
    given the hole fill as well as the raw depth): the file's weights go to the first channels, the added ones
    start at zero, so the fine-tuned model starts as the one it came from."""
    own = model.state_dict()
    widened = dict(state)
    for key, value in state.items():
        mine = own.get(key)
        if (mine is None or mine.ndim != 4 or value.ndim != 4 or value.shape[1] >= mine.shape[1]
                or value.shape[:1] + value.shape[2:] != mine.shape[:1] + mine.shape[2:]):
            continue
        wider = torch.zeros_like(mine)
        wider[:, :value.shape[1]] = value
        widened[key] = wider
        print(f"{source}: {key} reads {mine.shape[1]} input channels, the file {value.shape[1]}: "
              f"the added ones start at zero", file=sys.stderr)
    return widened


def build_stage_model(stage: str, config: Config, prior: Path | None, init: Path | None = None,
                      resuming: bool = False) -> nn.Module:
    """The model a stage trains: fresh, from `init`'s weights, with `prior`'s shape encoder. `resuming`: the run's
    own checkpoint will replace every weight, its shape encoder included, so no --prior is needed."""
    if stage == "prior":
        model = create_shape_prior(config.model)
        if init is not None:
            initialise_from(model, init, stage)
        return model
    if (stage == "segmentation") != (config.model.arch == "segmenter"):
        raise TrainingError(f"stage {stage} cannot train model.arch {config.model.arch!r} "
                            f"(`aispo train-segmenter` trains arch 'segmenter', `aispo train` the others)")
    model = create_model(config.model)
    fresh = initialise_from(model, init, stage) if init is not None else []
    if fresh:
        print(f"--init {init}: {len(fresh)} weights new in this config start fresh "
              f"({', '.join(sorted({k.rsplit('.', 2)[0] for k in fresh})[:4])})", file=sys.stderr)
    if getattr(model, "shape_encoder", None) is None:
        return model
    came_with_init = init is not None and not any(k.startswith("shape_encoder.") for k in fresh)
    if prior is None:
        if came_with_init or resuming:
            return model  # the shape encoder came with the initial weights (frozen, as they were trained)
        raise TrainingError("stage 2 with use_shape_prior=true needs --prior RUN1 (a stage-1 run, or a stage-2 model "
                            "with this config's shape encoder)")
    if came_with_init:  # a new stage-1 model under a fine-tuned network: the rest of it adapts to the new features
        print(f"--prior {prior} replaces the shape encoder of --init {init}", file=sys.stderr)
    model.load_shape_prior(prior_encoder_state(Path(prior), config))
    return model


def prior_encoder_state(prior: Path, config: Config) -> dict[str, torch.Tensor]:
    """The stage-1 encoder weights (`encoder.*`) that `--prior` names: a stage-1 run or model, or a stage-2
    model (`aispo` kind) whose frozen shape encoder is taken, so that a larger preset with the same shape encoder
    (small beside tiny) trains on the prior a tiny model already carries."""
    folder = _model_folder(prior, "--prior", "stage-1 or stage-2 model", "run `aispo train-prior` first")
    found, prior_cfg, _ = read_checkpoint_config(folder)
    if found not in ("shape_prior", "aispo"):
        raise TrainingError(f"--prior {prior}: a '{found}' model; expected a stage-1 (shape_prior) or stage-2 "
                            f"(aispo) model")
    for key in ("shape_encoder", "input"):
        mine, theirs = getattr(config.model, key), getattr(prior_cfg.model, key)
        if mine != theirs:
            raise TrainingError(f"--prior {prior}: its model.{key} is {theirs}, this config has {mine}")
    if found == "shape_prior":
        return load_model(folder, kind="shape_prior")[0].state_dict()
    if not prior_cfg.model.use_shape_prior:
        raise TrainingError(f"--prior {prior}: this stage-2 model was trained without a shape prior "
                            f"(model.use_shape_prior: false)")
    weights = load_tensors(folder / WEIGHTS_NAME)
    return {"encoder." + k.removeprefix("shape_encoder."): v for k, v in weights.items()
            if k.startswith("shape_encoder.")}


def stage_fill(stage: str, config: Config) -> str:
    """The hole fill the loader computes for `stage`: only stage 2 feeds one to the network. (The inpainting
    fill costs about as much as a stage-1 step on this CPU; stage 1 and the segmenter never read it.)"""
    return config.model.input.fill if stage == "completion" else "push_pull"


def stage_loss(stage: str, model: nn.Module, batch: dict[str, torch.Tensor], config: Config):
    t = config.train
    if stage == "prior":
        instances = batch["instances"]
        # Formats without instance ids: the whole mask is one instance.
        no_ids = instances.flatten(1).amax(dim=1) == 0
        instances = torch.where(no_ids.view(-1, 1, 1, 1), batch["mask"].long(), instances)
        # The prior learns the shapes of the masked (transparent, specular) objects only: the diffuse ones are
        # not marked in its input, and one large diffuse object would otherwise dominate the loss.
        instances = instances * (batch["mask"] > 0).long()
        pred = model(batch["rgb"], batch["mask"])
        return shape_prior_loss(pred, batch["gt_depth"], instances, t.alpha_full, t.alpha_masked, t.alpha_sobel)
    if stage == "segmentation":
        logits = model(batch["rgb"], batch["raw_depth"])
        out = segmentation_loss(logits, material_targets(batch["instances"], batch["materials"], batch["mask"]))
        out["pred"] = logits
        return out
    confidence = config.model.arch == "aispo" and config.model.decoder.confidence
    extra = {"with_confidence": True} if confidence else {}
    outputs = model(batch["rgb"], batch["raw_depth"], batch["mask"], fill=batch.get("fill"), **extra)
    pred, logits = outputs if confidence else (outputs, None)
    out = completion_loss(pred, batch["gt_depth"], batch["mask"], t.beta_full, t.beta_masked,
                          t.beta_silhouette, t.silhouette_radius, t.beta_gradient)
    if logits is not None:
        out["confidence"] = confidence_loss(logits, pred, batch["gt_depth"], batch["mask"], t.beta_full,
                                            t.beta_masked)
        out["loss"] = out["loss"] + t.confidence_weight * out["confidence"]
    out["pred"] = pred
    return out


def lr_lambda(warmup: int, total: int):
    def factor(step: int) -> float:
        if step < warmup:
            return (step + 1) / warmup
        progress = (step - warmup) / max(1, total - warmup)
        return 0.5 * (1.0 + math.cos(math.pi * min(1.0, progress)))
    return factor


# -- the loop --------------------------------------------------------------------------------------------
class Trainer:
    def __init__(self, opts: TrainOptions):
        if opts.stage not in STAGES:
            raise TrainingError(f"stage must be one of {STAGES}, got {opts.stage!r}")
        self.opts = opts
        self.config = load_config(opts.config)
        t = self.config.train
        self.batch_size = opts.batch_size or (t.prior_batch_size if opts.stage == "prior" else t.batch_size)
        self.lr = opts.lr or t.lr
        self.workers = t.num_workers if opts.workers is None else opts.workers
        self.dist: Distributed = init_distributed(opts.device)
        self.device = self.dist.device
        self.amp = _amp_enabled(opts.amp, self.device)
        self.run = Path(opts.out)

    # set-up ------------------------------------------------------------------------------------------
    def _datasets(self):
        train = open_data_spec(self.opts.data, "train")
        if len(train) == 0:
            raise TrainingError(f"--data {self.opts.data}: the train split has no frames")
        if len(train) < self.batch_size:
            raise TrainingError(f"--data {self.opts.data}: {len(train)} train frames, fewer than one batch of "
                                f"{self.batch_size}; lower --batch-size")
        if not self.opts.val_split:
            return train, None
        if self.opts.val_data:  # named on purpose: a split that is not there is an error, not a silent skip
            try:
                val = open_data_spec(self.opts.val_data, self.opts.val_split)
            except (FileNotFoundError, ValueError) as err:
                raise TrainingError(f"--val-data {self.opts.val_data}: no {self.opts.val_split!r} split to "
                                    f"validate on ({err})") from None
            if len(val) == 0:
                raise TrainingError(f"--val-data {self.opts.val_data}: the {self.opts.val_split!r} split has no "
                                    f"frames")
            return train, val
        try:
            # the first source's: validation numbers stay comparable when more data is added
            val = open_data_spec(data_sources(self.opts.data)[0], self.opts.val_split)
        except (FileNotFoundError, ValueError):
            return train, None
        return train, val if len(val) else None

    def _check_or_write_run_files(self) -> None:
        resolved = self.config.to_dict()
        cfg_path = self.run / "config.yaml"
        if cfg_path.exists():
            if not self.opts.resume:
                raise TrainingError(f"{self.run} already holds a run; pass --resume to continue it or pick "
                                    f"another --out")
            before = yaml.safe_load(cfg_path.read_text())
            if before != resolved:
                diff = sorted(_diff_keys(before, resolved))
                raise TrainingError(f"--resume: the config differs from the run's {cfg_path} at {diff[:5]}")
            return
        self.dist.barrier()  # every rank has looked before rank 0 writes
        if not self.dist.is_main:
            return
        self.run.mkdir(parents=True, exist_ok=True)
        atomic.write_text(cfg_path, yaml.safe_dump(resolved, sort_keys=False))
        info = {
            "stage": self.opts.stage, "data": self.opts.data, "prior": str(self.opts.prior or ""),
            "val_data": self.opts.val_data or data_sources(self.opts.data)[0],
            "init": str(self.opts.init or ""),
            "command": " ".join(sys.argv), "commit": git_commit(), "world_size": self.dist.world_size,
            "device": str(self.device), "amp_bf16": self.amp, "global_batch": self.batch_size, "lr": self.lr,
            "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        }
        atomic.write_text(self.run / "run.json", json.dumps(info, indent=2) + "\n")

    def _loader(self, dataset, epoch: int, skip_batches: int) -> DataLoader:
        tensors = FrameTensorDataset(dataset, train_transform(self.config), self.config.train.seed,
                                     fill=stage_fill(self.opts.stage, self.config))
        per_rank = self.batch_size // self.dist.world_size
        sampler = ShardSampler(len(dataset), self.config.train.seed, epoch, self.dist.rank, self.dist.world_size,
                               per_rank, skip_batches)
        return DataLoader(tensors, batch_size=per_rank, sampler=sampler, num_workers=self.workers,
                          drop_last=False, persistent_workers=False)

    # main ----------------------------------------------------------------------------------------------
    def fit(self) -> dict[str, Any]:
        opts, cfg = self.opts, self.config
        if self.batch_size % self.dist.world_size:
            raise TrainingError(f"global batch {self.batch_size} is not divisible by {self.dist.world_size} ranks")
        _seed_everything(cfg.train.seed)
        train_set, val_set = self._datasets()
        self._check_or_write_run_files()
        self.dist.barrier()
        # A resumed run loads its own checkpoint below; --init only seeds a new run.
        resuming = opts.resume and latest_checkpoint(self.run) is not None
        init = None if resuming else opts.init
        model = build_stage_model(opts.stage, cfg, None if resuming else opts.prior, init, resuming).to(self.device)
        params = [p for p in model.parameters() if p.requires_grad]
        optimizer = torch.optim.AdamW(params, lr=self.lr, weight_decay=cfg.train.weight_decay)
        steps_per_epoch = len(train_set) // self.batch_size
        epochs = opts.epochs or (cfg.train.prior_epochs if opts.stage == "prior" else cfg.train.epochs)
        total = opts.max_steps or epochs * steps_per_epoch
        warmup = min(cfg.train.warmup_steps, max(1, total // 10))
        scheduler = torch.optim.lr_scheduler.LambdaLR(optimizer, lr_lambda(warmup, total))
        ema = weight_average(model, cfg.train.ema_decay)
        exported = model if ema is None else ema.module  # the weights validated and saved as the run's model
        step, wall_before = 0, 0.0
        if opts.resume:
            folder = latest_checkpoint(self.run)
            if folder is not None:
                state = load_training_state(folder, model, optimizer, scheduler, None if ema is None else ema.module)
                step, wall_before = state["step"], state.get("wall_time_s", 0.0)
        started = time.perf_counter()

        def wall_time() -> float:  # training time over all sessions of this run
            return wall_before + time.perf_counter() - started

        trained = self.dist.wrap(model)
        writer = _tensorboard(self.run / "tb") if self.dist.is_main else None
        bar = tqdm(total=total, initial=step, desc=f"train {opts.stage}", unit="step", dynamic_ncols=True,
                   disable=not self.dist.is_main)
        history: list[dict[str, Any]] = []
        last_loss = float("nan")
        while step < total:
            epoch, skip = divmod(step, steps_per_epoch)
            model.train()
            for batch in self._loader(train_set, epoch, skip):
                batch = {k: v.to(self.device, non_blocking=True) for k, v in batch.items()}
                with torch.autocast(self.device.type, dtype=torch.bfloat16, enabled=self.amp):
                    losses = stage_loss(opts.stage, trained, batch, cfg)
                optimizer.zero_grad(set_to_none=True)
                losses["loss"].float().backward()
                grad_norm = torch.nn.utils.clip_grad_norm_(params, cfg.train.grad_clip)
                optimizer.step()
                scheduler.step()
                step += 1
                if ema is not None:
                    ema.update(model, step=step)  # timm: step 1 copies the weights, later steps average
                last_loss = self.dist.mean(losses["loss"].detach().float())
                bar.update(1)
                bar.set_postfix(loss=f"{last_loss:.4f}", lr=f"{scheduler.get_last_lr()[0]:.2e}")
                if writer is not None and (step % opts.log_every == 0 or step == total):
                    writer.add_scalar(f"{opts.stage}/loss", last_loss, step)
                    writer.add_scalar(f"{opts.stage}/lr", scheduler.get_last_lr()[0], step)
                    writer.add_scalar(f"{opts.stage}/grad_norm", float(grad_norm), step)
                if self.dist.is_main and (step % opts.checkpoint_every == 0 or step == total):
                    save_training_state(self.run, model, optimizer, scheduler,
                                        {"step": step, "epoch": epoch, "stage": opts.stage,
                                         "wall_time_s": wall_time()}, None if ema is None else ema.module)
                if step >= total:
                    break
            end_of_epoch = step % steps_per_epoch == 0 or step >= total
            if end_of_epoch and self.dist.is_main:
                record = {"step": step, "epoch": epoch, "train_loss": last_loss, "wall_time_s": wall_time()}
                if val_set is not None:
                    record["val"] = validate(opts.stage, exported, val_set, cfg, self.device, opts.max_val_frames)
                    if ema is not None:  # the trained weights themselves, to see what the average adds
                        record["val_trained"] = validate(opts.stage, model, val_set, cfg, self.device,
                                                         opts.max_val_frames)
                history.append(record)
                _append_jsonl(self.run / "log.jsonl", record)
                if writer is not None and "val" in record:
                    _log_val(writer, opts.stage, record["val"], step)
            self.dist.barrier()
        bar.close()
        if self.dist.is_main:
            save_model(self.run / "model", exported, cfg, kind=KINDS[opts.stage],
                       info={"steps": step, "epochs": step / steps_per_epoch, "global_batch": self.batch_size,
                             "weights": "trained" if ema is None else f"moving average, decay {ema.decay}",
                             "lr": float(scheduler.base_lrs[0]),
                             "train_frames": len(train_set), "data": opts.data, "stage": opts.stage,
                             "init": str(opts.init or ""),
                             "wall_time_s": wall_time(), "world_size": self.dist.world_size,
                             "device": str(self.device), "commit": git_commit()})
        if writer is not None:
            writer.close()
        self.dist.barrier()
        self.dist.shutdown()
        return {"steps": step, "final_loss": last_loss, "history": history, "model": str(self.run / "model")}


def snapshot(run: Path, out: Path, step: int | None = None) -> Path:
    """A model folder (`load_model`, `aispo eval --checkpoint`) from the checkpoint of `step` (default: the newest)
    of a run that may still be training: the weights it would export there (its moving average, when it keeps
    one) and its config. A long run is judged on the way without stopping it."""
    run, out = Path(run), Path(out)
    folder = checkpoint_at(run, step)
    if not (run / "config.yaml").is_file() or not (run / "run.json").is_file():
        raise TrainingError(f"{run}: not a run folder (no config.yaml and run.json)")
    config = load_config(run / "config.yaml")
    info = json.loads((run / "run.json").read_text())
    state = json.loads((folder / "state.json").read_text())
    weights, which = snapshot_weights(folder)
    stage = info["stage"]
    model = build_untrained(KINDS[stage], config)
    load_state(model, weights, str(folder))
    return save_model(out, model, config, kind=KINDS[stage], info={
        "steps": state["step"], "weights": which, "snapshot_of": str(folder), "data": info["data"],
        "init": info.get("init", ""), "prior": info.get("prior", ""), "stage": stage,
        "wall_time_s": state.get("wall_time_s"), "global_batch": info.get("global_batch"), "lr": info.get("lr"),
        "device": info.get("device"), "commit": info.get("commit")})


def weight_average(model: nn.Module, decay: float) -> ModelEmaV3 | None:
    """The exponential moving average of `model`'s weights and buffers that `train.ema_decay` asks for; None at 0.
    Kept in float32 whatever the autocast precision, on the model's device."""
    if decay == 0.0:
        return None
    ema = ModelEmaV3(model, decay=decay, dtype=torch.float32)
    ema.module.requires_grad_(False)
    return ema


@torch.no_grad()
def validate(stage: str, model: nn.Module, dataset, config: Config, device: torch.device,
             max_frames: int | None = None) -> dict[str, Any]:
    """Stage 1: the stage-1 loss. Stage 2: depth metrics on the object pixels and the whole image.
    Segmentation: the IoU of the predicted mask (transparent or specular) with the true one, per frame.

    Always in float32, whatever the training precision: that is the function every backend runs (ONNX Runtime,
    PyTorch on any CPU). A model trained under bf16 autocast on an AMX CPU came out fitted to that machine's
    bf16 kernels (real D435 33.7 mm there, 67 mm in float32 anywhere; docs/status.md): validation must see it."""
    model.eval()
    spec = config.model.input
    tensors = FrameTensorDataset(dataset, FrameTransform(size=spec.size, fit=spec.fit, train=False), config.train.seed,
                                 fill=stage_fill(stage, config))
    n = len(tensors) if max_frames is None else min(max_frames, len(tensors))
    losses, objects, alls = [], [], []
    for i in range(n):
        batch = {k: v[None].to(device) for k, v in tensors[i].items()}
        out = stage_loss(stage, model, batch, config)
        losses.append(float(out["loss"]))
        if stage == "completion":
            scores = frame_metrics(out["pred"].float()[0, 0], batch["gt_depth"][0, 0], batch["mask"][0, 0] > 0)
            objects.append(scores["object"])
            alls.append(scores["all"])
        if stage == "segmentation":  # the mask `aispo.segment` cuts: larger class probability > model.threshold
            marked = torch.sigmoid(out["pred"][0].float()).amax(dim=0) > config.model.threshold
            objects.append(mask_iou(marked.cpu(), (batch["mask"][0, 0] > 0).cpu()))
    model.train()
    result: dict[str, Any] = {"loss": float(np.mean(losses)), "n_frames": n}
    if stage == "completion":
        result["object"] = mean_over_images(objects)
        result["all"] = mean_over_images(alls)
    if stage == "segmentation":
        result["iou"] = float(np.mean(objects)) if objects else float("nan")
    return result


# -- helpers ---------------------------------------------------------------------------------------------
def train_transform(config: Config) -> FrameTransform:
    """The augmenting pipeline a training frame goes through, as the config's model input and train section say."""
    spec, jitter = config.model.input, config.train.colour_jitter
    return FrameTransform(size=spec.size, fit=spec.fit, train=True, brightness=jitter.brightness,
                          contrast=jitter.contrast, saturation=jitter.saturation, hue=jitter.hue,
                          glass_returns=config.train.glass_returns, opaque_holes=config.train.opaque_holes,
                          true_returns=config.train.true_returns, depth_dropout=config.train.depth_dropout)


def _amp_enabled(amp: str, device: torch.device) -> bool:
    if amp not in ("auto", "bf16", "off"):
        raise TrainingError(f"--amp must be auto, bf16 or off, got {amp!r}")
    if amp == "auto":
        # bf16 on GPUs only. On CPUs with AMX it is ~3x faster, but the transformer parts of a model trained so
        # came out fitted to those kernels and wrong in float32 (validate's docstring): --amp bf16 opts in.
        return device.type == "cuda"
    return amp == "bf16"


def _seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def _tensorboard(folder: Path):
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        print("tensorboard is not installed (pip install 'aispo[train]'): no TensorBoard scalars", file=sys.stderr)
        return None
    return SummaryWriter(str(folder))


def _log_val(writer, stage: str, val: dict[str, Any], step: int) -> None:
    writer.add_scalar(f"{stage}/val_loss", val["loss"], step)
    if "iou" in val:
        writer.add_scalar(f"{stage}/val_iou", val["iou"], step)
    for group in ("object", "all"):
        for key, value in (val.get(group) or {}).items():
            writer.add_scalar(f"{stage}/val_{group}_{key}", value, step)


def _append_jsonl(path: Path, record: dict[str, Any]) -> None:
    with open(path, "a") as f:
        f.write(json.dumps(record) + "\n")


def _diff_keys(a: Any, b: Any, prefix: str = "") -> set[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out: set[str] = set()
        for key in set(a) | set(b):
            out |= _diff_keys(a.get(key), b.get(key), f"{prefix}.{key}" if prefix else key)
        return out
    return set() if a == b else {prefix}


__all__ = ["Trainer", "TrainOptions", "TrainingError", "build_stage_model", "validate",
           "CheckpointError"]
