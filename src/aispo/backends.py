"""How the network runs: PyTorch or ONNX Runtime, behind one call.

Both take the named `(1, C, h, w)` float32 arrays of `aispo.preprocess.NetworkInputs.arrays()` (each network
reads the names it has) and return its float32 outputs by name (the network's `output_names`): "depth"
`(1, 1, h, w)` metres and, with a confidence head, "confidence" `(1, 1, h, w)` in [0, 1] for the completion
networks; "logits" `(1, 2, h, w)` for the segmenter. Each imports its library when built, so the ONNX Runtime path of
`aispo complete` never imports PyTorch or timm (start-up: `benchmarks/startup.py`).
"""

from __future__ import annotations

import hashlib
import os
import platform
from pathlib import Path

import numpy as np

from .cache import cache_root
from .checkpoint import CheckpointError

ONNX_NAME = "model.onnx"


class TorchNetwork:
    """An `nn.Module` (the AISPO network or a baseline) on `device`, under bf16 autocast when `bf16` (then its
    linear and convolution weights are stored in bf16, in place: `aispo.model.precision.cast_for_bf16`).
    `compile`: run its forward through `torch.compile` (inductor, static shapes). The first call compiles for
    about a minute on a 2-core CPU, and every new input size compiles again; after that the tiny preset runs
    ~25-35 % faster (`benchmarks/latency.py --compile`): worth it for a stream of same-size frames only."""

    def __init__(self, model, device: str = "cpu", bf16: bool | None = None, compile: bool = False):
        import inspect

        from .model.precision import cast_for_bf16

        self.model = model.eval().to(device)
        self.device = device
        self.takes = list(inspect.signature(model.inference).parameters)  # the inputs this network reads
        self.output_names = model.output_names
        # bf16 by default on GPUs only: on a CPU, float32 is the function ONNX Runtime and every other CPU runs
        # (bf16 on an AMX CPU is ~2x faster and opt-in, bf16=True; models are validated in float32).
        self.bf16 = device.startswith("cuda") if bf16 is None else bf16
        if self.bf16:
            cast_for_bf16(self.model)  # in place: the weights autocast would otherwise cast on every call
        self.forward = self.model.inference
        if compile:
            import torch

            self.forward = torch.compile(self.model.inference, dynamic=False)

    def __call__(self, arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        import torch

        tensors = {name: torch.from_numpy(value).to(self.device) for name, value in arrays.items()
                   if name in self.takes}
        with torch.inference_mode(), torch.autocast(device_type=self.device.split(":")[0], dtype=torch.bfloat16,
                                                    enabled=self.bf16):
            outputs = self.forward(**tensors)
        return {name: out.float().cpu().numpy() for name, out in zip(self.output_names, outputs)}


class OnnxNetwork:
    """An ONNX Runtime session of an `aispo export` model on the CPU provider, float32. `cache`: keep ONNX
    Runtime's optimised graph of the model in `aispo.cache` (see `cached_session`)."""

    def __init__(self, path: str | Path, threads: int | None = None, cache: bool = True):
        try:
            import onnxruntime as ort
        except ImportError:
            raise CheckpointError("backend 'onnxruntime' needs the onnx extra: pip install 'aispo[onnx]'") from None
        path = Path(path)
        if not path.is_file():
            raise CheckpointError(f"{path.parent}: no {ONNX_NAME}; export one with `aispo export --checkpoint "
                                  f"DIR --out {path.parent}`")
        options = ort.SessionOptions()
        if threads:
            options.intra_op_num_threads = threads
        try:
            self.session = cached_session(ort, path, options) if cache else open_session(ort, path, options)
        except Exception as err:  # onnxruntime raises its own untyped errors for a corrupt file
            raise CheckpointError(f"{path}: not a loadable ONNX model (truncated or corrupt?): {err}") from None
        self.input_names = [i.name for i in self.session.get_inputs()]
        self.output_names = tuple(o.name for o in self.session.get_outputs())

    def __call__(self, arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        missing = [name for name in self.input_names if name not in arrays]
        if missing:
            raise ValueError(f"the ONNX model needs the input(s) {missing}")
        feeds = {name: np.ascontiguousarray(arrays[name], dtype=np.float32) for name in self.input_names}
        return dict(zip(self.output_names, self.session.run(list(self.output_names), feeds)))


def open_session(ort, path: Path, options):
    return ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])


def cached_session(ort, path: Path, options):
    """A session of `path` whose graph optimisation (~0.15 s of a 0.25 s load for the tiny model on a 2-core
    CPU, in every new process) runs once per model file, ONNX Runtime version and CPU: the optimised graph is
    saved under `aispo.cache.cache_root()/onnxruntime` and later loaded with the optimiser off. The graph is
    specific to the CPU it was optimised on (ONNX Runtime's blocked layouts), so the CPU is part of the key and
    a home folder shared by different machines keeps one graph for each. Any failure to use the cache falls
    back to an uncached session; a cached file that does not load is deleted and rebuilt."""
    cached = _cache_path(ort, path)
    if cached is not None and cached.is_file():
        options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_DISABLE_ALL
        try:
            session = open_session(ort, cached, options)
            os.utime(cached)  # the pruning below keeps the most recently used
            return session
        except Exception:  # noqa: BLE001 - a truncated or stale cache entry: rebuild it below
            cached.unlink(missing_ok=True)
        options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    if cached is None:
        return open_session(ort, path, options)
    partial = cached.with_name(f"{cached.stem}.{os.getpid()}.partial")
    options.optimized_model_filepath = str(partial)
    options.log_severity_level = 3  # ONNX Runtime warns that the saved graph is hardware specific: it is keyed so
    try:
        session = open_session(ort, path, options)
    except Exception:
        partial.unlink(missing_ok=True)
        raise
    try:
        os.replace(partial, cached)  # a whole file or none: a killed process leaves only a .partial behind
        _prune(cached.parent)
    except OSError:
        partial.unlink(missing_ok=True)
    return session


CACHE_ENTRIES = 8  # optimised graphs kept (the tiny model's is 17 MB); older ones are rebuilt when needed


def _prune(folder: Path) -> None:
    entries = sorted(folder.glob("*.onnx"), key=lambda p: p.stat().st_mtime, reverse=True)
    for old in entries[CACHE_ENTRIES:]:
        old.unlink(missing_ok=True)


def _cache_path(ort, path: Path) -> Path | None:
    """The cache file of `path` (None when the cache folder cannot be made)."""
    stat = path.stat()
    key = f"{path.resolve()}|{stat.st_size}|{stat.st_mtime_ns}|{ort.__version__}|{_cpu_fingerprint()}"
    folder = cache_root() / "onnxruntime"
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    if not os.access(folder, os.W_OK):
        return None
    return folder / f"{path.parent.name}-{hashlib.sha256(key.encode()).hexdigest()[:16]}.onnx"


def _cpu_fingerprint() -> str:
    """The CPU's model name and instruction-set flags (Linux), else what `platform` knows."""
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        return f"{platform.machine()}|{platform.processor()}"
    wanted = [line for line in lines if line.startswith(("model name", "flags"))][:2]
    return "|".join(wanted) or platform.machine()
