"""Exact mode's torch-only step: the bisector on numpy's adaptive mesh with its gradient.

The closed-form defuzzifiers of piecewise-linear sets are written once over ``xp`` in
``exact_per_row`` (``pieces_bisector``, ``pieces_max_set``) and run on ``interpret_torch.TorchRows``.
Other sets: numpy's adaptive mesh (``exact_per_row.adaptive``, built on detached values: where a
mesh interval starts changes no integral, so the gradient flows through the integrand alone),
Boole's rule on it in torch, and the bisector found by numpy with its gradient from one Newton
step here.
"""

from __future__ import annotations

import torch

from fuzzyc.compiler import exact_per_row


def mesh_bisector(mesh, mu, h, pieces, area):
    """The bisector on numpy's mesh: numpy finds it (``exact_per_row.mesh_bisector``), one
    Newton step on the torch values carries the gradient (the implicit derivative of "the
    running area is half the total"); the step itself is at rounding level."""
    value, k, frac = exact_per_row.mesh_bisector(*mesh)
    rows = torch.arange(mu.shape[0])
    k_t, frac_t = torch.as_tensor(k), torch.as_tensor(frac, dtype=mu.dtype)
    cum = torch.cumsum(pieces, dim=1)
    before = torch.where(k_t > 0, cum[rows, (k_t - 1).clamp(min=0)], torch.zeros_like(area))
    coef = mu[rows, :, k_t] @ torch.as_tensor(exact_per_row.QUARTIC.T, dtype=mu.dtype)  # [B, 5]
    reached = before + h[k_t] * exact_per_row.quartic_area(coef, frac_t)
    density = sum(coef[:, m] * frac_t**m for m in range(5)).detach()
    step = (area / 2 - reached) / torch.where(density > 0, density, torch.ones_like(density))
    return torch.as_tensor(value, dtype=mu.dtype) + torch.where(density > 0, step, torch.zeros_like(step))
