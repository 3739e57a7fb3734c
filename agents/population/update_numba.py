"""`BatchedDDPG.update` as one compiled call (numba): the same mathematics on the same buffers;
and `act` / `q_value`, the forwards of acting, on the same code.

The torch update (`learner.py`, `networks.py`, `optim.py`) is dispatch-bound at small K: about
100 tensor operations of a few microseconds each around ~0.1 ms of arithmetic. Here the critic
step, the actor step through the updated critic and the soft target update of every agent run
in one call, agent after agent, on numpy views of the learner's own tensors (parameters [2K, P],
gradients, Adam's moments and step counts), so checkpoints, `holding` and resume see no
difference. An agent's arithmetic does not depend on its population: the loop runs the same
code on its rows whatever K is.

Both critic styles are one shape here: an MLP (ReLU between layers, linear output) into whose
layer `inject` the action enters through its own weight (the concat critic's first-layer rows
for the action; the two-path critic's action path, with its bias, into the state path's last
layer, whose sum the head's ReLU takes). The actor is an MLP with tanh on its output.

Importing this module imports numba; `learner.py` imports it only when it is used.
"""

from __future__ import annotations

import numba
import numpy as np
import torch
from threadpoolctl import ThreadpoolController

from agents.population.gemm_numba import gemm
from agents.population.layout import Layout

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")

# hyper columns (one row per agent, in the parameters' dtype)
GAMMA, TAU, L2, CLIP, CRITIC_SCALE, ACTOR_SCALE, NORM_EPS, ONE, Z_SCALE = range(9)
# adam columns (float64, as torch's fused Adam takes them): learning rates, then RowAdam's constants
ACTOR_LR, CRITIC_LR, BETA1, BETA2, ADAM_EPS = range(5)


def layer_table(layout: Layout, keys: list[str], state_rows: int | None = None) -> np.ndarray:
    """Rows (weight offset, bias offset, in, out) of the layers ``keys`` in order, offsets into the
    network's part of a parameter row. ``state_rows`` limits the first layer's input to its first
    rows (the concat critic's state part)."""
    rows = []
    for i, key in enumerate(keys):
        w, b = layout.entries[key + ".weight"], layout.entries[key + ".bias"]
        width = state_rows if (i == 0 and state_rows is not None) else w.rows
        rows.append((w.offset, b.offset, width, w.cols))
    return np.array(rows, dtype=np.int64).reshape(-1, 4)


def segment_table(layout: Layout) -> np.ndarray:
    """Rows (offset, size, is_weight) of every parameter: the segments of per-parameter clipping."""
    rows = [(e.offset, e.size, int(e.is_weight)) for e in layout.entries.values()]
    return np.array(rows, dtype=np.int64)


def critic_tables(style: str, layout: Layout, obs_dim: int, act_dim: int):
    """(layer table, injection [layer, weight offset, bias offset or -1, act_dim]) of a critic."""
    if style == "concat":
        keys = [k[: -len(".weight")] for k in layout.entries if k.endswith(".weight")]
        layers = layer_table(layout, keys, state_rows=obs_dim)
        first = layers[0]
        inject = (0, first[0] + obs_dim * first[3], -1, act_dim)  # the first weight's action rows
        return layers, np.array(inject, dtype=np.int64)
    keys = [k[: -len(".weight")] for k in layout.entries if k.startswith("state_path") and k.endswith(".weight")]
    layers = layer_table(layout, [*keys, "head.1"])
    w, b = layout.entries["action_path.weight"], layout.entries["action_path.bias"]
    inject = (len(keys) - 1, w.offset, b.offset, act_dim)
    return layers, np.array(inject, dtype=np.int64)


# --- products (gemm: C BLAS, transposes as flags) --------------------------------------------------


@_jit
def _weight(row, offset, rows, cols):
    return row[offset : offset + rows * cols].reshape(rows, cols)


