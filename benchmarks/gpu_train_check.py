"""GPU check of the paper preset's stage-2 training step: 50 steps at batch 16 with bf16 autocast.

    python benchmarks/gpu_train_check.py [--steps 50] [--batch 16]

Reports the median step time and the peak GPU memory, and writes benchmarks/results/gpu_train_check.json.
The inputs are random tensors of the real shapes (the timing does not depend on their values); the RGB and
shape-prior encoders are frozen as in the paper, so this is the step a DREDS run would take.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

import torch

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

import aispo  # noqa: E402
from aispo.losses import completion_loss  # noqa: E402
from aispo.runtime import git_commit, machine_info  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--preset", default="paper")
    parser.add_argument("--steps", type=int, default=50)
    parser.add_argument("--batch", type=int, default=16)
    parser.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results" / "gpu_train_check.json")
    args = parser.parse_args(argv)
    if not torch.cuda.is_available():
        print("no CUDA device: this check needs a GPU", file=sys.stderr)
        return 2
    device = torch.device("cuda")
    torch.manual_seed(0)
    model = aispo.create_model(args.preset).to(device).train()
    size = model.cfg.input.size[0]  # a square batch of the preset's short side
    params = [p for p in model.parameters() if p.requires_grad]
    optimizer = torch.optim.AdamW(params, lr=aispo.load_config(args.preset).train.lr)
    b = args.batch
    rgb = torch.rand(b, 3, size, size, device=device)
    raw = 0.3 + torch.rand(b, 1, size, size, device=device)
    gt = raw.clone()
    raw[:, :, size // 3: size // 2, size // 3: size // 2] = 0
    mask = torch.zeros(b, 1, size, size, device=device)
    mask[:, :, size // 3: size // 2, size // 3: size // 2] = 1
    torch.cuda.reset_peak_memory_stats()
    times, losses = [], []
    for _ in range(args.steps):
        torch.cuda.synchronize()
        start = time.perf_counter()
        with torch.autocast("cuda", dtype=torch.bfloat16):
            loss = completion_loss(model(rgb, raw, mask).float(), gt, mask)["loss"]
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(params, 1.0)
        optimizer.step()
        torch.cuda.synchronize()
        times.append(time.perf_counter() - start)
        losses.append(float(loss))
    result = {
        "benchmark": "gpu_train_check", "preset": args.preset, "batch": b, "steps": args.steps, "dtype": "bf16",
        "median_step_s": statistics.median(times[5:]), "first_step_s": times[0],
        "samples_per_s": b / statistics.median(times[5:]),
        "peak_memory_gib": torch.cuda.max_memory_allocated() / 2**30,
        "loss_first_last": [losses[0], losses[-1]], "parameters": model.count_parameters(),
        "machine": machine_info(), "commit": git_commit(),
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"{args.preset} batch {b} bf16: {result['median_step_s'] * 1000:.0f} ms/step, "
          f"{result['peak_memory_gib']:.1f} GiB peak -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
