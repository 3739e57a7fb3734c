"""The DDPG update for K agents at once: the paper's equations (1)-(5), as `agents.ddpg`.

    (1) critic loss   L = mean((y - Q(s, a))^2)               per agent
    (2) target        y = r + gamma_k * (1 - terminated) * Q'(s', mu'(s'))
    (3) actor         maximise mean Q(s, mu(s))  (through the critic just updated)
    (4), (5) targets  theta' <- tau_k * theta + (1 - tau_k) * theta'

Parameters live in one flat buffer [2K, P] (rows: online, then target; columns: actor, then
critic); gradients in one [K, P] buffer per network, written in place by the backward. None of
them requires grad, so no call needs `torch.no_grad()` (whose context costs ~4 us per call). Hyperparameters
that do not change a tensor's shape (learning rates, gamma, tau, L2, clipping threshold) are per
agent. `state_dict(k)` / `load_state_dict(k, ...)` speak `agents.ddpg.DDPG`'s format, so a
population agent's checkpoint is an ordinary run's checkpoint.
"""

from __future__ import annotations

import functools
import warnings
from contextlib import contextmanager

import torch

from agents.config import Config
from agents.networks import Actor, make_critic
from agents.population.layout import Layout, actor_layout, critic_layout
from agents.population.networks import BatchedActor, make_batched_critic, online_half
from agents.population.optim import Regulariser, RowAdam

# Config fields that fix tensor shapes or the lockstep: equal across a population.
SHARED_KEYS = ("actor_hidden", "critic_style", "critic_hidden", "batch_size", "grad_clip_method")

# Which code runs `update`, `act` and `q_value`. "numba": one compiled call (`update_numba.py`);
# "torch": the tensor operations below, which run without numba and which the float64 tests hold
# to autograd. "auto" is numba where it is installed: measured faster at every K tried (matlab
# preset, one core, minibatch draw included: 334 against 909 us at K = 1, 4.4 against 5.2 ms at
# K = 16, 15.2 against 18.8 ms at K = 64), so there is no K at which to switch (docs/population.md).
UPDATES = ("auto", "numba", "torch")


