"""How the network runs: PyTorch or ONNX Runtime, behind one call.

Both take the named `(1, C, h, w)` float32 arrays of `aispo.preprocess.NetworkInputs.arrays()` (each network
reads the names it has) and return its float32 outputs by name (the network's `output_names`): "depth"
`(1, 1, h, w)` metres and, with a confidence head, "confidence" `(1, 1, h, w)` in [0, 1] for the completion
networks; "logits" `(1, 2, h, w)` for the segmenter. Each imports its library when built, so the ONNX Runtime path of
`aispo complete` never imports PyTorch or timm (start-up: `benchmarks/startup.py`).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import time
import uuid
from pathlib import Path

import numpy as np

from .cache import cache_root
from .checkpoint import CheckpointError

ONNX_NAME = "model.onnx"


class TorchNetwork:
    """An `nn.Module` (the AISPO network or a baseline) on `device`, under bf16 autocast when `bf16` (then its
    linear and convolution weights are stored in bf16, in place: `aispo.model.precision.cast_for_bf16`).
    `compile`: run its forward through `compiled_inference`. The first call compiles for one to three minutes
    on a 2-core CPU, and every new input size compiles again: worth it for a stream of same-size frames only."""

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
            self.forward = compiled_inference(self.model)

    def __call__(self, arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        import torch

        tensors = {name: torch.from_numpy(value).to(self.device) for name, value in arrays.items()
                   if name in self.takes}
        with torch.inference_mode(), torch.autocast(device_type=self.device.split(":")[0], dtype=torch.bfloat16,
                                                    enabled=self.bf16):
            outputs = self.forward(**tensors)
        return {name: out.float().cpu().numpy() for name, out in zip(self.output_names, outputs)}


def compiled_inference(model):
    """`model.inference` through `torch.compile` (inductor, static shapes). Inductor's `freezing` (weights folded
    in as constants, linear and convolution layers packed once for oneDNN) was measured against it and gave nothing
    more on this CPU: 1512.6 against 1517.0 ms for the paper preset in float32, 665.6 against 651.4 in bf16, the
    tiny one 65.9 / 65.7 and 37.5 / 37.9 (eager 1607.0 / 719.9 and 74.8 / 43.8; timed in rotation,
    `benchmarks/results/session38/compile_modes_zen5_s38.json`), so the weights stay the module's own."""
    import torch

    return torch.compile(model.inference, dynamic=False)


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
        def make_options():
            options = ort.SessionOptions()
            if threads:
                options.intra_op_num_threads = threads
            return options

        try:
            self.session = (cached_session(ort, path, make_options) if cache
                            else open_session(ort, path, make_options()))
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


def cached_session(ort, path: Path, make_options):
    """A session of `path` whose graph optimisation (~0.15 s of a ~0.25 s load of the tiny model on a 2-core CPU,
    in every new process) runs once per model file, ONNX Runtime version and CPU. The optimised graph is saved
    under `aispo.cache.cache_root()/onnxruntime` and loaded with the optimiser off. A fully optimised graph holds
    layouts for the CPU it was made on, so where the CPU can be identified (Linux: its model and instruction-set
    flags) that is part of the key, and a home folder shared by different machines keeps one graph for each;
    elsewhere the graph is saved after the CPU-independent rewrites only and the layout pass runs at each load.
    `make_options()` gives fresh `SessionOptions`. Whatever goes wrong with the cache (no home folder, a read-only
    or full disk, a broken entry) ends in an uncached session, never in an error of its own; an entry that does
    not load is deleted and rebuilt."""
    levels = ort.GraphOptimizationLevel
    cpu = _cpu_fingerprint()
    saved, at_load = ((levels.ORT_ENABLE_ALL, levels.ORT_DISABLE_ALL) if cpu
                      else (levels.ORT_ENABLE_EXTENDED, levels.ORT_ENABLE_ALL))

    def load_cached():
        options = make_options()
        options.graph_optimization_level = at_load
        return open_session(ort, cached, options)

    cached = _cache_path(ort, path, cpu or "portable")
    if cached is not None and cached.is_file():
        try:
            session = load_cached()
        except Exception:  # noqa: BLE001 - a truncated or stale entry: rebuilt below
            with contextlib.suppress(OSError):
                cached.unlink()
        else:
            with contextlib.suppress(OSError):
                os.utime(cached)  # pruning keeps the most recently used
            return session
    if cached is None:
        return open_session(ort, path, make_options())
    partial = cached.with_name(f"{cached.stem}.{uuid.uuid4().hex[:12]}.partial")
    options = make_options()
    options.graph_optimization_level = saved
    options.optimized_model_filepath = str(partial)
    options.log_severity_level = 3  # its warning that the graph is for this CPU: the key says which CPU
    try:
        session = open_session(ort, path, options)
        os.replace(partial, cached)  # a whole file or none: a killed process leaves only a .partial behind
        _prune(cached.parent)
    except Exception:  # noqa: BLE001 - the model itself is checked by the uncached load below
        with contextlib.suppress(OSError):
            partial.unlink()
        return open_session(ort, path, make_options())
    return session if cpu else load_cached()  # the portable graph still wants its layout pass


CACHE_ENTRIES = 8  # optimised graphs kept (the tiny model's is 17 MB); older ones are rebuilt when needed
STALE_PARTIAL_S = 3600  # a .partial this old belongs to a process that was killed


def _prune(folder: Path) -> None:
    entries = sorted(folder.glob("*.onnx"), key=lambda p: p.stat().st_mtime, reverse=True)
    stale = [p for p in folder.glob("*.partial") if time.time() - p.stat().st_mtime > STALE_PARTIAL_S]
    for old in entries[CACHE_ENTRIES:] + stale:
        old.unlink(missing_ok=True)


def _cache_path(ort, path: Path, cpu: str) -> Path | None:
    """The cache file of `path`, None when there can be none (no home folder, a folder that cannot be written).
    The key is the file's identity: a model retrained to the same size and copied with its old modification time
    (`cp -p`, `rsync -a`) still has a new inode change time, which no copying tool sets."""
    try:
        stat = path.stat()
        key = (f"{path.resolve()}|{stat.st_size}|{stat.st_mtime_ns}|{stat.st_ino}|{stat.st_ctime_ns}|"
               f"{ort.__version__}|{cpu}")
        folder = cache_root() / "onnxruntime"
        folder.mkdir(parents=True, exist_ok=True)
    except (OSError, RuntimeError):  # RuntimeError: Path.home() without HOME or a passwd entry
        return None
    if not os.access(folder, os.W_OK):
        return None
    return folder / f"{path.parent.name}-{hashlib.sha256(key.encode()).hexdigest()[:16]}.onnx"


def _cpu_fingerprint() -> str | None:
    """The CPU's model and instruction-set lines of /proc/cpuinfo (x86: model name, flags; Arm: CPU part,
    Features); None where there is no such file or it names neither."""
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        return None
    keys = ("model name", "flags", "cpu part", "features")
    wanted = {line.split(":")[0].strip().lower(): line for line in lines if line.lower().startswith(keys)}
    return "|".join(wanted[k] for k in sorted(wanted)) if {"flags", "features"} & set(wanted) else None
