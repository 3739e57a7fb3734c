"""The DDPG training loop: K agents in lockstep, one vector env of K x N robots, one batched update.

Each iteration: act (warm-up or actor + noise, per agent), step the env once for every robot,
store each agent's transitions in its own buffer, one batched gradient step for every agent that
learns, then close each agent's finished episodes (log, seeded reset, Q0) and checkpoint every N
episodes or M minutes. A single `fuzzynav train` is the population of one agent whose `out` is its
own run directory: its checkpoint.pt is then the population checkpoint (`store.as_run_checkpoint`).

What an agent computes depends only on its own seed, rulebook and hyperparameters: its rows
of every batched tensor are its own matrix products (tests/test_population_independence.py).
An agent that has finished its budget keeps stepping unseen (so the others' tensors keep their
shapes) but writes nothing more; its run directory holds its state at its finish.
"""

from __future__ import annotations

import random
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from agents import checkpoint
from agents.config import Config
from agents.envs import ActionScale, EnvError, dims, make_envs, reset_some, supports_reset_mask
from agents.interrupt import StopRequest, sigint_deferred
from agents.population import selection, store
from agents.population.buffer import BatchedReplayBuffer
from agents.population.exploration import Exploration
from agents.population.learner import SHARED_KEYS, BatchedDDPG
from agents.population.members import Counters, Member, episode_records
from agents.population.progress import PopulationProgress
from agents.population.selection import Selection
from agents.progress import Progress

# config fields every agent of a population must share: the env's shape and the lockstep
LOCKSTEP_KEYS = (
    "env_id",
    "num_envs",
    "buffer_size",
    "updates_per_step",
    "eval_every",
    "eval_episodes",
    "eval_seed",
    *SHARED_KEYS,
)
_ROW_ALIGN = 16  # acting rows per agent are padded so each agent's block is whole SIMD chunks


class Interrupted(RuntimeError):
    """Ctrl-C during training, after the checkpoint was saved; the message is its path."""


@dataclass
class Result:
    counters: Counters
    reason: str  # "episodes", "steps", "average reward" or "interrupted"
    average_reward: float
    checkpoint: Path
    records: list[dict] = field(default_factory=list)


@dataclass
class AgentSpec:
    config: Config
    run_dir: Path
    rulebook_sha256: str | None = None


def check_population(configs: list[Config]) -> None:
    for key in LOCKSTEP_KEYS:
        values = {repr(getattr(c, key)) for c in configs}
        if len(values) > 1:
            raise EnvError(f"a population needs one {key} for every agent, got {', '.join(sorted(values))}")
    common = [{k: v for k, v in c.env_kwargs.items() if k != "rulebook"} for c in configs]
    if any(c != common[0] for c in common):
        raise EnvError("a population shares its map and task: env_kwargs may differ only in the rulebook")


def population_env_kwargs(configs: list[Config]) -> dict:
    kwargs = {k: v for k, v in configs[0].env_kwargs.items() if k != "rulebook"}
    rulebooks = [c.env_kwargs.get("rulebook") for c in configs]
    if len(configs) == 1:
        if rulebooks[0] is not None:
            kwargs["rulebook"] = rulebooks[0]
    elif any(r is not None for r in rulebooks):
        kwargs["rulebooks"] = rulebooks
    return kwargs


