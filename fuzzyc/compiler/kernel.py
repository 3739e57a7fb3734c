"""The Kernel: binds input arrays and runs the compiled loop (``loop_numba``) where it covers the
lowered tables, else the numpy interpreter (``interpret_numpy``, which applies the input
policies, ``input_policy``, and chunks large batches). The loop applies the clip and matlab
policies and finds NaNs itself; under error and nan the policies run first.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from functools import cached_property, partial

import numpy as np

from fuzzyc.compiler import lowered
from fuzzyc.compiler.input_policy import InputError, InputPolicies
from fuzzyc.compiler.interpret_numpy import Interpreter, bind
from fuzzyc.compiler.membership_array import NUMPY
from fuzzyc.compiler.workspace import Workspace

__all__ = ["InputError", "Kernel", "KernelInput", "KernelOutput"]


@dataclass(frozen=True)
class KernelInput:
    name: str
    signal: str
    range: tuple[float, float]
    policy: str


@dataclass(frozen=True)
class KernelOutput:
    name: str
    range: tuple[float, float] | None


@dataclass(frozen=True)
class _Fused:
    """The compiled loop bound to one plan: its batch and one-row functions and the packed tables."""

    batch: object
    row: object
    ints: np.ndarray
    floats: np.ndarray
    scratch: int  # doubles of per-thread scratch for ``batch``
    row_work: int  # and for ``row``
    clips: bool  # every policy is clip or matlab: the loop clips (and takes single rows) itself


class Kernel:
    """``kernel(X)`` with X ``[B, n_inputs]`` in ``kernel.inputs`` order, or ``kernel(**arrays)``
    by input name; returns ``[B]`` for one output, ``[B, n_outputs]`` otherwise."""

    backend = "numpy"

    def __init__(self, plan, tables, defuzz: str, loop=None):
        self.inputs = tuple(KernelInput(i.name, i.signal, i.range, i.policy) for i in plan.inputs)
        self.outputs = tuple(KernelOutput(o.name, o.range) for o in plan.outputs)
        self.defuzz, self.plan, self.tables = defuzz, plan, tables
        self.policies = InputPolicies.from_plan(plan)
        integrate = None
        if np.any(tables.output_kind == lowered.ROWS):
            from fuzzyc.compiler import exact_per_row

            integrate = partial(exact_per_row.evaluate, exact_per_row.tables(plan))
        self._interpret = Interpreter(tables, self.policies, integrate)
        self._local = threading.local()  # per-thread buffers: kernels may be shared
        self._names = tuple(i.name for i in plan.inputs)
        self._n, self._n_out = len(plan.inputs), len(plan.outputs)
        self.jit = loop is not None
        self._fused = None
        if loop is not None:
            from fuzzyc.compiler.loop_numba import pack

            # the tables packed with the clip bounds where the loop clips, else with none
            clips = all(i.policy in ("clip", "matlab") for i in plan.inputs)
            n, pol = self._n, self.policies
            lo, hi = (pol.clip_lo[:, 0], pol.clip_hi[:, 0]) if clips else (np.full(n, -np.inf), np.full(n, np.inf))
            self._fused = _Fused(*loop, *pack(tables, lo, hi), clips)

    @cached_property
    def source(self) -> str:
        """The standalone module's text for this rulebook (what ``fuzzyc compile -o`` writes)."""
        from fuzzyc.compiler.standalone import module_text

        return module_text(self.plan, self.tables, self.defuzz)

    def __repr__(self) -> str:
        ins = ", ".join(i.name for i in self.inputs)
        outs = ", ".join(o.name for o in self.outputs)
        return f"<fuzzyc Kernel {self.plan.name!r} ({ins}) -> ({outs}), {self.backend}/{self.defuzz}>"

    def prepare_inputs(self, X) -> np.ndarray:
        """[B, n_inputs] -> the values the rules see after each input's policy (NaN under the
        nan policy reads as the range's low end); raises InputError as a call would."""
        Xc, _ = self.policies.apply(NUMPY, np.asarray(X, dtype=float).T)
        return Xc.T

    def __call__(self, *args, **signals):
        X, shape = bind(self._names, args, signals)
        B = X.shape[1]
        one = self._row(tuple(X.ravel().tolist())) if B == 1 else None
        if one is not None:
            result = np.array(one if self._n_out == 1 else [one])
        elif self._fused is None:
            result = self._interpret.evaluate(X, self._buffers()[0])
        else:
            OUT = np.empty((self._n_out, B))  # C order: numba compiles (and caches) one specialisation
            self._run_fused(np.ascontiguousarray(X), OUT)
            result = OUT.T.copy() if self._n_out > 1 else OUT[0]
        return result[0] if shape == () else result

    def _buffers(self):
        """This thread's (workspace, the loop's scratch, its one-row work and output)."""
        found = getattr(self._local, "buffers", None)
        if found is None:
            f = self._fused
            sizes = (0, 0, 0) if f is None else (f.scratch, f.row_work, self._n_out)
            found = self._local.buffers = (Workspace(), *(np.empty(n) for n in sizes))
        return found

    def _run_fused(self, X, OUT):
        f, scratch = self._fused, self._buffers()[1]
        if f.clips:
            if f.batch(X, OUT, f.ints, f.floats, scratch) >= 0:
                self.policies.apply(NUMPY, X)  # raises the InputError naming the input and row
                raise AssertionError("the compiled loop saw a NaN the policy check did not")
            return
        Xc, blank = self.policies.apply(NUMPY, X)
        f.batch(Xc, OUT, f.ints, f.floats, scratch)
        if blank is not None:
            OUT[:, blank] = np.nan

    def row(self, *values) -> tuple:
        """One row of numbers in ``inputs`` order -> a tuple of floats, one per output.

        The cheap path for one robot in a control loop: the compiled loop's one-row function
        where it takes single rows (no numpy call at all), else the interpreter's one-row path;
        values either leaves to the array path (NaN, values that are not numbers) take
        ``kernel(X)`` on a one-row X, with the same errors.
        """
        if len(values) != self._n:
            raise TypeError(f"row() takes {self._n} values ({', '.join(self._names)}), got {len(values)}")
        floats = values
        for v in values:
            if type(v) is not float:  # an int would make numba compile another specialisation
                try:
                    floats = tuple(float(v) for v in values)
                except (TypeError, ValueError):
                    floats = None
                break
        out = None if floats is None else self._row(floats)
        if out is not None:
            return tuple(out)
        return tuple(float(v) for v in np.reshape(self(np.array([values], dtype=float)), -1))

    def _row(self, values):
        """A tuple of floats through a one-row path -> a list of floats; None to take the array
        path (a NaN, a value the policy refuses or leaves to the batch loop)."""
        f, (ws, _, work, out) = self._fused, self._buffers()
        if f is None:
            return self._interpret.row(values, ws)
        if not f.clips or f.row(values, f.ints, f.floats, work, out) >= 0:
            return None
        return out.tolist()
