"""Batched forward and hand-written backward of `agents.networks`' actor and critics.

Every tensor carries the agent first: x [K, B, in], weights [K, in, out], biases [K, 1, out].
A layer is one `baddbmm`; its backward is two `bmm` and one sum, written into the views of one
flat gradient buffer (see `_layer_grads`; nothing to gather into it afterwards). Autograd
is not used: for these small MLPs its graph bookkeeping cost more than the arithmetic (issue 12).
The maths is the modules' (ReLU between layers, tanh on the actor's output, MATLAB's two-path
critic), and `tests/test_population_update.py` holds it to today's autograd `DDPG`.

The leading dimension need not be K: the learner runs online and target networks as one batch
of 2K (their parameters are rows of one buffer), and takes the online half of a forward's cache
with `online_half`.

Chosen by measurement (critic-loss gradient, matlab preset, batch 128, one core, CPU time):
`torch.func.stack_module_state` + `vmap(grad(functional_call))` took 2 350 us at K = 1 and
4 817 us at K = 16; this code 220 us and 1 272 us.
"""

from __future__ import annotations

import torch

from agents.population.layout import Layout

_relu_backward = torch.ops.aten.threshold_backward
_tanh_backward = torch.ops.aten.tanh_backward
_THIN = 4  # output widths computed transposed (see `_linear`)


# A layer with one output is a matrix-vector product, which torch computes by another kernel when
# K = 1 than when K > 1 (another summation order). Such layers are written as a multiply and a sum
# instead, so an agent's numbers do not depend on how many agents share the batch.


class _Names:
    """A layer's parameter keys, made once (the update runs these lookups ~100 times)."""

    _cache: dict[str, tuple[str, str, str]] = {}

    @classmethod
    def of(cls, key: str) -> tuple[str, str, str]:
        names = cls._cache.get(key)
        if names is None:
            names = cls._cache[key] = (key + ".weight", key + ".bias", key + ".weight.T")
        return names


def _linear(p: dict, key: str, h: torch.Tensor) -> torch.Tensor:
    weight, bias, transposed = _Names.of(key)
    w = p[weight]
    width = w.shape[2]
    if width == 1:
        return (h * p[transposed]).sum(2, keepdim=True).add_(p[bias])
    if width <= _THIN:  # out^T = W^T h^T: MKL is 2x faster in this orientation for a thin output
        return torch.baddbmm(p[bias].transpose(1, 2), p[transposed], h.transpose(1, 2)).transpose(1, 2)
    return torch.baddbmm(p[bias], h, w)


def _back(p: dict, key: str, delta: torch.Tensor) -> torch.Tensor:
    """d loss / d layer input, from d loss / d layer output."""
    transposed = _Names.of(key)[2]
    if delta.shape[2] == 1:
        return delta * p[transposed]
    return torch.bmm(delta, p[transposed])


def _layer_grads(g: dict, key: str, inputs: torch.Tensor, delta: torch.Tensor) -> None:
    """Write the layer's weight and bias gradients into their views ``g`` of the flat gradient.

    The weight's product is taken in the orientation whose result has the wider rows (inputs^T
    delta [in, out] or delta^T inputs [out, in]): MKL is up to 4x faster so for a thin layer.
    The product is made apart and copied in: `out=` into the strided views of K > 1 leaves MKL
    for a slow kernel, and into K = 1's contiguous ones it takes another kernel than K > 1 for
    some shapes (other bits: an agent would depend on its population's size)."""
    weight, bias, transposed = _Names.of(key)
    w = g[weight]
    if w.shape[2] == 1:  # [K, 1, in], the transposed view of the [K, in, 1] weight
        torch.sum(inputs * delta, 1, keepdim=True, out=g[transposed])
    elif w.shape[1] > w.shape[2]:
        g[transposed].copy_(torch.bmm(delta.transpose(1, 2), inputs))
    else:
        w.copy_(torch.bmm(inputs.transpose(1, 2), delta))
    torch.sum(delta, 1, keepdim=True, out=g[bias])


def _mlp_backward(g: dict, p: dict, keys: list, inputs: list, delta: torch.Tensor) -> None:
    """Gradients of a ReLU MLP's layers ``keys`` (last first), given d loss / d its output."""
    for i in range(len(keys) - 1, -1, -1):
        _layer_grads(g, keys[i], inputs[i], delta)
        if i:
            delta = _relu_backward(_back(p, keys[i], delta), inputs[i], 0)


def online_half(cache: list[torch.Tensor], k: int) -> list[torch.Tensor]:
    """The first k rows of every tensor a forward over 2k rows kept (the online networks')."""
    return [t[:k] for t in cache]


