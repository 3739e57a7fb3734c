"""Benchmark: the paper rulebook, our kernels against scikit-fuzzy, simpful and pyfuzzylite.

Run (one core, as the targets are stated):

    taskset -c 0 .venv/bin/python benchmarks/bench_kernel.py            # all peers
    taskset -c 0 .venv/bin/python benchmarks/bench_kernel.py --quick    # fewer repeats, no peers' venvs
    taskset -c 0 .venv/bin/python benchmarks/bench_kernel.py --scaling-only   # load/check/compile/evaluate by size
    taskset -c 0 .venv/bin/python benchmarks/bench_kernel.py --row-floor      # one row without numba, and its bound

pyfuzzylite pins numpy<2 and simpful is not a dependency, so each is installed into its own
virtual environment under ``~/.cache/fuzzyc-bench/`` (created on first use, with pip; pass
``--no-install`` to skip peers that are not installed yet) and timed there in a subprocess.
Peak memory is what one call allocates (tracemalloc peak, in a fresh subprocess per
configuration). Times are CPU seconds (time.process_time), best of several repeats,
so other processes on the machine disturb them less.

The scaling table follows the rulebook's size: the paper's 75 rules, then generated rulebooks
(``tests/grid_rulebooks.py``: triangles on [0, 1], one rule per cell of the full grid) of 125 to
3 125 rules; per size the seconds to load (parse and build the model), check and compile, and
the default kernel's evaluations per second at 100 000 rows (``--quick``: up to 625 rules).

``--row-floor`` bounds one row without numba (``jit=False``) from below: the numpy calls the
interpreter makes for one row of the paper rulebook, on its own tables and buffers, back to back
with no Python between them, beside ``Interpreter.row``, ``Kernel.row`` and ``kernel(X)``.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
CACHE = Path(os.environ.get("FUZZYC_BENCH_CACHE", Path.home() / ".cache" / "fuzzyc-bench"))
BATCHES = (1, 64, 1000, 100_000)
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests"))

from timing import best_time  # noqa: E402  (benchmarks/, the script's own directory)


def inputs(batch: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(0, 0.3, batch), rng.uniform(-0.3, 0.3, batch), rng.uniform(0, 15, batch)])


# --- our kernels ---

KERNELS = (
    ("matlab", "fuzzyc numpy matlab"),
    ("matlab-numpy", "  same, jit=False"),
    ("exact", "fuzzyc numpy exact"),
    ("torch", "fuzzyc torch matlab"),
)
"""The default kernel runs the fused loop (numba) where it covers the rulebook; ``jit=False`` is
the numpy interpreter over the rulebook's tables alone, what ``fuzzyc compile -o`` embeds."""


def ours(kind: str):
    from spec_paper import paper_rulebook

    import fuzzyc

    rb = paper_rulebook()
    if kind == "torch":
        import torch

        torch.set_num_threads(1)
        k = fuzzyc.compile(rb, backend="torch")
        return lambda X: k(torch.from_numpy(X))
    if kind == "matlab-numpy":
        k = fuzzyc.compile(rb, jit=False)
    else:
        k = fuzzyc.compile(rb, defuzz=kind)
    return lambda X: k(X)


# --- peers, each only where its semantics coincide (same terms, min/max, centroid) ---

SKFUZZY = """
import numpy as np, skfuzzy as fuzz
from skfuzzy import control as ctrl
from spec_paper import LINEAR_SPEED, ANGULAR_SPEED, OBSTACLE_DISTANCE, REWARD, table_cells
def build():
    ls = ctrl.Antecedent(np.linspace(0, 0.3, 301), "linear_speed")
    av = ctrl.Antecedent(np.linspace(-0.3, 0.3, 601), "angular_speed")
    od = ctrl.Antecedent(np.linspace(0, 15, 1501), "obstacle_distance")
    rw = ctrl.Consequent(np.linspace(0, 0.6, 101), "reward")
    for var, terms in ((ls, LINEAR_SPEED), (av, ANGULAR_SPEED), (od, OBSTACLE_DISTANCE), (rw, REWARD)):
        for name, p in terms.items():
            var[name] = fuzz.trimf(var.universe, list(p))
    rules = [ctrl.Rule(od[a] & av[b] & ls[c], rw[out]) for (a, b, c), out in table_cells().items()]
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))
sim = build()
def evaluate(X):
    sim.input["linear_speed"] = X[:, 0]
    sim.input["angular_speed"] = X[:, 1]
    sim.input["obstacle_distance"] = X[:, 2]
    sim.compute()
    return sim.output["reward"]
"""