@_jit
def _forward(row, layers, x, inject, a, tanh_out):
    """Layer inputs of an MLP over x (the last entry: its output), ReLU between layers; the
    action ``a`` joins layer inject[0] when inject[0] >= 0; tanh on the output if ``tanh_out``."""
    cache = [x]
    h = x
    last = layers.shape[0] - 1
    for i in range(layers.shape[0]):
        w_off, b_off, n_in, n_out = layers[i, 0], layers[i, 1], layers[i, 2], layers[i, 3]
        z = np.empty((h.shape[0], n_out), dtype=h.dtype)
        gemm(h, _weight(row, w_off, n_in, n_out), z, False, False, 0)
        if i == inject[0]:
            gemm(a, _weight(row, inject[1], inject[3], n_out), z, False, False, 1)
        bias = row[b_off : b_off + n_out]
        extra = row[inject[2] : inject[2] + n_out] if (i == inject[0] and inject[2] >= 0) else bias[:0]
        batch = z.shape[0]
        for r in range(batch):
            for c in range(n_out):
                v = z[r, c] + bias[c]
                if extra.size:
                    v += extra[c]
                if i < last:
                    v = v if v > 0 else v * 0  # ReLU (v * 0: the dtype's zero)
                elif tanh_out:
                    v = np.tanh(v)
                z[r, c] = v
        cache.append(z)
        h = z
    return cache


@_jit
def _bias_grad(grad, offset, delta):
    n_out = delta.shape[1]
    out = grad[offset : offset + n_out]
    out[:] = 0
    for r in range(delta.shape[0]):
        for c in range(n_out):
            out[c] += delta[r, c]


@_jit
def _relu_back(delta, h):
    """d loss / d z from d loss / d relu(z), where h = relu(z) (as torch's threshold_backward).
    A select, not a conditional store: the compiler vectorises it (10x faster at 256 x 400)."""
    for r in range(delta.shape[0]):
        for c in range(delta.shape[1]):
            delta[r, c] = delta[r, c] if h[r, c] > 0 else 0


@_jit
def _backward(row, grad, layers, cache, inject, a, delta, need_grads, stop):
    """Backpropagate d loss / d output ``delta`` through layers last..stop; with need_grads, write
    every weight and bias gradient into ``grad`` (the network's gradient row, laid out as ``row``).
    Returns d loss / d (output of layer stop, before its activation)."""
    for i in range(layers.shape[0] - 1, stop - 1, -1):
        w_off, b_off, n_in, n_out = layers[i, 0], layers[i, 1], layers[i, 2], layers[i, 3]
        if need_grads:
            gemm(cache[i], delta, _weight(grad, w_off, n_in, n_out), True, False, 0)
            _bias_grad(grad, b_off, delta)
            if i == inject[0]:
                gemm(a, delta, _weight(grad, inject[1], inject[3], n_out), True, False, 0)
                if inject[2] >= 0:
                    _bias_grad(grad, inject[2], delta)
        if i > stop:
            below = np.empty((delta.shape[0], n_in), dtype=delta.dtype)
            gemm(delta, _weight(row, w_off, n_in, n_out), below, False, True, 0)
            _relu_back(below, cache[i])
            delta = below
    return delta


# --- L2, clipping, Adam, targets --------------------------------------------------------------------


@_jit
def _regularise(grad, row, segments, l2, clip, per_parameter, eps, one):
    """grad += l2 * w on weights; then scale each segment (or the whole network) to norm <= clip."""
    if l2 != 0:
        for s in range(segments.shape[0]):
            if segments[s, 2]:
                for j in range(segments[s, 0], segments[s, 0] + segments[s, 1]):
                    grad[j] += row[j] * l2
    if not clip > 0:
        return
    if per_parameter:
        for s in range(segments.shape[0]):
            _clip_norm(grad, segments[s, 0], segments[s, 0] + segments[s, 1], clip, eps, one)
    else:
        _clip_norm(grad, segments[0, 0], segments[-1, 0] + segments[-1, 1], clip, eps, one)


