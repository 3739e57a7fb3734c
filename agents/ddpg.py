"""DDPG (Lillicrap et al. 2016) as the paper's equations (1)-(5).

    (1) critic loss   L = mean((y - Q(s, a))^2)
    (2) target        y = r + gamma * (1 - terminated) * Q'(s', mu'(s'))
    (3) actor         maximise mean Q(s, mu(s))  (gradient: grad_a Q * grad_theta mu)
    (4), (5) targets  theta' <- tau * theta + (1 - tau) * theta'

MATLAB's regularisation is reproduced: L2 on weights (not biases) added to the gradient, then
each parameter's gradient clipped to an L2 norm threshold (GradientThresholdMethod 'l2norm').
"""

from __future__ import annotations

import copy

import numpy as np
import torch
from torch import nn

from agents.config import Config
from agents.networks import Actor, make_critic
from agents.optim import Adam


class DDPG:
    def __init__(self, obs_dim: int, act_dim: int, config: Config):
        self.obs_dim = int(obs_dim)
        self.act_dim = int(act_dim)
        self.gamma = float(config.gamma)
        self.tau = float(config.tau)
        self.l2 = float(config.l2)
        self.preactivation_l2 = float(config.actor_preactivation_l2)
        self.grad_clip = float(config.grad_clip)
        self.grad_clip_method = config.grad_clip_method

        self.actor = Actor(obs_dim, act_dim, list(config.actor_hidden))
        self._actor_body = self.actor.net[:-1]  # its layers up to the tanh (the same modules), made once
        self.critic = make_critic(config.critic_style, obs_dim, act_dim, list(config.critic_hidden))
        self.actor_target = copy.deepcopy(self.actor).requires_grad_(False)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)

        self.actor_params = list(self.actor.parameters())
        self.critic_params = list(self.critic.parameters())
        self.actor_weights = [p for p in self.actor_params if p.dim() > 1]
        self.critic_weights = [p for p in self.critic_params if p.dim() > 1]
        # one fused C++ kernel per optimiser step (agents/optim.py says why not torch.optim)
        self.actor_optimizer = Adam(self.actor_params, lr=config.actor_lr)
        self.critic_optimizer = Adam(self.critic_params, lr=config.critic_lr)
        self._online = self.actor_params + self.critic_params
        self._targets = list(self.actor_target.parameters()) + list(self.critic_target.parameters())

    # --- acting ---------------------------------------------------------------------------------
    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        """Deterministic action mu(s) for a batch of observations [N, obs_dim]."""
        return self.actor(torch.from_numpy(np.asarray(obs, dtype=np.float32))).numpy()

    @torch.no_grad()
    def q_value(self, obs: np.ndarray) -> np.ndarray:
        """Critic estimate Q(s, mu(s)), MATLAB's 'Episode Q0' when s is a first observation."""
        obs = torch.from_numpy(np.asarray(obs, dtype=np.float32))
        return self.critic(obs, self.actor(obs)).numpy()

    # --- learning -------------------------------------------------------------------------------
    def update(self, obs, actions, rewards, next_obs, terminated) -> tuple[torch.Tensor, torch.Tensor]:
        """One gradient step on critic then actor, then soft target updates.

        Returns the two losses as 0-d tensors (no `.item()`: no sync in the hot loop)."""
        target = self.td_target(rewards, next_obs, terminated)
        critic_loss = (self.critic(obs, actions) - target).pow(2).mean()
        self.critic_optimizer.zero_grad()
        critic_loss.backward()
        self._regularise(self.critic_params, self.critic_weights)
        self.critic_optimizer.step()

        z = self._actor_body(obs)  # the actor's output before its tanh
        actor_loss = -self.critic(obs, torch.tanh(z)).mean()
        if self.preactivation_l2:
            actor_loss = actor_loss + self.preactivation_l2 * z.pow(2).sum(-1).mean()
        self.actor_optimizer.zero_grad()
        # inputs=: autograd skips the critic's weight gradients it does not need here.
        actor_loss.backward(inputs=self.actor_params)
        self._regularise(self.actor_params, self.actor_weights)
        self.actor_optimizer.step()

        with torch.no_grad():
            torch._foreach_lerp_(self._targets, self._online, self.tau)
        return critic_loss.detach(), actor_loss.detach()

    @torch.no_grad()
    def td_target(self, rewards, next_obs, terminated) -> torch.Tensor:
        """Equation (2). Only a real termination stops bootstrapping; a time limit does not."""
        next_q = self.critic_target(next_obs, self.actor_target(next_obs))
        return rewards + self.gamma * (1.0 - terminated) * next_q

    def _regularise(self, params: list[nn.Parameter], weights: list[nn.Parameter]) -> None:
        if self.l2:
            torch._foreach_add_([w.grad for w in weights], weights, alpha=self.l2)
        if not self.grad_clip:
            return
        grads = [p.grad for p in params]
        if self.grad_clip_method == "global":
            torch.nn.utils.clip_grad_norm_(params, self.grad_clip, foreach=True)
            return
        norms = torch.stack(torch._foreach_norm(grads))
        scales = (self.grad_clip / (norms + 1e-6)).clamp_(max=1.0)
        torch._foreach_mul_(grads, list(scales.unbind()))

    # --- persistence ----------------------------------------------------------------------------
    def state_dict(self) -> dict:
        return {
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "actor_target": self.actor_target.state_dict(),
            "critic_target": self.critic_target.state_dict(),
            "actor_optimizer": self.actor_optimizer.state_dict(),
            "critic_optimizer": self.critic_optimizer.state_dict(),
        }

    def load_state_dict(self, state: dict) -> None:
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.actor_target.load_state_dict(state["actor_target"])
        self.critic_target.load_state_dict(state["critic_target"])
        self.actor_optimizer.load_state_dict(state["actor_optimizer"])
        self.critic_optimizer.load_state_dict(state["critic_optimizer"])
