"""The selected parameters as the torch kernel's leaf tensors, with their projections.

A term's parameters are one leaf tensor in ``kernel.membership`` (float64, requires_grad);
entries not selected get no gradient and are reset by the projection. Rule weights are one
leaf tensor per rule block (a table's cells share their table's weight), spread to the kernel's
per-rule ``rule_weights`` before each evaluation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch

from fuzzyc.compiler.interpret_torch import MEMBERSHIP_SHAPES, TorchKernel
from fuzzyc.compiler.plan import build_plan
from fuzzyc.fit.constraints import Projection
from fuzzyc.fit.parameters import FitError, Parameter, all_parameters
from fuzzyc.model import Rulebook


@dataclass
class Tunables:
    kernel: TorchKernel
    leaves: list  # (tensor, mask [bool], projection or None (weights: [0, 1]), parameters)
    block_weights: torch.Tensor | None = None
    rule_block: torch.Tensor | None = None
    unread: list[str] = field(default_factory=list)  # selected terms no rule reads

    def spread(self) -> None:
        """Write the block weights into the kernel's per-rule weights (once per evaluation)."""
        if self.block_weights is not None:
            self.kernel.rule_weights = self.block_weights[self.rule_block]

    def grad_leaves(self) -> list:
        return [t for t, mask, _, _ in self.leaves if any(mask)]

    @torch.no_grad()
    def mask_gradients(self) -> None:
        for t, mask, _, _ in self.leaves:
            if t.grad is not None:
                t.grad *= torch.tensor(mask, dtype=t.dtype)

    @torch.no_grad()
    def project(self) -> None:
        for t, mask, projection, params in self.leaves:
            if projection is not None:
                projection(t)
            else:
                for k, p in enumerate(params):
                    t[k] = t[k].clamp(0.0, 1.0) if mask[k] else p.value

    def values(self) -> dict[str, float]:
        """Each selected parameter's current value, by name."""
        out = {}
        for t, mask, _, params in self.leaves:
            for k, p in enumerate(params):
                if mask[k]:
                    out[p.name] = float(t[k].detach())
        return out

    def snapshot(self) -> list:
        return [t.detach().clone() for t, _, _, _ in self.leaves]

    @torch.no_grad()
    def restore(self, saved: list) -> None:
        for (t, _, _, _), s in zip(self.leaves, saved):
            t.copy_(s)


def _differentiable(rulebook: Rulebook, plan, defuzz: str, selected: list[Parameter]) -> None:
    """Refuse what gives no gradient to the selected parameters, naming the part."""
    for row in plan.rows:
        if row.shape.type not in MEMBERSHIP_SHAPES:
            name = plan.inputs[row.input].name
            raise FitError(f"input {name}, term {row.term}: the torch backend has no {row.shape.type}() shape")
    outs = {o.name: o for o in plan.fuzzy_outputs}
    for out in plan.fuzzy_outputs:
        for t in out.terms:
            if rulebook.system == "mamdani" and t.shape.type not in MEMBERSHIP_SHAPES:
                raise FitError(f"output {out.name}, term {t.name}: the torch backend has no {t.shape.type}() shape")
    if rulebook.system != "mamdani" or defuzz != "matlab":
        return
    method = rulebook.operators.defuzzifier
    if method != "centroid":
        raise FitError(
            f"'defuzzify {method}': MATLAB's sampled {method} is read off the grid outside torch, so no "
            "gradient reaches the parameters; fit with --defuzz exact (closed form, differentiable) "
            "or defuzzify centroid"
        )
    for p in selected:
        if p.variable in outs:
            term = next(t for t in outs[p.variable].terms if t.name == p.term)
            if term.shape.type == "singleton":
                raise FitError(
                    f"output {p.variable}, term {p.term}: a singleton is a spike at its nearest grid sample in "
                    "MATLAB mode, so its position has no gradient; fit with --defuzz exact or leave it out of --tune"
                )


def build(rulebook: Rulebook, selected: list[Parameter], defuzz: str) -> Tunables:
    """The torch kernel of ``rulebook`` with the selected parameters as tuned leaf tensors."""
    if not selected:
        raise FitError("nothing selected to tune")
    plan = build_plan(rulebook, merge_rules=False)
    _differentiable(rulebook, plan, defuzz, selected)
    kernel = TorchKernel(plan, defuzz=defuzz, dtype=torch.float64, requires_grad=True)
    by_term: dict[tuple[str, str], list[Parameter]] = {}
    weights: list[Parameter] = []
    for p in selected:
        if p.kind == "weight":
            weights.append(p)
        else:
            by_term.setdefault((p.variable, p.term), []).append(p)
    leaves, unread = [], []
    for (var, term), chosen in by_term.items():
        variable = rulebook.variable(var)
        model = next(t for t in variable.terms if t.name == term)
        if (var, term) not in kernel.membership:
            unread.append(f"{var}.{term}")
            continue
        names = {p.index for p in chosen}
        n = len(model.membership.params())
        mask = [k in names for k in range(n)]
        lo, hi = variable.range
        where = f"{var}.{term}" + (f" (line {model.span.line})" if model.span else "")
        projection = Projection(model.membership, float(lo), float(hi), mask, where)
        params = [None] * n
        for p in chosen:
            params[p.index] = p
        leaves.append((kernel.membership[(var, term)], mask, projection, params))
    if not leaves and not weights:
        raise FitError(f"no rule reads the selected terms ({', '.join(unread)}): tuning them changes nothing")
    tunables = Tunables(kernel, leaves, unread=unread)
    if weights or kernel.rule_weights is not None:
        blocks = _weight_blocks(rulebook)
        chosen = {p.name for p in weights}
        rule_block = torch.zeros(len(plan.rules), dtype=torch.long)
        for b, p in enumerate(blocks):
            rule_block[list(p.rules)] = b
        values = torch.tensor([p.value for p in blocks], dtype=torch.float64, requires_grad=True)
        mask = [p.name in chosen for p in blocks]
        tunables.block_weights, tunables.rule_block = values, rule_block
        if any(mask):
            leaves.append((values, mask, None, blocks))
    return tunables


def _weight_blocks(rulebook: Rulebook) -> list[Parameter]:
    return [p for p in all_parameters(rulebook) if p.kind == "weight"]


def fitted_columns(rulebook: Rulebook, outputs: tuple[str, ...]) -> list[int]:
    """Kernel output indices of the fitted outputs."""
    names = [o.name for o in rulebook.outputs]
    return [names.index(n) for n in outputs]
