"""Matrix products for the compiled update: ``gemm``, C's row-major GEMM called from numba code.

numba's ``np.dot`` calls the BLAS that scipy ships (``scipy.linalg.cython_blas``, an older
OpenBLAS in scipy's wheels) through its Fortran entry points. The OpenBLAS numpy ships exposes
the C interface (``cblas_?gemm``, with the transposes as
flags, and ``cblas_?gemv`` for one row or column). Measured on this project's machine, the
Pendulum update (400-300 networks, batch 256) runs 8-10 % faster on it than on ``np.dot``, in
paired rounds. Where that library is not found (numpy built on another BLAS), the same symbols
are small numba functions over ``np.dot``, so the compiled update, cached on disk, runs everywhere.

numba's on-disk cache of a caller (``update_numba``) checks the caller's own file only: after an
edit here, touch ``update_numba.py`` (or clear its ``__pycache__``) so the update recompiles.

The symbols are bound by name (``llvmlite.binding.add_symbol``) before any function that calls it
is compiled or loaded from numba's cache; its names carry this package's prefix.
"""

from __future__ import annotations

import ctypes

import llvmlite.binding as llvm
import numba
import numpy as np
from numba import types
from threadpoolctl import ThreadpoolController

ROW_MAJOR, NO_TRANS, TRANS = 101, 111, 112
_i64, _vp = types.int64, types.voidptr


def _gemm_signature(real):
    """cblas_?gemm with 64-bit integers: order, trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc."""
    return types.void(_i64, _i64, _i64, _i64, _i64, _i64, real, _vp, _i64, _vp, _i64, real, _vp, _i64)


def _gemv_signature(real):
    """cblas_?gemv with 64-bit integers: order, trans, m, n, alpha, a, lda, x, incx, beta, y, incy."""
    return types.void(_i64, _i64, _i64, _i64, real, _vp, _i64, _vp, _i64, real, _vp, _i64)


REALS = {"s": (types.float32, np.float32), "d": (types.float64, np.float64)}
SIGNATURES = {
    f"{p}{routine}": signature(real)
    for p, (real, _) in REALS.items()
    for routine, signature in (("gemm", _gemm_signature), ("gemv", _gemv_signature))
}
NAMES = {routine: f"fuzzynav_cblas_{routine}64" for routine in SIGNATURES}
_sgemm, _dgemm, _sgemv, _dgemv = (
    types.ExternalFunction(NAMES[r], SIGNATURES[r]) for r in ("sgemm", "dgemm", "sgemv", "dgemv")
)


def _gemm_fallback(dtype):
    """cblas_?gemm's arithmetic over np.dot, for a numpy without a 64-bit-integer C BLAS."""

    def gemm(order, trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc):
        A = numba.carray(a, (k, lda) if trans_a == TRANS else (m, lda), dtype)
        B = numba.carray(b, (n, ldb) if trans_b == TRANS else (k, ldb), dtype)
        C = numba.carray(c, (m, ldc), dtype)
        op_a = np.ascontiguousarray(A[:, :m].T if trans_a == TRANS else A[:, :k])
        op_b = np.ascontiguousarray(B[:, :k].T if trans_b == TRANS else B[:, :n])
        product = np.dot(op_a, op_b)
        for i in range(m):
            for j in range(n):
                C[i, j] = alpha * product[i, j] + (beta * C[i, j] if beta != 0 else 0)

    return gemm


def _gemv_fallback(dtype):
    """cblas_?gemv's arithmetic (unit strides) over np.dot."""

    def gemv(order, trans, m, n, alpha, a, lda, x, incx, beta, y, incy):
        A = numba.carray(a, (m, lda), dtype)[:, :n]
        op_a = np.ascontiguousarray(A.T if trans == TRANS else A)
        X = numba.carray(x, op_a.shape[1], dtype)
        Y = numba.carray(y, op_a.shape[0], dtype)
        product = np.dot(op_a, X)
        for i in range(Y.size):
            Y[i] = alpha * product[i] + (beta * Y[i] if beta != 0 else 0)

    return gemv


