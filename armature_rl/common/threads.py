"""One BLAS thread while the engine's batched 3x3 inverses run.

`kinematics.solve_ik` inverts thousands of 3x3 matrices per iteration
(`numpy.linalg.inv` on a stack: one LAPACK call per matrix).  OpenBLAS
hands each call to its thread pool, and on a machine whose other cores are
busy the pool's hand-offs cost far more than the 3x3 solve: a layout's reach
check took 6 to 7 s with two threads under a load of 2 to 4 and 0.9 s with
one (bench, docs/benchmark.md "Where the time goes: the engine").  A tiny system has
nothing to split, so one thread computes the same numbers, bit for bit.

The limit is set for the block and the caller's count put back after, so a
host (Blender, another add-on's numpy) keeps its own setting.  Where numpy's
BLAS is not an OpenBLAS this module can find (another build, another
platform), it does nothing.
"""

from __future__ import annotations

import contextlib
import ctypes
import glob
import os
from typing import Iterator

_API: tuple | None = None  # (get, set) of the OpenBLAS numpy loaded, () where none was found


def _openblas() -> tuple:
    """The get / set thread count functions of the OpenBLAS numpy uses, or () where not found."""
    global _API
    if _API is None:
        _API = ()
        import numpy
        root = os.path.dirname(numpy.__file__)
        # Where numpy's wheels keep their BLAS: Linux (numpy.libs), macOS (.dylibs), Windows (.libs).
        folders = [os.path.join(root, os.pardir, "numpy.libs"), os.path.join(root, ".dylibs"),
                   os.path.join(root, ".libs")]
        for path in sorted(p for folder in folders for p in glob.glob(os.path.join(folder, "*openblas*"))):
            try:
                library = ctypes.CDLL(path)
            except OSError:
                continue
            # Symbol names by build: numpy 2's scipy-openblas, numpy 1's 64-bit suffix, plain.
            for prefix, suffix in (("scipy_openblas", "64_"), ("scipy_openblas", ""), ("openblas", "64_"),
                                   ("openblas", "")):
                get = getattr(library, f"{prefix}_get_num_threads{suffix}", None)
                put = getattr(library, f"{prefix}_set_num_threads{suffix}", None)
                if get is not None and put is not None:
                    get.restype, put.argtypes = ctypes.c_int, [ctypes.c_int]
                    _API = (get, put)
                    return _API
    return _API


@contextlib.contextmanager
def one_blas_thread() -> Iterator[None]:
    """Run the block with numpy's OpenBLAS on one thread, the caller's count restored after."""
    api = _openblas()
    if not api:
        yield
        return
    get, put = api
    before = get()
    if before == 1:
        yield
        return
    put(1)
    try:
        yield
    finally:
        put(before)
