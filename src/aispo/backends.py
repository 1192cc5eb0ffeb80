"""How the network runs: PyTorch or ONNX Runtime, behind one call.

Both take the named `(1, C, h, w)` float32 arrays of `aispo.preprocess.NetworkInputs.arrays()` (each network
reads the names it has) and return its float32 outputs by name (the network's `output_names`): "depth"
`(1, 1, h, w)` metres and, with a confidence head, "confidence" `(1, 1, h, w)` in [0, 1] for the completion
networks; "logits" `(1, 2, h, w)` for the segmenter. Each imports its library when built, so the ONNX Runtime path of
`aispo complete` never imports PyTorch or timm (start-up: `benchmarks/startup.py`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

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
    """An ONNX Runtime session of an `aispo export` model on the CPU provider, float32."""

    def __init__(self, path: str | Path, threads: int | None = None):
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
            self.session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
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