@_jit
def _clip_norm(grad, start, stop, clip, eps, one):
    """Scale grad[start:stop] so that its norm is at most clip (MATLAB's l2norm threshold)."""
    total = grad[start] * 0
    for j in range(start, stop):
        total += grad[j] * grad[j]
    scale = min(clip / (np.sqrt(total) + eps), one)
    for j in range(start, stop):
        grad[j] *= scale


@_jit
def _adam(param, grad, m, v, step, lr, beta1, beta2, eps):
    """torch's fused Adam arithmetic, ``step`` counting this one, in the parameters' dtype (as
    torch's CPU kernel for float32): the constants pass through an array of that dtype, since
    numba widens float32 * float64 to float64, and the loop in float64 ran 2-3x slower."""
    bias_correction1 = 1.0 - beta1**step
    c = np.empty(7, dtype=param.dtype)
    c[0], c[1], c[2], c[3] = lr / bias_correction1, np.sqrt(1.0 - beta2**step), beta1, beta2
    c[4], c[5], c[6] = 1.0 - beta1, 1.0 - beta2, eps
    step_size, correction, b1, b2, w1, w2, e = c[0], c[1], c[2], c[3], c[4], c[5], c[6]
    for j in range(param.size):
        g = grad[j]
        m[j] = m[j] * b1 + g * w1
        v[j] = v[j] * b2 + w2 * g * g
        param[j] -= step_size * m[j] / (np.sqrt(v[j]) / correction + e)


@_jit
def update(
    params, actor_grad, critic_grad, actor_m, actor_v, critic_m, critic_v, actor_steps, critic_steps,
    obs, actions, rewards, next_obs, terminated,
    actor_layers, critic_layers, inject, actor_segments, critic_segments, per_parameter, hyper, adam,
):  # fmt: skip
    """One DDPG step for every agent k: rows k (online) and K + k (target) of ``params``, each
    [actor | critic]; the tables' offsets count from the start of their network."""
    k_agents, split = actor_grad.shape
    no_action = np.full(4, -1, dtype=np.int64)  # the actor takes no action input
    for k in range(k_agents):
        online, target = params[k], params[k_agents + k]
        actor, critic = online[:split], online[split:]
        beta1, beta2, eps = adam[k, BETA1], adam[k, BETA2], adam[k, ADAM_EPS]
        one = hyper[k, ONE]
        s = np.ascontiguousarray(obs[k])
        a = np.ascontiguousarray(actions[k])
        s2 = np.ascontiguousarray(next_obs[k])
        batch = s.shape[0]

        # critic: y = r + gamma (1 - terminated) Q'(s', mu'(s')), L = mean((Q(s, a) - y)^2)
        mu2 = _forward(target[:split], actor_layers, s2, no_action, s2, True)[-1]
        q2 = _forward(target[split:], critic_layers, s2, inject, mu2, False)[-1]
        cache = _forward(critic, critic_layers, s, inject, a, False)
        q = cache[-1]
        gamma = hyper[k, GAMMA]
        d_q = np.empty_like(q)
        for r in range(batch):
            discount = gamma - gamma * terminated[k, r, 0]
            y = rewards[k, r, 0] + discount * q2[r, 0]
            d_q[r, 0] = (q[r, 0] - y) * hyper[k, CRITIC_SCALE]
        grad = critic_grad[k]
        _backward(critic, grad, critic_layers, cache, inject, a, d_q, True, 0)
        _regularise(grad, critic, critic_segments, hyper[k, L2], hyper[k, CLIP], per_parameter, hyper[k, NORM_EPS], one)
        critic_steps[k] += 1
        _adam(critic, grad, critic_m[k], critic_v[k], critic_steps[k], adam[k, CRITIC_LR], beta1, beta2, eps)

        # actor: maximise mean Q(s, mu(s)) through the critic just updated
        actor_cache = _forward(actor, actor_layers, s, no_action, s, True)
        mu = actor_cache[-1]
        cache = _forward(critic, critic_layers, s, inject, mu, False)
        d_q = np.full_like(q, hyper[k, ACTOR_SCALE])
        delta = _backward(critic, grad, critic_layers, cache, inject, mu, d_q, False, inject[0])
        d_mu = np.empty((batch, inject[3]), dtype=delta.dtype)
        gemm(delta, _weight(critic, inject[1], inject[3], delta.shape[1]), d_mu, False, True, 0)
        for r in range(batch):
            for c in range(d_mu.shape[1]):
                d_mu[r, c] *= one - mu[r, c] * mu[r, c]  # tanh's derivative
        z_scale = hyper[k, Z_SCALE]
        if z_scale != 0:  # + lambda * mean ||z||^2 on the output before tanh: its gradient 2 lambda z / B
            last = actor_layers.shape[0] - 1
            w_off, b_off, n_in, n_out = (
                actor_layers[last, 0],
                actor_layers[last, 1],
                actor_layers[last, 2],
                actor_layers[last, 3],
            )
            z = np.empty((batch, n_out), dtype=d_mu.dtype)
            gemm(actor_cache[last], _weight(actor, w_off, n_in, n_out), z, False, False, 0)
            for r in range(batch):
                for c in range(n_out):
                    d_mu[r, c] += z_scale * (z[r, c] + actor[b_off + c])
        grad = actor_grad[k]
        _backward(actor, grad, actor_layers, actor_cache, no_action, s, d_mu, True, 0)
        _regularise(grad, actor, actor_segments, hyper[k, L2], hyper[k, CLIP], per_parameter, hyper[k, NORM_EPS], one)
        actor_steps[k] += 1
        _adam(actor, grad, actor_m[k], actor_v[k], actor_steps[k], adam[k, ACTOR_LR], beta1, beta2, eps)

        # targets: theta' <- theta' + tau (theta - theta'), as torch's lerp for tau < 0.5
        tau = hyper[k, TAU]
        for j in range(online.size):
            target[j] += tau * (online[j] - target[j])