# The peers' environments have no fuzzyc: the paper's terms and table reach them as literals.
SIMPFUL = """
import numpy as np, simpful as sf
TERMS, CELLS = {paper!r}
fs = sf.FuzzySystem(show_banner=False, verbose=False)
for name, (lo, hi), terms in TERMS:
    sets = [sf.FuzzySet(function=sf.Triangular_MF(*p), term=t) for t, p in terms]
    fs.add_linguistic_variable(name, sf.LinguisticVariable(sets, universe_of_discourse=[lo, hi]))
RULE = "IF (obstacle_distance IS {{}}) AND (angular_speed IS {{}}) AND (linear_speed IS {{}}) THEN (reward IS {{}})"
fs.add_rules([RULE.format(a, b, c, o) for (a, b, c), o in CELLS])
def evaluate(X):
    out = np.empty(len(X))
    for i, (v, w, d) in enumerate(X):
        fs.set_variable("linear_speed", v); fs.set_variable("angular_speed", w); fs.set_variable("obstacle_distance", d)
        out[i] = fs.Mamdani_inference(["reward"])["reward"]
    return out
"""

# pyfuzzylite 8 evaluates numpy arrays held in the variables: one process() per batch. Its
# Centroid integrates 1000 samples by default (the .fll fixture keeps the default).
PYFUZZYLITE = """
import numpy as np, fuzzylite as fl
engine = fl.FllImporter().from_file({fll!r})
names = ["linear_speed", "angular_speed", "obstacle_distance"]
variables = [engine.input_variable(n) for n in names]
out = engine.output_variable("reward")
def evaluate(X):
    for var, column in zip(variables, X.T):
        var.value = np.ascontiguousarray(column)
    engine.process()
    return np.asarray(out.value, dtype=float).reshape(-1)
"""


def paper_literals():
    """((input or output name, range, ((term, (a, b, c)), ...)), ...), (((row terms), cell), ...)."""
    from spec_paper import ANGULAR_SPEED, LINEAR_SPEED, OBSTACLE_DISTANCE, REWARD, table_cells

    terms = tuple(
        (name, rng, tuple((t, tuple(float(v) for v in p)) for t, p in d.items()))
        for name, rng, d in (
            ("linear_speed", (0, 0.3), LINEAR_SPEED),
            ("angular_speed", (-0.3, 0.3), ANGULAR_SPEED),
            ("obstacle_distance", (0, 15), OBSTACLE_DISTANCE),
            ("reward", (0, 0.6), REWARD),
        )
    )
    return terms, tuple(table_cells().items())


RUNNER = """
import json, sys, time, tracemalloc, resource
sys.path.insert(0, {tests!r})
import numpy as np
exec(compile({code!r}, "<peer>", "exec"))
rng = np.random.default_rng(0)
result = {{}}
for batch in {batches!r}:
    X = np.column_stack([rng.uniform(0, 0.3, batch), rng.uniform(-0.3, 0.3, batch), rng.uniform(0, 15, batch)])
    try:
        evaluate(X)
    except Exception as exc:
        result[str(batch)] = {{"error": f"{{type(exc).__name__}}: {{exc}}"[:120]}}
        continue
    budget, best = {budget!r}, float("inf")
    t0 = time.process_time(); evaluate(X); once = max(time.process_time() - t0, 1e-7)
    n = max(1, int(budget / once))
    for _ in range({repeats!r} if once < 5 else 1):
        t0 = time.process_time()
        for _ in range(n):
            evaluate(X)
        best = min(best, (time.process_time() - t0) / n)
    result[str(batch)] = {{"seconds": best}}
print(json.dumps(result))
"""


