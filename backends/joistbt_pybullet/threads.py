"""Keep numpy's OpenBLAS to one thread: the simulator is single-core by design, and on a
shared machine OpenBLAS's worker threads spin after every small matrix product, burning
CPU the physics needs (measured here: 2.2 s instead of 4.7 s of CPU for the same run)."""

from __future__ import annotations

import contextlib
import ctypes
from pathlib import Path

import numpy as np

_SETTERS = ("scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads_64_",
            "openblas_set_num_threads64_", "openblas_set_num_threads")


def limit_blas_threads(n: int = 1) -> bool:
    """Set numpy's bundled OpenBLAS to ``n`` threads; False when no OpenBLAS was found."""
    folder = Path(np.__file__).resolve().parent.parent / "numpy.libs"
    for lib_path in sorted(folder.glob("*openblas*")):
        with contextlib.suppress(OSError):
            lib = ctypes.CDLL(str(lib_path))
            for name in _SETTERS:
                if hasattr(lib, name):
                    getattr(lib, name)(ctypes.c_int(n))
                    return True
    return False
