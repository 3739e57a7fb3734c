"""The rulebook compiler: a checked Rulebook in, a vectorised Kernel out.

    kernel = fuzzyc.compile(rulebook)                 # numpy, defuzz="matlab", float64
    kernel(X)                                         # X [B, n_inputs] -> [B] or [B, n_outputs]
    kernel(linear_speed=v, angular_speed=w, obstacle_distance=d)

Stages: ``plan`` (index tables, built once) -> ``lowered`` (the plan as flat tables with named
fields) -> an interpreter over them: the compiled loop (``loop_numba``) where it covers the
tables, else the vectorised numpy interpreter (``interpret_numpy``) -> Kernel.
``backend="torch"`` builds a differentiable kernel over the same tables instead
(``interpret_torch``).
"""

from __future__ import annotations

from fuzzyc.checker import require_checked
from fuzzyc.compiler import lowered
from fuzzyc.compiler.kernel import InputError, Kernel
from fuzzyc.compiler.plan import PlanError, build_plan

__all__ = ["compile", "InputError", "Kernel", "PlanError"]

DEFUZZ_MODES = ("matlab", "exact")


def compile(rulebook, backend: str = "numpy", defuzz: str = "matlab", dtype=None, jit: bool | None = None):
    """Compile ``rulebook`` into a Kernel (see the module docstring). A rulebook ``fuzzyc.load``
    or ``fuzzyc.check`` has not passed is checked first: errors raise a RulebookError.

    ``jit``: the numpy backend runs batches through one compiled loop (numba, ``loop_numba``) where it
    covers the rulebook (None, the default: when numba is installed; True: required, else an
    error; False: the numpy interpreter only). Outputs agree to rounding either way.
    """
    if defuzz not in DEFUZZ_MODES:
        raise ValueError(f"defuzz must be one of {DEFUZZ_MODES}, got {defuzz!r}")
    require_checked(rulebook)  # a model built in Python has not met the checker: a RulebookError
    plan = build_plan(rulebook)
    if backend == "torch":
        from fuzzyc.compiler.interpret_torch import TorchKernel

        return TorchKernel(plan, defuzz=defuzz, dtype=dtype)
    if backend != "numpy":
        raise ValueError(f"backend must be 'numpy' or 'torch', got {backend!r}")
    if dtype not in (None, "float64") and getattr(dtype, "__name__", str(dtype)) not in ("float64",):
        raise ValueError("the numpy backend computes in float64 (MATLAB's precision)")
    tables = lowered.tables(plan, defuzz)
    return Kernel(plan, tables, defuzz=defuzz, loop=_loop(tables, jit))


def _loop(tables, jit: bool | None):
    if jit is False:
        return None
    covered = lowered.loop_covers(tables)
    loop = lowered.loop() if covered else None
    if jit and loop is None:
        why = (
            "numba is not installed (pip install numba)"
            if covered
            else (
                "the compiled loop covers rulebooks whose input terms have closed-form shapes, "
                "without expression outputs, and in exact mode only its closed form (centroid, min/max or prod/sum)"
            )
        )
        raise ValueError(f"jit=True: {why}")
    return loop
