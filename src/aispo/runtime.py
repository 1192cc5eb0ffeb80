"""Facts about the machine and the checkout, for run folders and benchmark results."""

from __future__ import annotations

import os
import platform
import subprocess
from functools import lru_cache
from pathlib import Path

import torch


@lru_cache(maxsize=1)
def cpu_has_amx() -> bool:
    """Intel AMX (bf16 tiles): bf16 matmuls run ~6x faster than fp32 on such CPUs."""
    try:
        return "amx_bf16" in Path("/proc/cpuinfo").read_text()
    except OSError:
        return False


@lru_cache(maxsize=1)
def cpu_bf16_instructions() -> list[str]:
    """The CPU's native bf16 instruction sets (`amx_bf16` on Intel Xeons since Sapphire Rapids, `avx512_bf16` on
    AMD Zen 4/5 among others): without any, PyTorch emulates bf16 on a CPU, ~10x slower than float32."""
    try:
        flags = next((line.split(":", 1)[1].split() for line in Path("/proc/cpuinfo").read_text().splitlines()
                      if line.startswith("flags")), [])
    except OSError:
        return []
    return [name for name in ("amx_bf16", "avx512_bf16") if name in flags]


def git_commit() -> str:
    """Short commit of the checkout this package runs from, "-dirty" when tracked files changed."""
    here = Path(__file__).parent
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                cwd=here, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                               text=True, cwd=here).stdout.strip()
        return commit + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def machine_info() -> dict:
    cpu = platform.processor()
    try:
        fields = dict(line.split(":", 1) for line in Path("/proc/cpuinfo").read_text().split("\n\n")[0].splitlines()
                      if ":" in line)
        fields = {key.strip(): value.strip() for key, value in fields.items()}
        # "AMD EPYC" alone names several generations: the family and model tell them apart (26/2: Zen 5)
        cpu = f"{fields['model name']} (family {fields.get('cpu family', '?')}, model {fields.get('model', '?')})"
    except (OSError, KeyError, ValueError):
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "amx": cpu_has_amx(),
        "bf16_instructions": cpu_bf16_instructions(),
        "torch_threads": torch.get_num_threads(),
        "gpu": torch.cuda.get_device_name() if torch.cuda.is_available() else None,
        "python": platform.python_version(),
        "torch": torch.__version__,
        "load_average": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
    }
