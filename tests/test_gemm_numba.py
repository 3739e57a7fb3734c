"""The compiled update's matrix product: every transpose and beta, both dtypes, on the BLAS it binds
and on the np.dot fallback a numpy without a C BLAS gets."""

from __future__ import annotations

import ctypes
import functools

import numpy as np
import pytest

pytest.importorskip("numba", reason="the compiled update needs numba (the nav extra)")

import numba  # noqa: E402

from agents.population import gemm_numba  # noqa: E402

CASES = [
    (m, k, n, ta, tb)
    for (m, k, n) in ((7, 5, 3), (1, 4, 6), (5, 3, 1), (6, 1, 1), (1, 1, 1))
    for ta in (False, True)
    for tb in (False, True)
]


def _operands(rng, m, k, n, ta, tb, dtype):
    a = rng.standard_normal((k, m) if ta else (m, k)).astype(dtype)
    b = rng.standard_normal((n, k) if tb else (k, n)).astype(dtype)
    c = rng.standard_normal((m, n)).astype(dtype)
    expected = (a.T if ta else a).astype(np.float64) @ (b.T if tb else b).astype(np.float64)
    return a, b, c, expected


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("m,k,n,ta,tb", CASES)
def test_gemm_is_the_product_of_the_transposed_operands(m, k, n, ta, tb, dtype):
    rng = np.random.default_rng(m * 100 + k * 10 + n)
    a, b, c, expected = _operands(rng, m, k, n, ta, tb, dtype)
    before = c.astype(np.float64)
    tol = 1e-5 if dtype == np.float32 else 1e-12
    gemm_numba.gemm(a, b, c, ta, tb, 1)
    np.testing.assert_allclose(c, expected + before, rtol=tol, atol=tol)
    c[:] = np.nan  # beta 0 never reads c (cblas's rule; np.empty buffers hold anything)
    gemm_numba.gemm(a, b, c, ta, tb, 0)
    np.testing.assert_allclose(c, expected, rtol=tol, atol=tol)


def test_mixed_dtypes_are_refused_not_read_as_the_wrong_width():
    a, b, c = np.ones((2, 3)), np.ones((3, 4), dtype=np.float32), np.ones((2, 4))
    with pytest.raises(TypeError, match="one dtype"):
        gemm_numba.gemm(a, b, c, False, False, 0)


def test_numpy_wheels_bind_their_own_openblas_not_the_fallback():
    blas = np.__config__.CONFIG["Build Dependencies"]["blas"]
    if blas.get("name") != "scipy-openblas":
        pytest.skip(f"numpy here is built on {blas.get('name')!r}, not its wheels' scipy-openblas")
    assert gemm_numba.SOURCE.startswith("openblas "), gemm_numba.SOURCE


@functools.cache
def _fallback(dtype, prefix):
    """The fallback compiled once per dtype (a cfunc compiles in seconds)."""
    real = ctypes.c_float if dtype == np.float32 else ctypes.c_double
    i64, vp = ctypes.c_int64, ctypes.c_void_p
    compiled = numba.cfunc(gemm_numba.SIGNATURES[prefix + "gemm"])(gemm_numba.FALLBACKS["gemm"](dtype))
    proto = ctypes.CFUNCTYPE(None, i64, i64, i64, i64, i64, i64, real, vp, i64, vp, i64, real, vp, i64)
    return compiled, proto(compiled.address)


@pytest.mark.parametrize("dtype,prefix", [(np.float32, "s"), (np.float64, "d")])
@pytest.mark.parametrize("m,k,n,ta,tb", CASES)
def test_the_np_dot_fallback_follows_cblas(m, k, n, ta, tb, dtype, prefix):
    _, call = _fallback(dtype, prefix)
    rng = np.random.default_rng(7)
    a, b, c, expected = _operands(rng, m, k, n, ta, tb, dtype)
    flag = {False: gemm_numba.NO_TRANS, True: gemm_numba.TRANS}
    for beta, base in ((1.0, c.astype(np.float64)), (0.0, 0.0)):
        if beta == 0:
            c[:] = np.nan
        call(gemm_numba.ROW_MAJOR, flag[ta], flag[tb], m, n, k, 1.0, a.ctypes.data, a.shape[1], b.ctypes.data,
             b.shape[1], beta, c.ctypes.data, n)  # fmt: skip
        tol = 1e-5 if dtype == np.float32 else 1e-12
        np.testing.assert_allclose(c, expected + base, rtol=tol, atol=tol)


@pytest.mark.parametrize("dtype,prefix", [(np.float32, "s"), (np.float64, "d")])
@pytest.mark.parametrize("trans", [False, True])
def test_the_np_dot_fallback_of_gemv_follows_cblas(trans, dtype, prefix):
    compiled = numba.cfunc(gemm_numba.SIGNATURES[prefix + "gemv"])(gemm_numba.FALLBACKS["gemv"](dtype))
    real = ctypes.c_float if dtype == np.float32 else ctypes.c_double
    i64, vp = ctypes.c_int64, ctypes.c_void_p
    call = ctypes.CFUNCTYPE(None, i64, i64, i64, i64, real, vp, i64, vp, i64, real, vp, i64)(compiled.address)
    rng = np.random.default_rng(3)
    a = rng.standard_normal((4, 6)).astype(dtype)
    op = a.T if trans else a
    x = rng.standard_normal(op.shape[1]).astype(dtype)
    y = rng.standard_normal(op.shape[0]).astype(dtype)
    expected = op.astype(np.float64) @ x + 0.5 * y
    flag = gemm_numba.TRANS if trans else gemm_numba.NO_TRANS
    call(gemm_numba.ROW_MAJOR, flag, 4, 6, 1.0, a.ctypes.data, 6, x.ctypes.data, 1, 0.5, y.ctypes.data, 1)
    tol = 1e-5 if dtype == np.float32 else 1e-12
    np.testing.assert_allclose(y, expected, rtol=tol, atol=tol)