class BatchedDDPG:
    def __init__(self, obs_dim: int, act_dim: int, configs: list[Config], update: str = "auto"):
        first = configs[0]
        for key in SHARED_KEYS:
            values = {repr(getattr(c, key)) for c in configs}
            if len(values) > 1:
                raise ValueError(f"a population needs one {key} for every agent, got {sorted(values)}")
        self.k = k = len(configs)
        self.obs_dim, self.act_dim = int(obs_dim), int(act_dim)
        self.configs = list(configs)
        self.actor_layout = actor_layout(obs_dim, act_dim, list(first.actor_hidden))
        self.critic_layout = critic_layout(first.critic_style, obs_dim, act_dim, list(first.critic_hidden))
        self.actor_net = BatchedActor(self.actor_layout)
        self.critic_net = make_batched_critic(first.critic_style, self.critic_layout, obs_dim)

        # One buffer [2K, actor | critic]: rows :K the online networks, rows K: their targets. The
        # target update is then one lerp_, and an online and a target network run as one batch.
        split = self.actor_layout.size
        self.parameters = torch.zeros(2 * k, split + self.critic_layout.size)
        self.actor, self.critic = self.parameters[:k, :split], self.parameters[:k, split:]
        self.actor_target, self.critic_target = self.parameters[k:, :split], self.parameters[k:, split:]
        for row, config in enumerate(configs):  # today's initialisation, from each agent's seed
            actor, critic = initial_modules(config, obs_dim, act_dim)
            self.actor_layout.load(self.actor[row], actor.state_dict())
            self.critic_layout.load(self.critic[row], critic.state_dict())
        self.parameters[k:] = self.parameters[:k]
        self.actor_grad = torch.zeros(k, split)  # the backward writes into these, in place
        self.critic_grad = torch.zeros(k, self.critic_layout.size)
        self._views()

        self.gamma = torch.tensor([float(c.gamma) for c in configs])[:, None, None]  # [K, 1, 1]
        taus = [float(c.tau) for c in configs]
        self.tau = taus[0] if len(set(taus)) == 1 else torch.tensor(taus)[:, None]
        lambdas = [float(c.actor_preactivation_l2) for c in configs]  # [K, 1, 1], None when all 0
        self._z_lambda = torch.tensor(lambdas)[:, None, None] if any(lambdas) else None
        l2, clip = [float(c.l2) for c in configs], [float(c.grad_clip) for c in configs]
        self.actor_regulariser = Regulariser(self.actor_layout, l2, clip, first.grad_clip_method)
        self.critic_regulariser = Regulariser(self.critic_layout, l2, clip, first.grad_clip_method)
        self.actor_optimizer = RowAdam(self.actor, self.actor_grad, [float(c.actor_lr) for c in configs])
        self.critic_optimizer = RowAdam(self.critic, self.critic_grad, [float(c.critic_lr) for c in configs])
        self._compiled = _compiled_update(self, update)
        self.update_backend = "torch" if self._compiled is None else "numba"

    def _views(self) -> None:
        split = self.actor_layout.size
        self.p_actor = self.actor_layout.views(self.actor)
        self.p_critic = self.critic_layout.views(self.critic)
        self.p_actors = self.actor_layout.views(self.parameters[:, :split])  # online then target, [2K, ...]
        self.p_critics = self.critic_layout.views(self.parameters[:, split:])
        self.g_actor = self.actor_layout.views(self.actor_grad)  # where the backward writes
        self.g_critic = self.critic_layout.views(self.critic_grad)
        self._online, self._targets = self.parameters[: self.k], self.parameters[self.k :]

    # --- acting ---------------------------------------------------------------------------------
    def act(self, obs: torch.Tensor) -> torch.Tensor:
        """mu(s) for obs [K, N, obs_dim] -> [K, N, act_dim]."""
        if self._compiled is not None:
            return self._compiled.act(obs)
        return self.actor_net.forward(self.p_actor, obs)

    def q_value(self, obs: torch.Tensor) -> torch.Tensor:
        """Q(s, mu(s)) [K, N]: MATLAB's 'Episode Q0' for first observations."""
        if self._compiled is not None:
            return self._compiled.q_value(obs)
        return self.critic_net.forward(self.p_critic, obs, self.act(obs))[..., 0]

    # --- learning -------------------------------------------------------------------------------
    def update(self, obs, actions, rewards, next_obs, terminated) -> None:
        """One gradient step on every agent's critic then actor, then the soft target updates.

        obs [K, B, obs_dim], actions [K, B, act_dim], rewards and terminated [K, B, 1]."""
        if self._compiled is not None:
            self._compiled(obs, actions, rewards, next_obs, terminated)
        else:
            self._torch_update(obs, actions, rewards, next_obs, terminated)

    def _torch_update(self, obs, actions, rewards, next_obs, terminated) -> None:
        """The update in torch operations. The actor's mu(s) and the target actor's mu'(s') are one
        forward over 2K rows, as are the critic's Q(s, a) and the target critic's Q'(s', mu'(s')):
        the actor does not change before its own step, and the critic changes only after both."""
        k, batch = self.k, obs.shape[1]
        critic_scale, actor_scale = self._scales(batch)
        states = torch.cat([obs, next_obs])
        mus, actor_cache = self.actor_net.forward(self.p_actors, states, keep=True)
        qs, critic_cache = self.critic_net.forward(self.p_critics, states, torch.cat([actions, mus[k:]]), keep=True)
        discount = torch.addcmul(self.gamma, self.gamma, terminated, value=-1.0)  # gamma * (1 - terminated)
        target = torch.addcmul(rewards, discount, qs[k:])
        d_q = torch.sub(qs[:k], target).mul_(critic_scale)
        self.critic_net.backward(self.g_critic, self.p_critic, online_half(critic_cache, k), d_q)
        self.critic_regulariser(self.critic_grad, self.critic)
        self.critic_optimizer.step()

        actor_cache = online_half(actor_cache, k)  # mu(s) is its last entry
        cache = self.critic_net.hidden(self.p_critic, obs, actor_cache[-1])  # through the updated critic
        d_mu = self.critic_net.action_gradient(self.p_critic, cache, actor_scale)  # d(-mean Q) / dQ = -1/B
        self.actor_net.backward(self.g_actor, self.p_actor, actor_cache, d_mu, self._preactivation_scale(batch))
        self.actor_regulariser(self.actor_grad, self.actor)
        self.actor_optimizer.step()

        self._targets.lerp_(self._online, self.tau)

    def _preactivation_scale(self, batch: int) -> torch.Tensor | None:
        """2 lambda_k / B per agent [K, 1, 1] (the gradient of lambda * mean ||z||^2 is that
        times z), made once per batch size; None when no agent has the term."""
        if self._z_lambda is None:
            return None
        if getattr(self, "_z_batch", None) != batch:
            self._z_batch, self._z_scale = batch, (2.0 / batch) * self._z_lambda
        return self._z_scale

    def _scales(self, batch: int) -> tuple[torch.Tensor, torch.Tensor]:
        """2 / B (the critic loss's derivative) and -1 / B (the actor's), made once per batch size."""
        if getattr(self, "_batch", None) != batch:
            self._batch, self._factors = batch, (torch.tensor(2.0 / batch), torch.full((1, 1, 1), -1.0 / batch))
        return self._factors

    @contextmanager
    def holding(self, agents):
        """Within the block, changes to these agents' rows are undone on exit (an agent that must
        not learn this step, inside a batched update)."""
        index = torch.as_tensor(agents, dtype=torch.long)
        tensors = [
            self.actor,
            self.critic,
            self.actor_target,
            self.critic_target,
            self.actor_optimizer.exp_avg,
            self.actor_optimizer.exp_avg_sq,
            self.critic_optimizer.exp_avg,
            self.critic_optimizer.exp_avg_sq,
        ]
        saved = [t[index].clone() for t in tensors]
        steps = [
            (o, k, o.steps[k].clone()) for o in (self.actor_optimizer, self.critic_optimizer) for k in index.tolist()
        ]
        try:
            yield
        finally:
            for t, s in zip(tensors, saved):
                t[index] = s
            for o, k, s in steps:
                o.steps[k].copy_(s)

    # --- one agent's state, in agents.ddpg.DDPG's format ---------------------------------------
    def state_dict(self, k: int) -> dict:
        return {
            "actor": self.actor_layout.export(self.actor[k]),
            "critic": self.critic_layout.export(self.critic[k]),
            "actor_target": self.actor_layout.export(self.actor_target[k]),
            "critic_target": self.critic_layout.export(self.critic_target[k]),
            "actor_optimizer": _adam_state(self.actor_optimizer, self.actor_layout, k),
            "critic_optimizer": _adam_state(self.critic_optimizer, self.critic_layout, k),
        }

    def load_state_dict(self, k: int, state: dict) -> None:
        self.actor_layout.load(self.actor[k], state["actor"])
        self.critic_layout.load(self.critic[k], state["critic"])
        self.actor_layout.load(self.actor_target[k], state["actor_target"])
        self.critic_layout.load(self.critic_target[k], state["critic_target"])
        _load_adam(self.actor_optimizer, self.actor_layout, k, state["actor_optimizer"])
        _load_adam(self.critic_optimizer, self.critic_layout, k, state["critic_optimizer"])