@_jit
def act(params, split, actor_layers, obs, out):
    """mu(s) of every agent's online actor: obs [K, N, obs_dim] -> out [K, N, act_dim]."""
    no_action = np.full(4, -1, dtype=np.int64)
    for k in range(obs.shape[0]):
        x = np.ascontiguousarray(obs[k])
        out[k] = _forward(params[k, :split], actor_layers, x, no_action, x, True)[-1]


@_jit
def q_value(params, split, actor_layers, critic_layers, inject, obs, out):
    """Q(s, mu(s)) of every agent's online networks: obs [K, N, obs_dim] -> out [K, N]."""
    no_action = np.full(4, -1, dtype=np.int64)
    for k in range(obs.shape[0]):
        x = np.ascontiguousarray(obs[k])
        mu = _forward(params[k, :split], actor_layers, x, no_action, x, True)[-1]
        out[k] = _forward(params[k, split:], critic_layers, x, inject, mu, False)[-1][:, 0]


class OneBlasThread:
    """Holds the BLAS libraries to one thread for the duration of a block, then restores them.

    These products are too small to share: OpenBLAS's own threads (one per core it may use) made a
    Pendulum-size update 13x slower in wall time on the shared 2-core machine (117 ms against 9).
    Scoped, not process-wide (no environment variable, no global setting left behind): a get per
    library when it already runs one thread (under `taskset` to one core), a set and a reset when not."""

    def __init__(self):
        self.libraries = [lib for lib in ThreadpoolController().lib_controllers if lib.user_api == "blas"]

    def __enter__(self):
        self.restore = []
        for lib in self.libraries:
            threads = lib.get_num_threads()
            if threads is not None and threads > 1:
                lib.set_num_threads(1)
                self.restore.append((lib, threads))

    def __exit__(self, *exc):
        for lib, threads in self.restore:
            lib.set_num_threads(threads)