def peer_env(name: str, packages: list[str], install: bool) -> str | None:
    """The python of a venv for a peer (created with pip on first use), or None."""
    env = CACHE / name
    python = env / "bin" / "python"
    if python.exists():
        return str(python)
    if not install:
        return None
    print(f"  creating {env} and installing {' '.join(packages)} ...", file=sys.stderr)
    try:
        subprocess.run([sys.executable, "-m", "venv", str(env)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "-q", *packages], check=True, timeout=900)
    except (subprocess.SubprocessError, OSError) as exc:
        print(f"  could not set up {name}: {exc}", file=sys.stderr)
        return None
    return str(python)


def time_peer(python: str, code: str, batches, budget: float, repeats: int, timeout: float = 900):
    script = RUNNER.format(tests=str(REPO / "tests"), code=code, batches=tuple(batches), budget=budget, repeats=repeats)
    try:
        done = subprocess.run(
            [python, "-c", script],
            capture_output=True,
            text=True,
            timeout=timeout,
            env={**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"},
        )
    except subprocess.TimeoutExpired:
        return {str(b): {"error": "timed out"} for b in batches}
    if done.returncode != 0:
        return {str(b): {"error": (done.stderr.strip().splitlines() or ["failed"])[-1][:120]} for b in batches}
    return json.loads(done.stdout.strip().splitlines()[-1])


def peak_memory(kind: str, batch: int) -> float:
    """Peak MB that one call allocates (tracemalloc, which numpy reports its buffers to), in a
    fresh subprocess; the process's RSS would mostly measure the interpreter and its imports."""
    code = textwrap.dedent(f"""
        import sys, json, tracemalloc
        sys.path.insert(0, {str(REPO / "benchmarks")!r})
        from bench_kernel import ours, inputs
        f = ours({kind!r}); X = inputs({batch})
        f(X[:10])
        tracemalloc.start(); f(X); peak = tracemalloc.get_traced_memory()[1]; tracemalloc.stop()
        print(json.dumps(peak / 1e6))
    """)
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"}
    )
    if done.returncode:
        return float("nan")
    return json.loads(done.stdout.strip().splitlines()[-1])


# --- scaling with the rulebook ---

SCALING_ROWS = 100_000


def scaling_cases(quick: bool):
    """(label, rules, .fz text, inputs at 100k rows) from the paper's 75 rules up."""
    from grid_rulebooks import SIZES, grid_rulebook

    yield "paper", 75, (REPO / "rulebooks" / "paper.fz").read_text(encoding="utf-8"), inputs(SCALING_ROWS)
    rng = np.random.default_rng(0)
    for n_inputs, n_terms in SIZES:
        if quick and n_terms**n_inputs > 625:
            continue
        label = f"{n_inputs} x {n_terms} grid"
        yield label, n_terms**n_inputs, grid_rulebook(n_inputs, n_terms), rng.uniform(0, 1, (SCALING_ROWS, n_inputs))


def scaling(quick: bool, budget: float, repeats: int) -> list[dict]:
    """Load, check, compile (CPU seconds, best of ``repeats``; compile once above 625 rules,
    it is the slow one) and evaluate (evals/s) for each size."""
    import fuzzyc
    from fuzzyc.checker import check
    from fuzzyc.read_fz import read_fz

    def best(fn, n):
        times = []
        for _ in range(n):
            t0 = time.process_time()
            out = fn()
            times.append(time.process_time() - t0)
        return min(times), out

    rows = []
    for label, rules, text, X in scaling_cases(quick):
        load, (rulebook, problems, _) = best(lambda text=text: read_fz(text, "bench.fz"), repeats)
        checking, found = best(lambda rb=rulebook: check(rb), repeats)
        assert not problems and not any(d.severity == "error" for d in found), label
        compiling, kernel = best(lambda rb=rulebook: fuzzyc.compile(rb), repeats if rules <= 625 else 1)
        seconds = best_time(functools.partial(kernel, X), budget, repeats)
        rows.append(
            {
                "label": label,
                "rules": rules,
                "load": load,
                "check": checking,
                "compile": compiling,
                "evals": len(X) / seconds,
            }
        )
    return rows