def train_population(
    specs: list[AgentSpec],
    out: Path,
    *,
    resume: dict | None = None,
    progress: Progress | None = None,
    checkpoint_minutes: float = 5.0,
    update: str = "auto",
) -> list[Result]:
    """Train every agent of `specs` to its own budget; returns one `Result` per agent.

    The population checkpoint is `out/population.pt`, or, when `out` is the one agent's own run
    directory (a single `fuzzynav train`), that directory's checkpoint.pt. `progress` is a
    `PopulationProgress` or, for one agent, an `AgentProgress`. `update` picks the code of the
    DDPG update (`learner.UPDATES`; the benchmark runs both)."""
    out = Path(out)
    configs = [s.config for s in specs]
    check_population(configs)
    k_agents, n = len(specs), configs[0].num_envs
    single = k_agents == 1 and Path(specs[0].run_dir).resolve() == out.resolve()
    first = configs[0]
    random.seed(first.seed)  # only for envs that (wrongly) use a global RNG
    np.random.seed(first.seed % 2**32)

    envs = make_envs(first.env_id, k_agents * n, population_env_kwargs(configs))
    # Seeded resets of single robots where the env allows; else the env's own NEXT_STEP autoreset,
    # whose reset step is no transition (`pending` marks those robots). That env's own reset seeds
    # would tie one agent's episodes to the others', so only one agent may use it.
    seeded = supports_reset_mask(envs)
    if not seeded and k_agents > 1:
        envs.close()
        raise EnvError(
            f"{first.env_id}: a population of several agents needs a vector env that resets single "
            "sub-envs with a seed (options['reset_mask']); train one agent at a time"
        )
    pending = np.zeros((k_agents, n), dtype=bool)
    obs_dim, act_dim = dims(envs)
    scale = ActionScale(envs.single_action_space)
    members = [Member(s.config, s.run_dir, s.rulebook_sha256, n, act_dim) for s in specs]
    # its own env, built now: nothing it does may move a training stream
    evaluator = Selection(first, population_env_kwargs(configs), k_agents, obs_dim, scale) if first.eval_every else None
    learner = BatchedDDPG(obs_dim, act_dim, configs, update=update)
    buffer = BatchedReplayBuffer(k_agents, first.buffer_size, obs_dim, act_dim)

    rows = -(-n * act_dim // _ROW_ALIGN) * _ROW_ALIGN // act_dim if _ROW_ALIGN % act_dim == 0 else n
    acting = torch.zeros(k_agents, max(rows, n), obs_dim)  # padded observations for the actor
    obs = acting.numpy()[:, :n]  # [K, N, obs_dim], a view: writing it feeds the actor
    env_state = None
    if resume is not None:
        for k, (member, data) in enumerate(zip(members, resume["members"])):
            checkpoint.check_compatible(data, obs_dim, act_dim, f"{first.env_id} {first.env_kwargs}")
            member.restore(data)
            learner.load_state_dict(k, data["agent"])
            if data.get("buffer") is not None:
                buffer.load_state_dict(k, data["buffer"])
        env_state = resume.get("env")
        random.setstate(checkpoint.restore_python_state(resume["python"]))
        np.random.set_state(checkpoint.restore_legacy_numpy_state(resume["numpy"]))
    # every agent's episodes in progress as rows of [K, N] arrays (each member keeps views of its row)
    episodes = _EpisodesInProgress(members)
    exploration = Exploration(members, n, act_dim)  # every agent's noise process as rows of a few

    flat_obs = np.zeros((k_agents * n, obs_dim), dtype=np.float32)
    if env_state is not None and hasattr(envs.unwrapped, "load_state_dict"):
        envs.unwrapped.load_state_dict(env_state)
        obs[:] = np.asarray(resume["obs"], dtype=np.float32)
    else:  # every slot (re)starts its episode from that episode's seed
        everyone = np.ones(k_agents * n, dtype=bool)
        reset_some(envs, everyone, [s for m in members for s in m.seeds()], flat_obs)
        obs[:] = flat_obs.reshape(k_agents, n, obs_dim)
        q0 = learner.q_value(acting).numpy()[:, :n]
        for k, member in enumerate(members):
            member.begin_episodes(np.ones(n, dtype=bool), q0[k])
        env_state = None
    restart = np.array([m.restarted for m in members])
    if env_state is not None and restart.any():  # agents given a new budget start new episodes
        mask = np.repeat(restart, n)
        flat_obs[:] = obs.reshape(-1, obs_dim)
        reset_some(envs, mask, [s for m in members for s in m.seeds()], flat_obs)
        obs[:] = flat_obs.reshape(k_agents, n, obs_dim)
        q0 = learner.q_value(acting).numpy()[:, :n]
        for k in np.flatnonzero(restart):
            members[k].begin_episodes(np.ones(n, dtype=bool), q0[k])
    exact_env = seeded and hasattr(envs.unwrapped, "state_dict")

    for member in members:
        member.open_log()
        member.start_clock()
    progress = progress or PopulationProgress(k_agents, enabled=False)
    progress.begin(sum(m.counters.episodes for m in members), sum(m.counters.global_step for m in members))
    start = time.perf_counter()
    last_save = start
    batch_size = first.batch_size
    spare_rng = np.random.default_rng(0)  # draws for agents that must not learn this step
    sampling = [m.sampling_rng for m in members]  # minibatch generators (restored above, fixed since)
    # per-step counts and rules as [K] arrays; members' Counters are brought up to date (`count`)
    # where a record, a checkpoint or a stop rule reads them
    env_steps = np.array([m.counters.global_step for m in members], dtype=np.int64)
    updates = np.array([m.counters.updates for m in members], dtype=np.int64)
    random_steps = np.array([c.random_steps for c in configs], dtype=np.int64)
    learning_starts = np.array([c.learning_starts for c in configs], dtype=np.int64)
    min_buffer = np.array([max(c.batch_size, 1) for c in configs], dtype=np.int64)
    step_budget = np.array([np.iinfo(np.int64).max if c.steps is None else c.steps for c in configs])

    def count() -> None:
        for k, m in enumerate(members):
            m.counters.global_step, m.counters.updates = int(env_steps[k]), int(updates[k])

    def save_population() -> None:
        count()
        payload = {
            "members": [
                {**m.final, "dark_steps": iteration - m.final_iteration}
                if m.final is not None
                else {
                    "name": m.name,
                    **m.payload(learner.state_dict(k), _buffer_state(buffer, k, m), obs_dim, exact_env, seeded),
                }
                for k, m in enumerate(members)
            ],
            "env": envs.unwrapped.state_dict() if exact_env else None,
            "obs": obs.copy(),
            "python": random.getstate(),
            "numpy": checkpoint.legacy_numpy_state(),
        }
        with sigint_deferred():  # a second Ctrl-C must not cut the save short
            if single:
                checkpoint.save(checkpoint_path, store.as_run_checkpoint(payload))
                return
            store.save(out, payload)
            for k, m in enumerate(members):  # each run directory's own checkpoint, for evaluate
                if m.training:
                    checkpoint.save(
                        m.run_dir / checkpoint.FILENAME, m.payload(learner.state_dict(k), None, obs_dim, False)
                    )

    def evaluate(due: list[int]) -> None:
        """The due agents' actors on the evaluation tasks; a new best writes its best.pt."""
        outcome = evaluator.run(learner)
        for k in due:
            m = members[k]
            best = selection.record(m, m.counters.global_step, outcome, k)
            with sigint_deferred():
                selection.write(m, m.payload(learner.state_dict(k), None, obs_dim, False) if best else None)

    def finish(k: int, member: Member) -> None:
        """The agent's final state, kept for the population file and written to its run directory."""
        member.close_log()
        if single:  # the loop ends now, and the final save holds the robots' state as well
            return
        full = member.payload(learner.state_dict(k), _buffer_state(buffer, k, member), obs_dim, False)
        member.final, member.final_iteration = {"name": member.name, **full}, iteration
        with sigint_deferred():
            checkpoint.save(member.run_dir / checkpoint.FILENAME, full)

    checkpoint_path = store.path(out) if not single else out / checkpoint.FILENAME
    iteration = 0  # env steps taken by this process
    for member in members:  # an agent that had finished before this resume keeps its final state
        if not member.training:
            final = _final_of(resume, member.name)
            member.final = {"name": member.name, **final}
            member.final_iteration = -int(final.get("dark_steps", 0))
    training = np.array([m.training for m in members])

    stop_request = StopRequest()
    try:
        while training.any():
            if stop_request.pending:  # Ctrl-C: stop between steps, where the state is consistent
                raise KeyboardInterrupt
            # --- act ------------------------------------------------------------------------------
            warm = env_steps < random_steps
            mu = None if warm.all() else learner.act(acting).numpy()[:, :n]
            actions = exploration.actions(mu, warm)

            # --- step and store --------------------------------------------------------------------
            iteration += 1
            next_obs, rewards, terminated, truncated, info = envs.step(scale(actions.reshape(k_agents * n, act_dim)))
            next_obs = np.asarray(next_obs, dtype=np.float32).reshape(k_agents, n, obs_dim)
            rewards = np.asarray(rewards, dtype=np.float32).reshape(k_agents, n)
            terminated = np.asarray(terminated, dtype=bool).reshape(k_agents, n)
            truncated = np.asarray(truncated, dtype=bool).reshape(k_agents, n)
            if pending.any():  # the env's own autoreset: these robots were reset by this step, not stepped
                stepped = ~pending
                rewards, terminated, truncated = rewards * stepped, terminated & stepped, truncated & stepped
                buffer.add(obs, actions, rewards, next_obs, terminated.astype(np.float32), keep=stepped)
                episodes.step(rewards, stepped)
                env_steps += stepped.sum(axis=1)
            else:
                buffer.add(obs, actions, rewards, next_obs, terminated.astype(np.float32))
                episodes.step(rewards)
                env_steps += n

            # --- learn -----------------------------------------------------------------------------
            for _ in range(first.updates_per_step):
                learning = (env_steps >= learning_starts) & (buffer.size >= min_buffer)
                if not learning.any():
                    break
                rngs = sampling if learning.all() else [r if x else spare_rng for r, x in zip(sampling, learning)]
                batch = buffer.sample(batch_size, rngs)
                if learning.all():
                    learner.update(*batch)
                else:  # some agent is still in its warm-up: its rows must come out unchanged
                    with learner.holding(np.flatnonzero(~learning)):
                        learner.update(*batch)
                updates += learning

            # --- finished episodes -----------------------------------------------------------------
            done = terminated | truncated
            any_done = bool(done.any())
            obs[:] = next_obs
            if pending.any():  # their first observations came with this step: their episodes begin
                q0 = learner.q_value(acting).numpy()[:, :n]
                for k in np.flatnonzero(pending.any(axis=1)):
                    members[k].number_episodes(pending[k])
                    members[k].begin_episodes(pending[k], q0[k])
                pending[:] = False
            spent = training & (env_steps >= step_budget)
            if any_done or spent.any():
                count()
            if evaluator is not None:
                due = [k for k, m in enumerate(members) if m.final is None and evaluator.due(m, int(env_steps[k]))]
                if due:
                    count()
                    evaluate(due)
            if any_done:
                finished = np.flatnonzero(done.any(axis=1))
                for k in finished:
                    m = members[k]
                    part = _agent_info(info, k, n, k_agents)
                    records = episode_records(
                        part, done[k], terminated[k], truncated[k], n, m.episode_reward, m.episode_length, m.episode_q0
                    )
                    m.finish_episodes(records)
                if seeded:  # reset the finished robots now, each with its next episode's seed
                    for k in finished:
                        members[k].number_episodes(done[k])
                    flat_obs[:] = obs.reshape(-1, obs_dim)
                    reset_some(envs, done.reshape(-1), [s for m in members for s in m.seeds()], flat_obs)
                    obs[:] = flat_obs.reshape(k_agents, n, obs_dim)
                    q0 = learner.q_value(acting).numpy()[:, :n]
                    for k in finished:
                        members[k].begin_episodes(done[k], q0[k])
                else:
                    pending = done.copy()
            if any_done or spent.any():
                for k, m in enumerate(members):
                    if m.training:
                        m.reason = m.stop_reason() or ""
                    if not m.training and m.final is None:  # it just finished: keep and write its state
                        finish(k, m)
                training = np.array([m.training for m in members])
            if any_done:
                progress.report(members)
            due = any_done and any(
                m.training
                and m.config.checkpoint_every
                and m.counters.episodes - m.last_checkpoint_episode >= m.config.checkpoint_every
                for m in members
            )
            if due or (checkpoint_minutes and time.perf_counter() - last_save >= 60.0 * checkpoint_minutes):
                save_population()
                last_save = time.perf_counter()
                for m in members:
                    m.last_checkpoint_episode = m.counters.episodes
    except KeyboardInterrupt:
        stop_request.restore()
        save_population()
        progress.close()
        for m in members:
            m.close_log()
        envs.close()
        if evaluator is not None:
            evaluator.close()
        raise Interrupted(str(checkpoint_path)) from None
    stop_request.restore()

    save_population()
    progress.report(members, force=True)
    progress.close()
    envs.close()
    if evaluator is not None:
        evaluator.close()
    return [_result(m) for m in members]


class _EpisodesInProgress:
    """Every agent's episode reward, length and Q0 as [K, N] arrays, stepped in one operation;
    member k's `episode_reward` etc. are views of row k (so its own bookkeeping writes here)."""

    def __init__(self, members: list[Member]):
        self.reward = np.stack([m.episode_reward for m in members]).astype(np.float64)
        self.length = np.stack([m.episode_length for m in members]).astype(np.int64)
        self.q0 = np.stack([m.episode_q0 for m in members]).astype(np.float64)
        for k, m in enumerate(members):
            m.episode_reward, m.episode_length, m.episode_q0 = self.reward[k], self.length[k], self.q0[k]

    def step(self, rewards: np.ndarray, stepped: np.ndarray | None = None) -> None:
        self.reward += rewards
        self.length += 1 if stepped is None else stepped


def _result(m: Member) -> Result:
    """What the agent was at its finish (its counters went on in the dark since)."""
    state = m.final or {}
    counters = Counters(**state["counters"]) if "counters" in state else m.counters
    average = float(np.mean(state["reward_window"])) if state.get("reward_window") else m.reward_average.mean
    return Result(counters, m.reason, average, m.run_dir / checkpoint.FILENAME, m.records)


def _buffer_state(buffer: BatchedReplayBuffer, k: int, member: Member) -> dict | None:
    """The replay buffer goes into checkpoints unless the config says not (then resume is not exact)."""
    return buffer.state_dict(k) if member.config.save_buffer else None


def _final_of(resume: dict | None, name: str) -> dict:
    for data in (resume or {}).get("members", []):
        if data["name"] == name:
            return {k: v for k, v in data.items() if k not in ("name", "dark_steps")} | {
                "dark_steps": data.get("dark_steps", 0)
            }
    raise KeyError(name)


def _agent_info(info: dict, k: int, n: int, agents: int) -> dict:
    """The vector env's infos restricted to agent k's robots (arrays [K * N] -> [N])."""
    part = {}
    for key, value in info.items():
        if isinstance(value, np.ndarray) and value.shape[:1] == (agents * n,):
            part[key] = value[k * n : (k + 1) * n]
    return part
