"""One agent of a population: what it owns besides its networks and replay buffer.

Its config, its two generators (warm-up actions and noise; minibatch indices) derived from its
seed, its noise process, counters, episode bookkeeping, reward window, training log and run
directory. A member writes the files of a run directory, so every tool that reads one reads a
member's. The stop rules (`stop_reason`) are here once, for training and for `--resume`.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from agents import checkpoint, rundir
from agents.config import Config
from agents.envs import episode_seed, info_array
from agents.metrics import MovingAverage
from agents.noise import make_noise


@dataclass
class Counters:
    """Everything countable a resume must restore."""

    global_step: int = 0  # env steps over all of the agent's robots
    episodes: int = 0  # finished episodes
    episodes_started: int = 0  # also the index of the next episode's seed
    updates: int = 0  # gradient steps
    successes: int = 0
    success_reports: int = 0  # finished episodes whose env reported `success`


def stop_reason(config: Config, counters: Counters, average_reward: float) -> str | None:
    """Why a run with these counters is done under this config, None while it trains on: the
    windowed average reached `stop_average_reward` (MATLAB's StopTrainingValue), or the episode
    or the step budget is spent."""
    if config.stop_average_reward is not None and counters.episodes and average_reward >= config.stop_average_reward:
        return "average reward"
    if config.episodes is not None and counters.episodes >= config.episodes:
        return "episodes"
    if config.steps is not None and counters.global_step >= config.steps:
        return "steps"
    return None


@dataclass
class Member:
    config: Config
    run_dir: Path
    rulebook_sha256: str | None
    num_envs: int
    act_dim: int
    counters: Counters = field(default_factory=Counters)
    reason: str = ""  # why it stopped; "" while it trains
    records: list = field(default_factory=list)
    evaluations: list = field(default_factory=list)  # `selection.record`'s entries, oldest first
    # seconds spent training it in the processes before this one (a resume goes on from there);
    # not a counter: two runs that are equal step for step differ in it
    wall_time_before: float = 0.0

    def __post_init__(self):
        self.run_dir = Path(self.run_dir)
        action_seq, sampling_seq = np.random.SeedSequence(self.config.seed).spawn(2)
        self.action_rng = np.random.default_rng(action_seq)
        self.sampling_rng = np.random.default_rng(sampling_seq)
        self.noise = make_noise(self.config, self.num_envs, self.act_dim)
        self.reward_average = MovingAverage(self.config.average_window)
        n = self.num_envs
        self.slot_episode = np.arange(n, dtype=np.int64)
        self.counters.episodes_started = n
        self.episode_reward = np.zeros(n, dtype=np.float64)
        self.episode_length = np.zeros(n, dtype=np.int64)
        self.episode_q0 = np.zeros(n, dtype=np.float64)
        self.last_checkpoint_episode = 0
        self.log = None
        self.final: dict | None = None  # the checkpoint payload at its finish
        self.final_iteration = 0  # the population step it finished at

    @property
    def name(self) -> str:
        return self.run_dir.name

    @property
    def training(self) -> bool:
        return not self.reason

    def seeds(self) -> list[int]:
        """The seed of the episode each slot runs (its index in this agent's episode order)."""
        return [episode_seed(self.config.seed, i) for i in self.slot_episode]

    def number_episodes(self, mask: np.ndarray) -> None:
        count = int(mask.sum())
        self.slot_episode[mask] = self.counters.episodes_started + np.arange(count)
        self.counters.episodes_started += count

    def begin_episodes(self, mask: np.ndarray, q0: np.ndarray) -> None:
        self.episode_reward[mask] = 0.0
        self.episode_length[mask] = 0
        if self.noise is not None:
            self.noise.reset(mask)
        self.episode_q0[mask] = q0[mask]

    def start_clock(self) -> None:
        self._clock = time.perf_counter()

    @property
    def wall_time(self) -> float:
        """Seconds spent training it, this process and the earlier ones."""
        return self.wall_time_before + time.perf_counter() - self._clock

    def finish_episodes(self, records: list[dict]) -> None:
        """Number, average and log the records of this agent's episodes that just ended."""
        logging = self.training  # every episode of the step that ends the run is logged
        for record in records:
            close_episode(record, self.counters, self.reward_average, self.wall_time)
            if logging:
                self.log.write(json.dumps(record) + "\n")
                self.records.append(record)
                self.reason = self.reason or self.stop_reason() or ""
        if self.log is not None:
            self.log.flush()

    restarted = False

    def stop_reason(self) -> str | None:
        return stop_reason(self.config, self.counters, self.reward_average.mean)

    @property
    def success_rate(self) -> float | None:
        c = self.counters
        return c.successes / c.success_reports if c.success_reports else None

    # --- persistence ----------------------------------------------------------------------------
    def payload(
        self, agent_state: dict, buffer_state: dict | None, obs_dim: int, exact_env: bool, seeded: bool = True
    ) -> dict:
        """This agent's checkpoint (what `fuzzynav evaluate` reads), plus its episodes in progress.

        exact_env: the robots' state goes with it, so a resume continues mid-episode exactly.
        seeded: its episodes start from their own seeds (not the env's autoreset), so a resume
        at an episode boundary is exact."""
        import random

        import torch

        return {
            "config": self.config.to_dict(),
            "obs_dim": obs_dim,
            "act_dim": self.act_dim,
            "rulebook_sha256": self.rulebook_sha256,
            "agent": agent_state,
            "buffer": buffer_state,
            "noise": self.noise.state_dict() if self.noise is not None else None,
            "rng": {
                "actions": checkpoint.generator_state(self.action_rng),
                "sampling": checkpoint.generator_state(self.sampling_rng),
                "python": random.getstate(),
                "numpy": checkpoint.legacy_numpy_state(),
                "torch": torch.get_rng_state(),
            },
            "counters": vars(self.counters).copy(),
            "wall_time_s": round(self.wall_time, 3),
            "reward_window": list(self.reward_average.values),
            "slot_episode": self.slot_episode.tolist(),
            "exact": seeded and (exact_env or bool(np.all(self.episode_length == 0))) and buffer_state is not None,
            "reason": self.reason,
            "evaluations": [dict(e) for e in self.evaluations],
            "episodes_in_progress": {
                "reward": self.episode_reward.copy(),
                "length": self.episode_length.copy(),
                "q0": self.episode_q0.copy(),
            },
        }

    def restore(self, data: dict) -> None:
        """The bookkeeping part of `payload` (networks and buffer are the population's)."""
        if data.get("noise") is not None and self.noise is not None:
            self.noise.load_state_dict(data["noise"])
        states = data["rng"]
        self.action_rng = checkpoint.restore_generator(states["actions"])
        self.sampling_rng = checkpoint.restore_generator(states["sampling"])
        self.counters = Counters(**data["counters"])
        self.wall_time_before = float(data.get("wall_time_s", 0.0))  # older checkpoints lack it
        self.reward_average = MovingAverage(self.config.average_window, list(data["reward_window"]))
        self.slot_episode = np.asarray(data["slot_episode"], dtype=np.int64).copy()
        was_finished = bool(data.get("reason"))
        self.reason = self.stop_reason() or ""
        # a new budget for an agent whose robots went on without it: it starts new episodes
        self.restarted = was_finished and self.training and int(data.get("dark_steps", 0)) > 0
        progress = data.get("episodes_in_progress")
        if progress is not None:
            self.episode_reward = np.asarray(progress["reward"], dtype=np.float64).copy()
            self.episode_length = np.asarray(progress["length"], dtype=np.int64).copy()
            self.episode_q0 = np.asarray(progress["q0"], dtype=np.float64).copy()
        self.last_checkpoint_episode = self.counters.episodes
        self.evaluations = [dict(e) for e in data.get("evaluations", [])]  # older checkpoints have none

    def open_log(self) -> None:
        self.log = open(self.run_dir / rundir.LOG, "a")

    def close_log(self) -> None:
        if self.log is not None:
            self.log.close()
            self.log = None


def episode_records(info, done, terminated, truncated, n, reward, length, q0) -> list[dict]:
    """One record per robot that just finished, in robot order."""
    success = info_array(info, "success", n, dtype=np.float64) if "success" in info else None
    collision = info_array(info, "collision", n, dtype=np.float64) if "collision" in info else None
    path_length = info_array(info, "path_length", n) if "path_length" in info else None
    out = []
    for i in np.flatnonzero(done):
        out.append(
            {
                "reward": float(reward[i]),
                "q0": float(q0[i]),
                "length": int(length[i]),
                "success": _flag(success, i),
                "collision": _flag(collision, i),
                "path_length": None if path_length is None or np.isnan(path_length[i]) else float(path_length[i]),
                "terminated": bool(terminated[i]),
                "truncated": bool(truncated[i]),
            }
        )
    return out


def _flag(values: np.ndarray | None, i: int) -> bool | None:
    if values is None or np.isnan(values[i]):
        return None
    return bool(values[i])


def close_episode(record: dict, counters: Counters, reward_average: MovingAverage, wall_time: float) -> None:
    """Number a finished episode's record, add its moving average and wall time, count its success."""
    counters.episodes += 1
    record["episode"] = counters.episodes
    record["step"] = counters.global_step
    record["average_reward"] = reward_average.add(record["reward"])
    record["wall_time_s"] = round(wall_time, 3)
    if record["success"] is not None:
        counters.success_reports += 1
        counters.successes += int(record["success"])
