"""The Kernel: binds input arrays, applies each input's out-of-range policy (``input_policy``),
chunks large batches and runs the numpy interpreter (``interpret_numpy``) over the lowered
tables, or the compiled loop (``loop_numba``) where it covers them: that loop applies the clip
and matlab policies and finds NaNs itself.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from functools import cached_property, partial

import numpy as np

from fuzzyc.compiler import lowered
from fuzzyc.compiler.input_policy import InputError, InputPolicies
from fuzzyc.compiler.interpret_numpy import Interpreter
from fuzzyc.compiler.membership_array import NUMPY
from fuzzyc.compiler.workspace import Workspace

__all__ = ["InputError", "Kernel", "KernelInput", "KernelOutput", "loop_takes_rows"]

CHUNK = 2048
"""Rows per call of the interpreter: large enough that numpy's per-call overhead is small
against the arithmetic, small enough that the scratch buffers stay a few megabytes."""


@dataclass(frozen=True)
class KernelInput:
    name: str
    signal: str
    range: tuple[float, float]
    policy: str


@dataclass(frozen=True)
class _Fused:
    """The fused loop bound to one plan: its batch and one-row functions and the packed tables."""

    batch: object
    row: object
    ints: np.ndarray
    floats: np.ndarray
    scratch: int  # doubles of per-thread scratch for ``batch``
    row_work: int  # and for ``row``
    clips: bool  # the tables carry the inputs' clip bounds (no error/nan policy: it clips itself)


@dataclass(frozen=True)
class KernelOutput:
    name: str
    range: tuple[float, float] | None


def loop_takes_rows(plan) -> bool:
    """Whether the compiled loop applies every input's policy itself (clip and matlab do; error
    and nan are checked before it), so that it can take single rows alone."""
    return all(i.policy in ("clip", "matlab") for i in plan.inputs)


def _integrate(exact, o, S, out):
    from fuzzyc.compiler import exact_per_row

    exact_per_row.evaluate(S, exact[o], out)


class Kernel:
    """``kernel(X)`` with X ``[B, n_inputs]`` in ``kernel.inputs`` order, or ``kernel(**arrays)``
    by input name; returns ``[B]`` for one output, ``[B, n_outputs]`` otherwise."""

    def __init__(self, plan, tables, defuzz: str, backend: str = "numpy", loop=None):
        self.inputs = tuple(KernelInput(i.name, i.signal, i.range, i.policy) for i in plan.inputs)
        self.outputs = tuple(KernelOutput(o.name, o.range) for o in plan.outputs)
        self.defuzz = defuzz
        self.backend = backend
        self.plan = plan
        self.tables = tables
        integrate = None
        if np.any(tables.output_kind == lowered.ROWS):
            from fuzzyc.compiler import exact_per_row

            integrate = partial(_integrate, exact_per_row.tables(plan))
        self._interpret = Interpreter(tables, integrate)
        # only far inputs (matlab policy) and shapes past triangles and trapezoids reach inf/0
        # limits, where numpy would warn about values that stay right; errstate costs 4 us a call
        self._errstate = any(i.policy == "matlab" for i in plan.inputs) or any(
            r.shape.type not in ("triangle", "trapezoid") for r in plan.rows
        )
        self._local = threading.local()  # one Workspace per thread: kernels may be shared
        self._names = tuple(i.name for i in plan.inputs)
        self._index = {n: k for k, n in enumerate(self._names)}
        n = len(plan.inputs)
        self._n = n
        self._n_out = len(plan.outputs)
        self.policies = InputPolicies.from_plan(plan)
        # the fused loop (numba), where it covers the tables: its functions, and the tables packed
        # with the clip bounds (policies clip/matlab: it clips) or with none (others: _prepare)
        self.jit = loop is not None
        self._fused = None
        self._has_row = False
        if loop is not None:
            from fuzzyc.compiler.loop_numba import pack, row_work_size, scratch_size

            batch, row = loop
            clips = loop_takes_rows(plan)
            pol = self.policies
            lo, hi = (pol.clip_lo[:, 0], pol.clip_hi[:, 0]) if clips else (np.full(n, -np.inf), np.full(n, np.inf))
            self._fused = _Fused(
                batch, row, *pack(tables, lo, hi), scratch_size(tables, n), row_work_size(tables, n), clips
            )
            self._has_row = clips

    @cached_property
    def source(self) -> str:
        """The standalone module's text for this rulebook (what ``fuzzyc compile -o`` writes)."""
        from fuzzyc.compiler.standalone import module_text

        return module_text(self.plan, self.tables, self.defuzz)

    def __repr__(self) -> str:
        ins = ", ".join(i.name for i in self.inputs)
        outs = ", ".join(o.name for o in self.outputs)
        return f"<fuzzyc Kernel {self.plan.name!r} ({ins}) -> ({outs}), {self.backend}/{self.defuzz}>"

    # --- binding ---

    def _bind(self, args, signals) -> np.ndarray:
        """Inputs as an [n_inputs, B] float array (a view where possible) and the result shape."""
        if args and signals:
            raise TypeError("pass either one array X of shape [B, n_inputs] or keyword arrays, not both")
        if len(args) > 1:
            raise TypeError(f"expected one positional array X of shape [B, {self._n}], got {len(args)} arguments")
        if args:
            X = np.asarray(args[0], dtype=float)
            if X.ndim == 1 and X.shape[0] == self._n:
                X = X.reshape(1, self._n)
            if X.ndim != 2 or X.shape[1] != self._n:
                raise ValueError(f"X must have shape [B, {self._n}] (inputs: {', '.join(self._names)}), got {X.shape}")
            return X.T, (X.shape[0],)
        missing = [n for n in self._names if n not in signals]
        extra = sorted(set(signals) - set(self._names))
        if missing or extra:
            parts = []
            if missing:
                parts.append("missing " + ", ".join(missing))
            if extra:
                parts.append("unknown " + ", ".join(extra))
            raise TypeError(f"kernel inputs are {', '.join(self._names)}: " + "; ".join(parts))
        arrays = [np.asarray(signals[n], dtype=float) for n in self._names]
        shape = np.broadcast_shapes(*(a.shape for a in arrays))
        if len(shape) > 1:
            raise ValueError(f"keyword inputs must be scalars or 1-D arrays, got shape {shape}")
        B = shape[0] if shape else 1
        X = np.empty((self._n, B))
        for k, a in enumerate(arrays):
            X[k] = a
        return X, shape

    # --- policies ---

    def _prepare(self, X):
        """[n, B] inputs after the policies, and the rows to blank (nan policy) or None."""
        return self.policies.apply(NUMPY, X)

    def prepare_inputs(self, X) -> np.ndarray:
        """[B, n_inputs] -> the values the rules see after each input's policy (NaN under the
        nan policy reads as the range's low end); raises InputError as a call would."""
        Xc, _ = self._prepare(np.asarray(X, dtype=float).T)
        return Xc.T

    # --- calling ---

    def __call__(self, *args, **signals):
        if self._fused is None and len(args) == 1 and not signals:
            X = args[0]  # one float row without the loop: straight to the interpreter's one-row path
            if type(X) is np.ndarray and X.shape == (1, self._n) and X.dtype == np.float64:
                one = self._row_interpreted(X[0].tolist())
                if one is not None:
                    return np.array(one) if self._n_out == 1 else np.array([one])
        if self._has_row and not args and len(signals) == self._n:
            fast = self._call_one(signals)
            if fast is not None:
                return fast
        X, shape = self._bind(args, signals)
        B = X.shape[1]
        if self._has_row and B == 1 and not shape == ():
            fast = self._row_fused(tuple(X[:, 0].tolist()))
            if fast is not None:
                out = np.array(fast)
                return out if self._n_out == 1 else out.reshape(1, -1)
        if self._fused is not None:
            # C-ordered arrays only, so numba compiles (and caches) one specialisation
            OUT = np.empty((self._n_out, B))
            self._run_fused(np.ascontiguousarray(X), OUT)
            result = OUT.T.copy() if self._n_out > 1 else OUT[0]
            return result[0] if shape == () else result
        if B == 1:
            one = self._row_interpreted(X[:, 0].tolist())
            if one is not None:
                out = np.array(one)
                if shape == ():
                    return out[0] if self._n_out == 1 else out
                return out if self._n_out == 1 else out.reshape(1, -1)
        result = np.empty((B, self._n_out)) if self._n_out > 1 else np.empty(B)
        OUT = result.T if self._n_out > 1 else result.reshape(1, B)
        Xc, blank = self._prepare(X)
        if self._errstate:
            with np.errstate(all="ignore"):
                self._run(Xc, OUT, B)
        else:
            self._run(Xc, OUT, B)
        if blank is not None and blank.any():
            OUT[:, blank] = np.nan
        return result[0] if shape == () else result

    def _run_fused(self, X, OUT):
        f = self._fused
        scratch = getattr(self._local, "scratch", None)
        if scratch is None:
            scratch = self._local.scratch = np.empty(f.scratch)
        if f.clips:
            bad = f.batch(X, OUT, f.ints, f.floats, scratch)
            if bad >= 0:
                self._prepare(X)  # raises the InputError naming the input and row, as without the loop
                raise AssertionError("the fused loop saw a NaN the policy check did not")
            return
        Xc, blank = self._prepare(X)
        f.batch(Xc, OUT, f.ints, f.floats, scratch)
        if blank is not None and blank.any():
            OUT[:, blank] = np.nan

    def _workspace(self) -> Workspace:
        ws = getattr(self._local, "ws", None)
        if ws is None:
            ws = self._local.ws = Workspace()
        return ws

    def _run(self, Xc, OUT, B):
        ws = self._workspace()
        if B <= CHUNK:
            self._interpret(Xc, OUT, ws)
            return
        for start in range(0, B, CHUNK):
            stop = min(start + CHUNK, B)
            self._interpret(Xc[:, start:stop], OUT[:, start:stop], ws)

    def row(self, *values) -> tuple:
        """One row of numbers in ``inputs`` order -> a tuple of floats, one per output.

        The cheap path for one robot in a control loop: where the compiled loop takes single
        rows, its one-row function (no numpy call at all); otherwise (and for values it leaves to
        the array path: NaN, or values that are not numbers) it is ``kernel(X)`` on a one-row X,
        with the same errors.
        """
        if len(values) != self._n:
            raise TypeError(f"row() takes {self._n} values ({', '.join(self._names)}), got {len(values)}")
        if self._has_row:
            out = self._row_fused(values)
            if out is not None:
                return out
        if self._fused is None:
            try:
                floats = [float(v) for v in values]
            except (TypeError, ValueError):
                floats = None
            out = None if floats is None else self._row_interpreted(floats)
            if out is not None:
                return tuple(out)
        y = self(np.array([values], dtype=float))
        return tuple(float(v) for v in np.reshape(y, -1))

    def _row_interpreted(self, values):
        """One row through the interpreter, the policies applied on floats (``InputPolicies.row``)
        rather than as array calls; None to take the array path (NaN, a value a strict policy
        refuses, an infinite one unclipped)."""
        xs = self.policies.row(values)
        if xs is None:
            return None
        if self._errstate:
            with np.errstate(all="ignore"):
                return self._interpret.row(xs, self._workspace())
        return self._interpret.row(xs, self._workspace())

    def _row_fused(self, values):
        """One row through the fused loop's one-row function; None to take the array path
        (NaN, or values that are not all floats: ints would make numba compile another
        specialisation, so they go the slow way once converted)."""
        bufs = getattr(self._local, "row", None)
        if bufs is None:
            bufs = self._local.row = (np.empty(self._fused.row_work), np.empty(self._n_out))
        work, out = bufs
        if type(values) is not tuple:
            values = tuple(values)  # a list would reach numba as a reflected list
        for v in values:
            if type(v) is not float:
                try:
                    values = tuple(float(v) for v in values)
                except (TypeError, ValueError):
                    return None
                break
        f = self._fused
        if f.row(values, f.ints, f.floats, work, out) >= 0:
            return None
        return tuple(out.tolist())

    def _call_one(self, signals):
        try:
            values = tuple(float(signals[n]) for n in self._names)
        except (KeyError, TypeError, ValueError):
            return None
        for n in self._names:
            if np.ndim(signals[n]) != 0:
                return None
        out = self._row_fused(values)
        if out is None:
            return None
        return np.float64(out[0]) if self._n_out == 1 else np.array(out)
