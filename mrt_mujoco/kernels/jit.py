"""The numba types and decorator the kernels share (imported only when numba is selected).

Inputs are declared as read-only arrays of any layout, so that views, strided slices and the
observation's read-only arrays pass without a copy; arrays a kernel returns are C-contiguous.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numba
from numba import types

F8 = types.float64
I8 = types.int64
B1 = types.boolean
U1 = types.uint8


def ro(dtype: Any, ndim: int) -> types.Array:
    """A read-only array argument of any layout."""
    return types.Array(dtype, ndim, "A", readonly=True)


def rw(dtype: Any, ndim: int) -> types.Array:
    """An array argument the kernel writes in place."""
    return types.Array(dtype, ndim, "A")


def out(dtype: Any, ndim: int) -> types.Array:
    """An array the kernel allocates and returns."""
    return types.Array(dtype, ndim, "C")


R1, R2, R3 = ro(F8, 1), ro(F8, 2), ro(F8, 3)
W1, W2 = rw(F8, 1), rw(F8, 2)
O1, O2 = out(F8, 1), out(F8, 2)
RB1, RB2 = ro(B1, 1), ro(B1, 2)
OB1, OB2 = out(B1, 1), out(B1, 2)


def kernel(signature: Any) -> Callable[[Callable[..., Any]], Any]:
    """Compile at import for ``signature``, cached on disk; numpy's floating-point semantics
    (a division by zero gives inf or NaN, as in the numpy reference, instead of raising);
    no fast-math, so every operation rounds as IEEE 754 says."""
    return numba.njit(signature, cache=True, error_model="numpy", nogil=True)


def drop_stale_cache(module_file: str, compiled_in: tuple[str, ...]) -> None:
    """Drop the on-disk cache of a kernel module that compiles in kernels of other files
    (``compiled_in``, names in this folder): numba's cache checks only the stamp of the
    module's own file, so its cached code goes when one of those files is newer."""
    here = Path(module_file).resolve()
    newest = max((here.parent / name).stat().st_mtime for name in compiled_in)
    for cached in (here.parent / "__pycache__").glob(f"{here.stem}.*.nb[ic]"):
        if cached.stat().st_mtime < newest:
            cached.unlink(missing_ok=True)