class NumbaUpdate:
    """`update` bound to one `BatchedDDPG`'s buffers (numpy views of its tensors: shared memory)."""

    def __init__(self, learner):
        self.learner = learner
        self.one_thread = OneBlasThread()
        obs_dim, act_dim = learner.obs_dim, learner.act_dim
        actor_keys = learner.actor_net.keys
        self.actor_layers = layer_table(learner.actor_layout, actor_keys)
        style = learner.configs[0].critic_style
        self.critic_layers, self.inject = critic_tables(style, learner.critic_layout, obs_dim, act_dim)
        self.actor_segments = segment_table(learner.actor_layout)
        self.critic_segments = segment_table(learner.critic_layout)
        self.per_parameter = learner.configs[0].grad_clip_method != "global"
        self.buffers = (
            learner.parameters.numpy(),
            learner.actor_grad.numpy(),
            learner.critic_grad.numpy(),
            learner.actor_optimizer.exp_avg.numpy(),
            learner.actor_optimizer.exp_avg_sq.numpy(),
            learner.critic_optimizer.exp_avg.numpy(),
            learner.critic_optimizer.exp_avg_sq.numpy(),
            learner.actor_optimizer.step_counts.numpy(),
            learner.critic_optimizer.step_counts.numpy(),
        )
        actor_adam, critic_adam = learner.actor_optimizer, learner.critic_optimizer
        if (actor_adam.beta1, actor_adam.beta2, actor_adam.eps) != (
            critic_adam.beta1,
            critic_adam.beta2,
            critic_adam.eps,
        ):
            raise ValueError("the numba update takes one set of Adam constants for actor and critic")
        rates = zip(actor_adam.lr, critic_adam.lr)
        constants = (actor_adam.beta1, actor_adam.beta2, actor_adam.eps)
        self.adam = np.array([[a, c, *constants] for a, c in rates], dtype=np.float64)
        self._batch = None

    def _hyper(self, batch: int) -> np.ndarray:
        """Per-agent scalars in the parameters' dtype, made once per batch size."""
        if self._batch != batch:
            dtype = self.buffers[0].dtype
            rows = [
                [
                    c.gamma,
                    c.tau,
                    c.l2,
                    c.grad_clip,
                    2.0 / batch,
                    -1.0 / batch,
                    1e-6,
                    1.0,
                    2.0 * c.actor_preactivation_l2 / batch,
                ]
                for c in self.learner.configs
            ]
            self._batch, self._hyper_rows = batch, np.array(rows, dtype=np.float64).astype(dtype)
        return self._hyper_rows

    def act(self, obs: torch.Tensor) -> torch.Tensor:
        params = self.buffers[0]
        out = np.empty((*obs.shape[:2], self.learner.act_dim), dtype=params.dtype)
        with self.one_thread:
            act(params, self.learner.actor_layout.size, self.actor_layers, obs.numpy(), out)
        return torch.from_numpy(out)

    def q_value(self, obs: torch.Tensor) -> torch.Tensor:
        params = self.buffers[0]
        out = np.empty(obs.shape[:2], dtype=params.dtype)
        split = self.learner.actor_layout.size
        with self.one_thread:
            q_value(params, split, self.actor_layers, self.critic_layers, self.inject, obs.numpy(), out)
        return torch.from_numpy(out)

    def __call__(self, obs, actions, rewards, next_obs, terminated) -> None:
        batch = [t.numpy() for t in (obs, actions, rewards, next_obs, terminated)]
        with self.one_thread:
            update(
                *self.buffers,
                *batch,
                self.actor_layers,
                self.critic_layers,
                self.inject,
                self.actor_segments,
                self.critic_segments,
                self.per_parameter,
                self._hyper(obs.shape[1]),
                self.adam,
            )
