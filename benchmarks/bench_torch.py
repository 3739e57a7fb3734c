"""The torch kernel on the paper rulebook: forward, and forward + backward to the membership
parameters, at batch 1, 1 000 and 100 000, in float32 and float64 (one torch thread, CPU time,
best of five). Compare two trees in one run by calling it with each on PYTHONPATH.

    taskset -c 0 python benchmarks/bench_torch.py [--defuzz matlab|exact]
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from timing import best_time  # benchmarks/, the script's own directory

import fuzzyc

BATCHES = (1, 1000, 100_000)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--defuzz", default="matlab", choices=("matlab", "exact"))
    args = parser.parse_args()
    torch.set_num_threads(1)
    rb = fuzzyc.load("rulebooks/paper.fz")
    rng = np.random.default_rng(0)
    print(f"{'dtype':8} {'batch':>7} {'forward':>12} {'fwd+bwd':>12}")
    for dtype in (torch.float32, torch.float64):
        k = fuzzyc.compile(rb, backend="torch", defuzz=args.defuzz, dtype=dtype)
        for B in BATCHES:
            X = np.column_stack([rng.uniform(0, 0.3, B), rng.uniform(-0.3, 0.3, B), rng.uniform(0, 15, B)])
            Xt = torch.tensor(X, dtype=dtype)

            def forward(k=k, Xt=Xt):
                with torch.no_grad():
                    k(Xt)

            def backward(k=k, Xt=Xt):
                k(Xt).sum().backward()

            fwd, bwd = best_time(forward, budget=0.2), best_time(backward, budget=0.2)
            print(f"{str(dtype)[6:]:8} {B:>7} {fwd * 1e3:>9.3f} ms {bwd * 1e3:>9.3f} ms", flush=True)


if __name__ == "__main__":
    main()
