"""`aispo train-prior`, `aispo train`, `aispo train-segmenter` (and `torchrun -m aispo.train ...`, the same flags);
`aispo snapshot`: a model folder from a run's checkpoint."""

from __future__ import annotations

import argparse
from pathlib import Path


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", required=True, help="preset name (paper, tiny, ablation-*) or YAML file")
    parser.add_argument("--data", required=True, help="FORMAT:PATH, e.g. synthetic:data/synth or dreds:/data/DREDS; "
                                                     "several separated by commas train together (validation "
                                                     "on the first one's val split unless --val-data names one)")
    parser.add_argument("--out", required=True, type=Path, help="run folder (created)")
    parser.add_argument("--resume", action="store_true", help="continue the run in --out from its last checkpoint")
    parser.add_argument("--init", type=Path, help="start from this model's weights (a run or checkpoint folder, e.g. "
                                                  "the bundled model): fine-tuning; parts new in --config start fresh")
    parser.add_argument("--epochs", type=int, help="override the config's epochs")
    parser.add_argument("--max-steps", type=int, help="stop after this many optimiser steps")
    parser.add_argument("--batch-size", type=int, help="global batch (split across DDP ranks)")
    parser.add_argument("--lr", type=float, help="override the config's learning rate")
    parser.add_argument("--workers", type=int, help="data-loader workers per process")
    parser.add_argument("--device", default="auto", help="auto, cpu or cuda")
    parser.add_argument("--amp", default="auto", choices=["auto", "bf16", "off"],
                        help="bf16 autocast (auto: on GPU only; on an AMX CPU bf16 is ~3x faster but trained "
                             "transformer weights that were wrong in float32; validation always runs in float32)")
    parser.add_argument("--checkpoint-every", type=int, default=200, help="steps between checkpoints")
    parser.add_argument("--val-split", default="val", help="split validated each epoch ('' for none)")
    parser.add_argument("--val-data", help="FORMAT:PATH whose --val-split is validated (default: the first --data "
                                           "source's; named, a missing split is an error)")
    parser.add_argument("--max-val-frames", type=int, default=64)


def add_prior_arguments(parser: argparse.ArgumentParser) -> None:
    _common(parser)


def add_completion_arguments(parser: argparse.ArgumentParser) -> None:
    _common(parser)
    parser.add_argument("--prior", type=Path, help="stage-1 run folder (from `aispo train-prior`), or a stage-2 "
                                                   "model whose shape encoder is taken (a tiny model for a small "
                                                   "run); with --init it replaces the initial model's shape encoder")


def _run(stage: str, args: argparse.Namespace) -> int:
    for name in ("epochs", "max_steps", "batch_size", "workers", "checkpoint_every"):
        value = getattr(args, name)
        if value is not None and value < (0 if name == "workers" else 1):
            raise ValueError(f"--{name.replace('_', '-')} must be positive, got {value}")
    from ..train.engine import Trainer, TrainOptions

    opts = TrainOptions(
        stage=stage, config=args.config, data=args.data, out=args.out, prior=getattr(args, "prior", None),
        init=args.init, resume=args.resume, epochs=args.epochs, max_steps=args.max_steps, batch_size=args.batch_size,
        lr=args.lr, workers=args.workers, device=args.device, amp=args.amp,
        checkpoint_every=args.checkpoint_every, val_split=args.val_split or None, val_data=args.val_data,
        max_val_frames=args.max_val_frames,
    )
    result = Trainer(opts).fit()
    print(f"{stage}: {result['steps']} steps, final loss {result['final_loss']:.4f}, model in {result['model']}")
    return 0


def run_prior(args: argparse.Namespace) -> int:
    return _run("prior", args)


def run_completion(args: argparse.Namespace) -> int:
    return _run("completion", args)


def run_segmentation(args: argparse.Namespace) -> int:
    return _run("segmentation", args)


def run_snapshot(args: argparse.Namespace) -> int:
    from ..train.engine import snapshot

    out = snapshot(args.run_folder, args.out, args.step)
    print(f"wrote {out} from {args.run_folder} (step {args.step if args.step is not None else 'latest'})")
    return 0


def register(commands, common) -> None:
    prior = commands.add_parser("train-prior", parents=[common], help="stage 1: train the shape-prior autoencoder",
                                description="stage 1: train the shape-prior autoencoder")
    add_prior_arguments(prior)
    prior.set_defaults(run=run_prior)
    completion = commands.add_parser("train", parents=[common],
                                     help="stage 2: train the full network on a frozen shape prior",
                                     description="stage 2: train the full network on a frozen shape prior")
    add_completion_arguments(completion)
    completion.set_defaults(run=run_completion)
    segmenter = commands.add_parser("train-segmenter", parents=[common],
                                    help="train the transparent/specular mask predictor (config: segmenter)",
                                    description="train the transparent/specular mask predictor (config: segmenter)")
    _common(segmenter)
    segmenter.set_defaults(run=run_segmentation)
    about = ("a model folder from a run's checkpoint (its moving average, when the run keeps one), "
             "while the run goes on")
    snap = commands.add_parser("snapshot", parents=[common], help=about, description=about)
    snap.add_argument("--run", dest="run_folder", required=True, type=Path,
                      help="run folder (from aispo train, train-prior, train-segmenter)")
    snap.add_argument("--out", required=True, type=Path, help="model folder to write (for --checkpoint)")
    snap.add_argument("--step", type=int, help="the checkpoint's step (default: the newest)")
    snap.set_defaults(run=run_snapshot)