# --- one row without numba, and the least it can cost ---

ROW = (0.1, 0.05, 3.0)


def row_floor(budget: float, repeats: int) -> list[tuple[str, float]]:
    """(label, seconds) for one row of the paper rulebook: the interpreter's numpy calls alone
    (the floor any interpreter over these tables pays, one call per stage's operation), one numpy
    call on a one-element array, then ``Interpreter.row``, ``Kernel.row`` and ``kernel(X)``."""
    from spec_paper import paper_rulebook

    import fuzzyc
    from fuzzyc.compiler.workspace import Workspace

    k = fuzzyc.compile(paper_rulebook(), jit=False)
    it, ws = k._interpret, Workspace()
    kit = ws.kit(1, it._kit)
    # the paper's path: strict triangles in place, the rules as AND chains of 3 atoms, one grid
    # output by cover, the centroid on floats
    rows, inputs, shift, slope = it.triangles
    ((step, o, (cover, mu, grid, grid_ones, runs)),) = it.steps
    assert isinstance(rows, slice) and it.plain and len(kit["FA:atoms"]) == 3 and it.flat[1] is None
    X, x2, MU, W, FA, F, S = (kit[name] for name in ("X", "LR", "MU:triangles", "W", "FA", "F", "S"))
    X[:, 0] = ROW
    n, (a0, a1, a2), index, SU = len(inputs) // 2, kit["FA:atoms"], it.flat[0], kit["S:U"]
    left, right = x2[:n], x2[n:]
    AGG, H, ND, (h0, h1, *more) = kit[o]
    assert not more, "the floor below takes two covering units"

    def calls():
        X.take(inputs, axis=0, out=x2, mode="clip")  # memberships: 5 calls
        np.subtract(x2, shift, out=x2)
        np.divide(x2, slope, out=x2)
        np.minimum(left, right, out=left)
        np.maximum(left, 0.0, out=MU)
        W.take(index, axis=0, out=FA, mode="clip")  # unit strengths: 4
        np.minimum(a0, a1, out=F)
        np.minimum(F, a2, out=F)
        np.maximum.reduce(F, axis=0, out=SU)
        S.take(cover, axis=0, out=H, mode="clip")  # output set and centroid: 4, and a division
        np.minimum(H, mu, out=H)
        np.maximum(h0, h1, out=AGG)
        num, den = np.matmul(grid_ones, AGG, out=ND).ravel().tolist()
        return num / den

    assert abs(calls() - k.row(*ROW)[0]) < 1e-15
    one = np.zeros(1)
    return [
        ("the interpreter's 13 numpy calls alone", best_time(calls, budget, repeats)),
        ("one np.minimum on one element", best_time(lambda: np.minimum(one, one, out=one), budget, repeats)),
        ("Interpreter.row", best_time(lambda: it.row(ROW, ws), budget, repeats)),
        ("Kernel.row (jit=False)", best_time(lambda: k.row(*ROW), budget, repeats)),
        ("kernel(X), batch 1 (jit=False)", best_time(functools.partial(k, np.array([ROW])), budget, repeats)),
    ]


