"""Does int8 pay on this CPU? The bundled AISPO's ONNX model quantised by ONNX Runtime, timed and scored.

    python benchmarks/onnx_int8.py [--checkpoint src/aispo/checkpoints/aispo-tiny-synth] [--runs 15]
        [--calibration synthetic:data/varied2] [--json benchmarks/results/onnx_int8.json]

Variants of the folder's model.onnx: float32 as exported; `quant_pre_process` alone (ONNX Runtime's graph
optimisation and shape inference, still float32); dynamic int8 (weights of MatMul / Gemm, activations quantised
per call); static int8 in QDQ form (Conv, MatMul, Gemm; activations calibrated on 16 validation frames of
`--calibration`, per-channel weights). Each is timed at 256² and at 240x320 (batch 1, 2 threads, the variants
interleaved round by round so that a noisy neighbour hits them alike; each variant's timed call follows an
untimed one, as ONNX Runtime's threads spin a while after a call and would slow the next variant's first) and
run on the real D435 frames through `DepthCompleter(backend="onnxruntime")`: object MAE / δ1.05 and the largest
depth difference from float32.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import record  # noqa: E402
from frames import REAL_D435  # noqa: E402

from aispo import atomic, preprocess  # noqa: E402
from aispo.backends import ONNX_NAME, OnnxNetwork  # noqa: E402
from aispo.bundled import bundled  # noqa: E402
from aispo.checkpoint import CONFIG_NAME, read_checkpoint_config  # noqa: E402
from aispo.data import open_data_spec, open_dataset  # noqa: E402
from aispo.evaluate import evaluate  # noqa: E402
from aispo.infer import DepthCompleter  # noqa: E402

SIZES = ((256, 256), (240, 320))


def variants(source: Path, work: Path, calibration: str, input_spec) -> dict[str, Path]:
    """name -> a checkpoint folder (config.json + model.onnx) for each variant."""
    from onnxruntime.quantization import (
        CalibrationDataReader,
        QuantFormat,
        QuantType,
        quantize_dynamic,
        quantize_static,
    )
    from onnxruntime.quantization.shape_inference import quant_pre_process

    frames = open_data_spec(calibration, split="val")

    class Frames(CalibrationDataReader):
        def __init__(self):
            self.picked = iter(np.linspace(0, len(frames) - 1, 16).astype(int))

        def get_next(self):
            i = next(self.picked, None)
            if i is None:
                return None
            f = frames[int(i)]
            return preprocess.to_network(f.rgb, f.raw_depth, f.mask, input_spec).arrays()

    pre = work / "pre.onnx"
    quant_pre_process(str(source / ONNX_NAME), str(pre), skip_symbolic_shape=True)
    made = {"float32": source / ONNX_NAME, "float32, pre-processed": pre}
    made["int8 dynamic"] = work / "dynamic.onnx"
    quantize_dynamic(str(pre), str(made["int8 dynamic"]), weight_type=QuantType.QInt8,
                     op_types_to_quantize=["MatMul", "Gemm"])
    made["int8 static QDQ"] = work / "static.onnx"
    quantize_static(str(pre), str(made["int8 static QDQ"]), Frames(), quant_format=QuantFormat.QDQ,
                    activation_type=QuantType.QUInt8, weight_type=QuantType.QInt8,
                    op_types_to_quantize=["Conv", "MatMul", "Gemm"], per_channel=True)
    return variant_folders(made, source, work)


def variant_folders(models: dict[str, Path], config: Path, work: Path) -> dict[str, Path]:
    """name -> a checkpoint folder under `work` holding the config.json of the folder `config` and that model."""
    folders = {}
    for i, (name, onnx_file) in enumerate(models.items()):
        folder = work / f"variant{i}"
        folder.mkdir()
        shutil.copyfile(config / CONFIG_NAME, folder / CONFIG_NAME)
        shutil.copyfile(onnx_file, folder / ONNX_NAME)
        folders[name] = folder
    return folders


def timings(folders: dict[str, Path], runs: int, with_fill: bool) -> dict[str, dict[str, float]]:
    """Median and min ms per variant and size; the variants take turns within every round."""
    rng = np.random.default_rng(0)
    out = {}
    for h, w in SIZES:
        arrays = {"rgb": rng.random((1, 3, h, w), dtype=np.float32),
                  "raw_depth": (0.4 + 0.6 * rng.random((1, 1, h, w))).astype(np.float32),
                  "mask": np.zeros((1, 1, h, w), np.float32)}
        arrays["mask"][..., h // 3: h // 2, w // 3: w // 2] = 1
        if with_fill:
            arrays["fill"] = arrays["raw_depth"].copy()
        networks = {name: OnnxNetwork(folder / ONNX_NAME, threads=2) for name, folder in folders.items()}
        times = {name: [] for name in networks}
        for round_ in range(runs + 1):
            for name, network in networks.items():
                network(arrays)  # untimed: the last variant's idle threads still spin meanwhile
                start = time.perf_counter()
                network(arrays)
                if round_ >= 1:  # one warm-up round
                    times[name].append(1000 * (time.perf_counter() - start))
        for name, ts in times.items():
            out.setdefault(name, {})[f"{h}x{w}"] = {"median_ms": round(statistics.median(ts), 2),
                                                     "min_ms": round(min(ts), 2)}
    return out


def real_scores(folders: dict[str, Path], reference: str = "float32") -> dict[str, dict]:
    """Object MAE / δ1.05 of each variant on the real D435 frames and its largest depth difference from
    `reference`'s."""
    frames = open_dataset(REAL_D435, format="cleargrasp")
    depth, scores = {}, {}
    for name, folder in folders.items():
        completer = DepthCompleter.from_pretrained(folder, backend="onnxruntime", segmenter=None)
        depth[name] = [completer.complete(f.rgb, f.raw_depth, f.mask).depth for f in frames]
        by_frame = dict(zip((f.source["id"] for f in frames), depth[name]))
        result = evaluate(frames, lambda f, known=by_frame: known[f.source["id"]], name, "native", progress=False)
        diff = max(float(np.abs(a - b).max()) for a, b in zip(depth[name], depth[reference]))
        scores[name] = {"object": result["object"], f"max_abs_diff_from_{reference}_mm": round(1000 * diff, 2)}
    return scores


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--checkpoint", type=Path, default=None)
    parser.add_argument("--calibration", default="synthetic:data/varied2")
    parser.add_argument("--runs", type=int, default=15)
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "onnx_int8.json")
    args = parser.parse_args(argv)
    load_before = os.getloadavg()
    source = args.checkpoint or bundled("aispo-tiny-synth")
    _, config, _ = read_checkpoint_config(source)
    with tempfile.TemporaryDirectory() as tmp:
        folders = variants(source, Path(tmp), args.calibration, config.model.input)
        sizes = {name: (folder / ONNX_NAME).stat().st_size for name, folder in folders.items()}
        timed = timings(folders, args.runs, config.model.input.takes_fill)
        scored = real_scores(folders)
    rows = [{"variant": name, "file_mb": round(sizes[name] / 1e6, 1), **timed[name], **scored[name]}
            for name in folders]
    for r in rows:
        o = r["object"]
        print(f"{r['variant']:24s} {r['file_mb']:5.1f} MB  " + "  ".join(
            f"{s} {r[s]['median_ms']:6.1f} ms" for s in ("256x256", "240x320")) +
            f"  real D435 {1000 * o['mae']:.1f} mm / {o['delta_105']:.1f} %  max diff "
            f"{r['max_abs_diff_from_float32_mm']:.1f} mm")
    result = record("onnx_int8", load_before, checkpoint=str(source), calibration=args.calibration,
                    runs=args.runs, rows=rows)
    atomic.write_json(args.json, result, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
