"""Preallocated ring replay buffer of float32 numpy arrays.

`terminated` is stored, not `done`: a time-limit truncation is not a terminal state, so its
target still bootstraps through Q'(s', mu'(s')). Sampling is numpy integer indexing into the
preallocated arrays, then zero-copy `torch.from_numpy`.
"""

from __future__ import annotations

import numpy as np
import torch

FIELDS = ("obs", "actions", "rewards", "next_obs", "terminated")


class ReplayBuffer:
    def __init__(self, capacity: int, obs_dim: int, act_dim: int):
        self.capacity = int(capacity)
        self.obs_dim = int(obs_dim)
        self.act_dim = int(act_dim)
        self.obs = np.zeros((self.capacity, obs_dim), dtype=np.float32)
        self.actions = np.zeros((self.capacity, act_dim), dtype=np.float32)
        self.rewards = np.zeros(self.capacity, dtype=np.float32)
        self.next_obs = np.zeros((self.capacity, obs_dim), dtype=np.float32)
        self.terminated = np.zeros(self.capacity, dtype=np.float32)
        self.position = 0  # next slot to write
        self.size = 0  # filled slots, <= capacity

    def __len__(self) -> int:
        return self.size

    def add(self, obs, actions, rewards, next_obs, terminated) -> None:
        """Append a batch of transitions (leading dimension = count), wrapping around."""
        count = len(rewards)
        if count == 0:
            return
        if count > self.capacity:  # only the newest fit
            obs, actions, rewards, next_obs, terminated = (
                a[-self.capacity :] for a in (obs, actions, rewards, next_obs, terminated)
            )
            count = self.capacity
        slots = (self.position + np.arange(count)) % self.capacity
        self.obs[slots] = obs
        self.actions[slots] = actions
        self.rewards[slots] = rewards
        self.next_obs[slots] = next_obs
        self.terminated[slots] = terminated
        self.position = int((self.position + count) % self.capacity)
        self.size = min(self.size + count, self.capacity)

    def sample(self, batch_size: int, rng: np.random.Generator) -> tuple[torch.Tensor, ...]:
        """Uniform minibatch (with replacement) as float32 torch tensors."""
        index = rng.integers(0, self.size, size=batch_size)
        return tuple(torch.from_numpy(getattr(self, name)[index]) for name in FIELDS)

    def state_dict(self) -> dict:
        """Only the filled part, in slot order, plus the write position."""
        return {
            "capacity": self.capacity,
            "position": self.position,
            "size": self.size,
            **{name: getattr(self, name)[: self.size].copy() for name in FIELDS},
        }

    def load_state_dict(self, state: dict) -> None:
        if int(state["capacity"]) != self.capacity:
            raise ValueError(f"buffer capacity {state['capacity']} != {self.capacity}")
        size = int(state["size"])
        for name in FIELDS:
            getattr(self, name)[:size] = np.asarray(state[name])
        self.size = size
        self.position = int(state["position"])
