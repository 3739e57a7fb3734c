"""Actor mu(s) and critic Q(s, a) for DDPG.

Two critic shapes: `concat` (one MLP over [s, a], as in the DDPG/TD3 papers) and `two_path`
(the MathWorks example: a state path and an action path summed, then ReLU and one output).
"""

from __future__ import annotations

import torch
from torch import nn


def mlp(sizes: list[int], output_activation: nn.Module | None = None) -> nn.Sequential:
    """Linear layers of the given widths, ReLU between them."""
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU())
    if output_activation is not None:
        layers.append(output_activation)
    return nn.Sequential(*layers)


class Actor(nn.Module):
    """Deterministic policy: observation -> action in [-1, 1] (tanh output)."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: list[int]):
        super().__init__()
        self.net = mlp([obs_dim, *hidden, act_dim], output_activation=nn.Tanh())

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs)


class ConcatCritic(nn.Module):
    """Q(s, a) as one MLP over the concatenated observation and action."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: list[int]):
        super().__init__()
        self.net = mlp([obs_dim + act_dim, *hidden, 1])

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([obs, action], dim=-1)).squeeze(-1)


class TwoPathCritic(nn.Module):
    """MATLAB's critic: state path obs -> h1 -> ReLU -> ... -> hk (linear), action path
    act -> hk (linear), add, ReLU, -> 1. With hidden [50, 25] this is SPEC's network."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: list[int]):
        super().__init__()
        self.state_path = mlp([obs_dim, *hidden])
        self.action_path = nn.Linear(act_dim, hidden[-1])
        self.head = nn.Sequential(nn.ReLU(), nn.Linear(hidden[-1], 1))

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.head(self.state_path(obs) + self.action_path(action)).squeeze(-1)


def make_critic(style: str, obs_dim: int, act_dim: int, hidden: list[int]) -> nn.Module:
    if style == "concat":
        return ConcatCritic(obs_dim, act_dim, hidden)
    if style == "two_path":
        return TwoPathCritic(obs_dim, act_dim, hidden)
    raise ValueError(f"unknown critic style {style!r}")
