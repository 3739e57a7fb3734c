"""ANFIS's hybrid step (Jang 1993): with the premises fixed, a Sugeno output is linear in its
consequents, ``y = sum_u wbar_u(x) (c_u . x + k_u)``, so the best consequents are one least-squares
solve; the premises then take a gradient step.
"""

from __future__ import annotations

import torch

from fuzzyc.fit.parameters import FitError
from fuzzyc.fit.tunables import Tunables


def consequent_leaves(tunables: Tunables, rulebook, outputs: tuple[str, ...]) -> dict:
    """{(output, term): mask} of the tuned consequents; refuse where the hybrid step cannot apply."""
    if rulebook.system != "sugeno":
        raise FitError("--hybrid is ANFIS's step for Sugeno systems (constant or linear consequents); this is Mamdani")
    found = {}
    for _, mask, _, params in tunables.leaves:
        p = next((p for p in params if p is not None), None)
        if p is None or p.kind != "consequent":
            continue
        if p.variable not in outputs:
            raise FitError(
                f"--hybrid: {p.variable}.{p.term} is a consequent of {p.variable}, which the data has no column "
                "for: the least-squares step fits an output's own targets"
            )
        found[(p.variable, p.term)] = mask
    if not found:
        raise FitError("--hybrid: no Sugeno consequent is selected (e.g. --tune 'y.*' for output y's terms)")
    return found


@torch.no_grad()
def least_squares(tunables: Tunables, X: torch.Tensor, Y: torch.Tensor, outputs: tuple[str, ...], tuned: dict):
    """Set the tuned consequents of each fitted Sugeno output to their least-squares values."""
    kernel = tunables.kernel
    tunables.spread()
    Xp, blank, strengths = kernel.unit_strengths(X)
    plan = kernel.plan
    for col, name in enumerate(outputs):
        out = next((o for o in plan.fuzzy_outputs if o.name == name), None)
        if out is None or out.index not in strengths:
            continue
        S = strengths[out.index]
        den = S.sum(dim=1)
        wbar = S if plan.defuzzifier == "wtsum" else S / torch.where(den != 0, den, torch.ones_like(den))[:, None]
        y = Y[:, col].clone()
        ones = torch.ones((X.shape[0], 1), dtype=X.dtype)
        features = torch.cat([Xp, ones], dim=1)  # [B, n + 1]: a linear term's c . x + k
        columns, slots = [], []
        for u, t in enumerate(out.unit_terms):
            key = (name, out.terms[t].name)
            prm = kernel.membership[key]
            f = features if out.terms[t].shape.type == "linear" else ones
            mask = tuned.get(key, [False] * prm.shape[0])
            for k in range(prm.shape[0]):
                if mask[k]:
                    columns.append(wbar[:, u] * f[:, k])
                    slots.append((prm, k))
                else:
                    y -= wbar[:, u] * f[:, k] * prm[k]
        if not columns:
            continue
        rows = (den != 0) & torch.isfinite(y) & ~blank
        A = torch.stack(columns, dim=1)[rows]
        solution = torch.linalg.lstsq(A, y[rows, None], driver="gelsd").solution[:, 0]
        for (prm, k), value in zip(slots, solution):
            prm[k] = value
