"""Load Mitsuba 3 in its `llvm_ad_rgb` variant, with a deliberate Dr.Jit kernel cache and clear errors.

Dr.Jit writes compiled kernels under `$HOME/.drjit` unless DRJIT_CACHE_DIR is set; a process started with
a throw-away HOME would recompile everything, so the cache goes to `$AISPO_CACHE_DIR/drjit`, or
`$XDG_CACHE_HOME/aispo/drjit`, or `~/.cache/aispo/drjit`. Must run before drjit is first imported.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from types import ModuleType

from ..cache import cache_root

VARIANT = "llvm_ad_rgb"
LLVM_FIX = ("install LLVM >= 15 that Dr.Jit can load: `apt-get install -y libllvm19` (the project's "
            "`make setup` does this), or point DRJIT_LIBLLVM_PATH at a libLLVM.so")


class RendererUnavailable(RuntimeError):
    """Mitsuba or its LLVM backend cannot be used on this machine; the message says how to fix it."""


def drjit_cache_dir() -> Path:
    """Where Dr.Jit keeps its kernel cache for AISPO (DRJIT_CACHE_DIR wins when already set)."""
    if os.environ.get("DRJIT_CACHE_DIR"):
        return Path(os.environ["DRJIT_CACHE_DIR"])
    return cache_root() / "drjit"


def load_mitsuba(threads: int | None = None) -> ModuleType:
    """Import mitsuba, select `llvm_ad_rgb`, and return the module.

    threads: Dr.Jit worker threads (None = all cores); set per process when several workers share a machine.
    Raises RendererUnavailable (with the fix) when mitsuba is not installed or LLVM cannot be loaded.
    """
    if "drjit" not in sys.modules:
        cache = drjit_cache_dir()
        cache.mkdir(parents=True, exist_ok=True)
        os.environ["DRJIT_CACHE_DIR"] = str(cache)
    try:
        import drjit as dr
        import mitsuba as mi
    except ImportError as err:
        raise RendererUnavailable(f"cannot import mitsuba/drjit ({err}); install the extra: "
                                  "pip install 'aispo[synth]' (mitsuba==3.9.1, drjit==1.5.0)") from None
    if not dr.has_backend(dr.JitBackend.LLVM):
        path = os.environ.get("DRJIT_LIBLLVM_PATH")
        where = f" (DRJIT_LIBLLVM_PATH={path})" if path else ""
        raise RendererUnavailable(f"Dr.Jit cannot load the LLVM library{where}, which Mitsuba's "
                                  f"{VARIANT} variant needs: {LLVM_FIX}")
    try:
        mi.set_variant(VARIANT)
    except (ImportError, AttributeError) as err:
        raise RendererUnavailable(f"Mitsuba variant {VARIANT} is unavailable ({err}): {LLVM_FIX}") from None
    if threads is not None:
        dr.set_thread_count(max(1, int(threads)))
    return mi