FALLBACKS = {"gemm": _gemm_fallback, "gemv": _gemv_fallback}


def _numpy_cblas() -> tuple[dict[str, int], str] | None:
    """Addresses of the 64-bit-integer ``cblas_?gem?`` in a loaded OpenBLAS, and a name for it: numpy's
    own wheels ship one (``scipy_cblas_?gem?64_`` from numpy 2, ``cblas_?gem?64_`` before)."""
    for lib in ThreadpoolController().lib_controllers:
        if lib.user_api != "blas":
            continue
        try:
            handle = ctypes.CDLL(lib.filepath)
        except OSError:
            continue
        for prefix in ("scipy_cblas_", "cblas_"):
            try:
                found = {r: getattr(handle, f"{prefix}{r}64_") for r in SIGNATURES}
                break
            except AttributeError:
                found = None
        if found is None:
            continue
        addresses = {r: ctypes.cast(f, ctypes.c_void_p).value for r, f in found.items()}
        return addresses, f"{lib.internal_api} {lib.version} (cblas, {lib.filepath.rsplit('/', 1)[-1]})"
    return None


def _bind() -> str:
    found = _numpy_cblas()
    if found is not None:
        addresses, source = found
    else:
        addresses = {
            r: numba.cfunc(SIGNATURES[r], cache=True)(FALLBACKS[r[1:]](REALS[r[0]][1])).address for r in SIGNATURES
        }
        source = "numba's np.dot (no C BLAS with 64-bit integers found)"
    for r, address in addresses.items():
        llvm.add_symbol(NAMES[r], address)
    return source


SOURCE = _bind()
"""Which BLAS ``gemm`` calls, in words (the benchmark prints it)."""


@numba.njit(cache=True, nogil=True)
def gemm(a, b, c, trans_a, trans_b, beta):
    """c = op(a) @ op(b) + beta * c, where op transposes when asked; a, b and c C-contiguous.
    A product with one row or one column is a matrix-vector product (gemv): gemm packs its
    operands first, which at one row (acting on one observation) costs more than the product."""
    if a.itemsize != c.itemsize or b.itemsize != c.itemsize:
        raise TypeError("gemm: a, b and c must share one dtype (float32 or float64)")
    m, n = c.shape
    k = a.shape[0] if trans_a else a.shape[1]
    lda, ldb, pa, pb, pc = a.shape[1], b.shape[1], a.ctypes.data, b.ctypes.data, c.ctypes.data
    single = c.itemsize == 4  # float32 (numba cannot compare dtypes)
    if m == 1 or n == 1:
        if m == 1:  # c's row = op(b)^T applied to a's k values (contiguous whatever trans_a)
            matrix, ld, vector = pb, ldb, pa
            rows, cols, flag = (n, k, NO_TRANS) if trans_b else (k, n, TRANS)
        else:  # c's column = op(a) applied to b's k values (contiguous whatever trans_b); c's stride is 1
            matrix, ld, vector = pa, lda, pb
            rows, cols, flag = (k, m, TRANS) if trans_a else (m, k, NO_TRANS)
        if single:
            _sgemv(ROW_MAJOR, flag, rows, cols, np.float32(1), matrix, ld, vector, 1, np.float32(beta), pc, 1)
        else:
            _dgemv(ROW_MAJOR, flag, rows, cols, 1.0, matrix, ld, vector, 1, float(beta), pc, 1)
        return
    flag_a = TRANS if trans_a else NO_TRANS
    flag_b = TRANS if trans_b else NO_TRANS
    if single:
        _sgemm(ROW_MAJOR, flag_a, flag_b, m, n, k, np.float32(1), pa, lda, pb, ldb, np.float32(beta), pc, n)
    else:
        _dgemm(ROW_MAJOR, flag_a, flag_b, m, n, k, 1.0, pa, lda, pb, ldb, float(beta), pc, n)