def _compiled_update(learner: BatchedDDPG, update: str):
    """The numba update bound to ``learner``'s buffers, or None for the torch one."""
    if update not in UPDATES:
        raise ValueError(f"update must be one of {', '.join(UPDATES)}, got {update!r}")
    if update == "torch":
        return None
    if learner.parameters.dtype not in (torch.float32, torch.float64):
        if update == "numba":
            raise ValueError(f"the numba update runs float32 and float64, not {learner.parameters.dtype}")
        return None
    compiled = _numba_update()
    if isinstance(compiled, Exception):
        if update == "numba":
            raise ImportError(f"the numba update needs numba, scipy and threadpoolctl ({compiled})") from compiled
        return None
    return compiled(learner)


@functools.cache  # a cached import, not state: once per process, so the fallback warns once
def _numba_update():
    try:
        from agents.population.update_numba import NumbaUpdate
    except (ImportError, RuntimeError) as error:  # a missing package, or numba without a cache location
        warnings.warn(
            f"the compiled DDPG update is unavailable ({type(error).__name__}: "
            f"{(str(error).strip().splitlines() or [''])[0]}): the torch update runs, about 3x slower at "
            "one agent (pip install 'fuzzyc[nav]' installs numba, scipy and threadpoolctl)",
            RuntimeWarning,
            stacklevel=4,
        )
        return error
    return NumbaUpdate


def initial_modules(config: Config, obs_dim: int, act_dim: int):
    """The actor and critic today's `DDPG` starts from: drawn from the run seed alone."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(config.seed)
        actor = Actor(obs_dim, act_dim, list(config.actor_hidden))
        critic = make_critic(config.critic_style, obs_dim, act_dim, list(config.critic_hidden))
    return actor, critic


def _adam_state(optimizer: RowAdam, layout: Layout, k: int) -> dict:
    return {
        "lr": optimizer.lr[k],
        "betas": [optimizer.beta1, optimizer.beta2],
        "eps": optimizer.eps,
        "exp_avg": list(layout.export(optimizer.exp_avg[k]).values()),
        "exp_avg_sq": list(layout.export(optimizer.exp_avg_sq[k]).values()),
        "steps": [optimizer.steps[k].clone() for _ in layout.entries],
    }


def _load_adam(optimizer: RowAdam, layout: Layout, k: int, state: dict) -> None:
    keys = list(layout.entries)
    if len(state["exp_avg"]) != len(keys):
        raise ValueError("optimizer state holds another number of parameters")
    layout.load(optimizer.exp_avg[k], dict(zip(keys, state["exp_avg"])))
    layout.load(optimizer.exp_avg_sq[k], dict(zip(keys, state["exp_avg_sq"])))
    optimizer.steps[k].copy_(torch.as_tensor(state["steps"][0]))