def print_scaling(rows: list[dict]) -> None:
    print()
    print(f"scaling with the rulebook (CPU seconds; evaluation at {SCALING_ROWS:,} rows, the default kernel):")
    print(f"{'rulebook':<14}{'rules':>7}{'load':>9}{'check':>9}{'compile':>9}{'M evals/s':>11}")
    for r in rows:
        print(
            f"{r['label']:<14}{r['rules']:>7,}{r['load']:>8.3f}s{r['check']:>8.3f}s{r['compile']:>8.3f}s"
            f"{r['evals'] / 1e6:>11.2f}"
        )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="shorter timing; skip peers that need a venv")
    parser.add_argument("--no-install", action="store_true", help="do not create peer venvs")
    parser.add_argument("--peers", default="scikit-fuzzy,simpful,pyfuzzylite", help="comma-separated peers to time")
    parser.add_argument("--scaling-only", action="store_true", help="only the scaling table")
    parser.add_argument("--row-floor", action="store_true", help="only one row without numba, and its floor")
    args = parser.parse_args(argv)
    budget, repeats = (0.2, 3) if args.quick else (0.5, 5)
    flags = "".join(f" --{f}" for f in ("quick", "scaling-only", "row-floor") if getattr(args, f.replace("-", "_")))
    print("command: taskset -c 0 .venv/bin/python benchmarks/bench_kernel.py" + flags)
    try:
        import numba

        jit = f"numba {numba.__version__}"
    except ImportError:
        jit = "no numba (the default kernel is the numpy code)"
    print(
        f"machine: {os.cpu_count()} cores visible, affinity {sorted(os.sched_getaffinity(0))}; "
        f"numpy {np.__version__}; {jit}; times are CPU time, best of {repeats}"
    )
    if args.row_floor:
        print(f"\none row of the paper rulebook {ROW} without numba (us):")
        for label, seconds in row_floor(budget, repeats):
            print(f"  {label:<40}{seconds * 1e6:>8.2f}")
        return 0
    if args.scaling_only:
        print_scaling(scaling(args.quick, budget, repeats))
        return 0
    rows: dict[str, dict] = {}
    for kind, label in KERNELS:
        try:
            f = ours(kind)
        except Exception as exc:  # torch missing, say
            rows[label] = {str(b): {"error": str(exc)[:80]} for b in BATCHES}
            continue
        rows[label] = {}
        for b in BATCHES:
            X = inputs(b)
            rows[label][str(b)] = {"seconds": best_time(functools.partial(f, X), budget, repeats)}
    peers = [p.strip() for p in args.peers.split(",") if p.strip()]
    peer_batches = (1, 64, 1000)
    if "scikit-fuzzy" in peers:
        rows["scikit-fuzzy 0.5"] = time_peer(sys.executable, SKFUZZY, (1, 64, 1000), budget, repeats)
    if "simpful" in peers and not args.quick:
        py = peer_env("simpful", ["simpful", "numpy"], not args.no_install)
        rows["simpful"] = (
            time_peer(py, SIMPFUL.format(paper=paper_literals()), (1, 64), budget, 1)
            if py
            else {"1": {"error": "not installed (run without --no-install)"}}
        )
    if "pyfuzzylite" in peers and not args.quick:
        py = peer_env("pyfuzzylite", ["pyfuzzylite", "numpy<2"], not args.no_install)
        fll = REPO / "tests" / "fixtures" / "paper.fll"
        rows["pyfuzzylite"] = (
            time_peer(py, PYFUZZYLITE.format(fll=str(fll)), peer_batches, budget, repeats)
            if py
            else {"1": {"error": "not installed (run without --no-install)"}}
        )

    print()
    print(f"{'implementation':<22}" + "".join(f"{'batch ' + str(b):>26}" for b in BATCHES))
    for label, res in rows.items():
        cells = []
        for b in BATCHES:
            r = res.get(str(b))
            if r is None:
                cells.append(f"{'-':>26}")
            elif "error" in r:
                cells.append(f"{r['error'][:24]:>26}")
            else:
                s = r["seconds"]
                cells.append(f"{b / s:>12,.0f}/s {s * 1e6:>9,.1f} us")
        print(f"{label:<22}" + "".join(cells))
    print()
    print("ratios (fuzzyc numpy matlab evals/s over the peer's, same batch):")
    base = rows["fuzzyc numpy matlab"]
    for label, res in rows.items():
        if label == "fuzzyc numpy matlab":
            continue
        parts = []
        for b in BATCHES:
            r = res.get(str(b))
            if r and "seconds" in r:
                parts.append(f"batch {b}: {r['seconds'] / base[str(b)]['seconds']:,.1f}x")
        print(f"  vs {label:<20} " + ("; ".join(parts) if parts else "n/a"))
    print_scaling(scaling(args.quick, budget, repeats))
    print()
    print("peak memory allocated by one call at batch 100000 (tracemalloc; torch's allocator is not traced,")
    print("nor the fused loop's per-thread scratch, about 200 KB, allocated on the first call):")
    for kind, label in KERNELS:
        if kind != "torch":
            print(f"  {label:<22} {peak_memory(kind, 100_000):8.1f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