class BatchedActor:
    """mu(s) = tanh(W_L relu(... relu(W_1 s + b_1) ...) + b_L)."""

    def __init__(self, layout: Layout):
        self.layout = layout
        self.keys = [key[: -len(".weight")] for key in layout.entries if key.endswith(".weight")]

    def forward(self, p: dict, x: torch.Tensor, keep: bool = False):
        """Actions [K, B, act]; with keep=True also the cache `backward` needs (layer inputs, mu)."""
        inputs = []
        h = x
        last = len(self.keys) - 1
        for i, key in enumerate(self.keys):
            inputs.append(h)
            z = _linear(p, key, h)
            h = z.tanh_() if i == last else z.relu_()
        return (h, [*inputs, h]) if keep else h

    def backward(self, g: dict, p: dict, cache: list, d_mu: torch.Tensor, d_z_scale=None) -> None:
        """Gradients of the loss by every parameter into ``g``, given d loss / d mu [K, B, act].

        ``d_z_scale`` [K, 1, 1]: the loss also has lambda * mean ||z||^2 on the output before
        tanh (z, recomputed from the last layer's input); its gradient is d_z_scale * z, with
        d_z_scale = 2 lambda / B."""
        *inputs, mu = cache
        delta = _tanh_backward(d_mu, mu)
        if d_z_scale is not None:
            delta.addcmul_(d_z_scale, _linear(p, self.keys[-1], inputs[-1]))
        _mlp_backward(g, p, self.keys, inputs, delta)


class BatchedTwoPathCritic:
    """MATLAB's critic: state path (ReLU between, last layer linear) + action path, ReLU, head."""

    def __init__(self, layout: Layout):
        self.layout = layout
        self.keys = [
            k[: -len(".weight")] for k in layout.entries if k.startswith("state_path") and k.endswith("weight")
        ]

    def hidden(self, p: dict, x: torch.Tensor, a: torch.Tensor) -> list:
        """The cache up to the head's input: state path inputs, the action, relu(state + action path)."""
        inputs = []
        h = x
        last = len(self.keys) - 1
        for i, key in enumerate(self.keys):
            inputs.append(h)
            h = _linear(p, key, h)
            if i < last:
                h.relu_()
        r = torch.baddbmm(h, a, p["action_path.weight"]).add_(p["action_path.bias"]).relu_()
        return [*inputs, a, r]

    def forward(self, p: dict, x: torch.Tensor, a: torch.Tensor, keep: bool = False):
        cache = self.hidden(p, x, a)
        q = _linear(p, "head.1", cache[-1])
        return (q, cache) if keep else q

    def _delta(self, p: dict, r: torch.Tensor, d_q: torch.Tensor) -> torch.Tensor:
        """d loss / d (state path + action path), [K, B, h]."""
        return _relu_backward(d_q * p["head.1.weight.T"], r, 0)

    def backward(self, g: dict, p: dict, cache: list, d_q: torch.Tensor) -> None:
        *inputs, a, r = cache
        _layer_grads(g, "head.1", r, d_q)
        delta = self._delta(p, r, d_q)
        _layer_grads(g, "action_path", a, delta)
        _mlp_backward(g, p, self.keys, inputs, delta)

    def action_gradient(self, p: dict, cache: list, d_q: torch.Tensor) -> torch.Tensor:
        """d loss / d a [K, B, act]: the actor's update needs only this of the critic. ``d_q`` may
        be [K, 1, 1] (the same for every sample: the actor's loss is a mean)."""
        return torch.bmm(self._delta(p, cache[-1], d_q), p["action_path.weight.T"])


class BatchedConcatCritic:
    """Q(s, a) as one MLP over [s, a] (ReLU between, linear output)."""

    def __init__(self, layout: Layout, obs_dim: int):
        self.layout = layout
        self.obs_dim = obs_dim
        self.keys = [k[: -len(".weight")] for k in layout.entries if k.endswith(".weight")]

    def _layers(self, p: dict, x: torch.Tensor, a: torch.Tensor, count: int):
        inputs = []
        h = torch.cat([x, a], dim=2)
        last = len(self.keys) - 1
        for i, key in enumerate(self.keys[:count]):
            inputs.append(h)
            h = _linear(p, key, h)
            if i < last:
                h.relu_()
        return h, inputs

    def hidden(self, p: dict, x: torch.Tensor, a: torch.Tensor) -> list:
        """The inputs of every layer, the output layer's last (its product is not needed)."""
        h, inputs = self._layers(p, x, a, len(self.keys) - 1)
        return [*inputs, h]

    def forward(self, p: dict, x: torch.Tensor, a: torch.Tensor, keep: bool = False):
        q, inputs = self._layers(p, x, a, len(self.keys))
        return (q, inputs) if keep else q

    def backward(self, g: dict, p: dict, inputs: list, d_q: torch.Tensor) -> None:
        _mlp_backward(g, p, self.keys, inputs, d_q)

    def action_gradient(self, p: dict, inputs: list, d_q: torch.Tensor) -> torch.Tensor:
        delta = d_q
        for i in range(len(self.keys) - 1, 0, -1):
            delta = _relu_backward(_back(p, self.keys[i], delta), inputs[i], 0)
        w_action = p[f"{self.keys[0]}.weight"][:, self.obs_dim :, :]
        return torch.bmm(delta, w_action.transpose(1, 2))


def make_batched_critic(style: str, layout: Layout, obs_dim: int):
    if style == "two_path":
        return BatchedTwoPathCritic(layout)
    return BatchedConcatCritic(layout, obs_dim)
