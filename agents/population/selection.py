"""Evaluation during training, and each agent's best actor kept (SB3's EvalCallback with
`best_model_save_path`; MATLAB's SaveAgentCriteria).

DDPG's last actor is a draw: the same agent that survives 96 % of its training episodes can
survive 14 % of the evaluation tasks after a few thousand more updates. So every `eval_every`
env steps the deterministic actors of the whole population drive `eval_episodes` tasks of the
training env (the same tasks each time, from `eval_seed`, all agents in one vector env), and an
agent whose mean return beats its best so far writes its checkpoint to `best.pt` beside its
`checkpoint.pt`. `evaluations.json` lists every evaluation. Nothing here draws from a training
random stream, so a run's episodes are the same with evaluations as without.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import torch

from agents import checkpoint, rundir
from agents.envs import drive_episodes, episode_seed, make_envs

BEST, LOG = rundir.BEST, rundir.EVALUATIONS


class Selection:
    """The evaluation env of a population and its schedule; `due` then `run` from the trainer."""

    def __init__(self, config, env_kwargs: dict, agents: int, obs_dim: int, scale):
        self.every, self.episodes = config.eval_every, config.eval_episodes
        self.agents, self.obs_dim, self.scale = agents, obs_dim, scale
        self.seeds = [episode_seed(config.eval_seed, i) for i in range(self.episodes)] * agents
        self.envs = make_envs(config.env_id, agents * self.episodes, env_kwargs)

    def due(self, member, env_steps: int) -> bool:
        """Whether the agent has crossed another multiple of `eval_every` since its last evaluation."""
        last = member.evaluations[-1]["step"] if member.evaluations else 0
        return env_steps // self.every > last // self.every

    def run(self, learner) -> dict:
        """Every agent's actor on the tasks: arrays [K, eval_episodes] per outcome."""
        k, m = self.agents, self.episodes

        def policy(obs: np.ndarray) -> np.ndarray:
            mu = learner.act(torch.from_numpy(obs.reshape(k, m, self.obs_dim))).numpy()
            return self.scale(mu.reshape(k * m, -1))

        out = drive_episodes(self.envs, policy, self.seeds)
        return {key: value.reshape(k, m) for key, value in out.items()}

    def close(self) -> None:
        self.envs.close()


def record(member, step: int, outcome: dict, k: int) -> bool:
    """Add agent k's evaluation to its history; True when it is its best so far (by mean return)."""
    returns = outcome["return"][k]
    success = outcome["success"][k]
    entry = {
        "step": int(step),
        "episode": member.counters.episodes,
        "mean_return": float(returns.mean()),
        "return_stderr": float(returns.std(ddof=1) / math.sqrt(len(returns))) if len(returns) > 1 else 0.0,
        "success_rate": float(success.mean()),
        "path_length": float(outcome["path_length"][k].mean()),
    }
    best = max((e["mean_return"] for e in member.evaluations), default=-math.inf)
    entry["best"] = entry["mean_return"] > best
    member.evaluations.append(entry)
    return entry["best"]


def summary(run_dir: Path) -> str | None:
    """One line on the run's best actor, for the CLIs; None without evaluations."""
    path = Path(run_dir) / LOG
    if not path.is_file():
        return None
    data = json.loads(path.read_text(encoding="utf-8"))
    b, n = data["best"], len(data["evaluations"])
    return (
        f"best actor {Path(run_dir) / BEST}: step {b['step']}, mean return {b['mean_return']:.1f} +- "
        f"{b['return_stderr']:.1f}, survival {b['success_rate']:.0%} on the evaluation tasks ({n} evaluations)"
    )


def write(member, payload: dict | None) -> None:
    """The agent's evaluations.json, and with `payload` (a new best) its best.pt, both atomically."""
    if payload is not None:
        checkpoint.save(member.run_dir / BEST, payload)
    best = max(member.evaluations, key=lambda e: e["mean_return"])
    rundir.write_json(member.run_dir / LOG, {"best": best, "evaluations": member.evaluations})
