"""`fuzzynav probe`: what a reward teaches, measured in seconds with scripted reference drivers.

Every driver (and every trained agent named) drives the same seeded starts (episode k starts from
`reset(seed=episode_seed(seed, k))`, as `fuzzynav evaluate` does) through the gymnasium vector
env with the rulebook's reward; all of them share one env, a block of robots each, so a map
costs one batched rollout. Path length and time are per episode, over all episodes (a crash
counts with the distance it drove), so for Avoid the time is how long a driver survives.
"""

from __future__ import annotations

import io
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from agents.drivers import DEFAULT_LIDAR, Lidar, driver_names, kind_on, make_driver, resolve
from agents.envs import TASK_ENV_IDS, EnvError, drive_episodes, env_setting, episode_seed, make_envs

Policy = Callable[[np.ndarray], np.ndarray]
"""observations [N, obs] float32 -> actions [N, 2] in [-1, 1]."""

MAX_ROBOTS = 2048
"""Robots stepped together; more episodes run in chunks of this many (memory stays flat)."""
DEFAULT_SEED = 12345
"""The starts' seed: `fuzzynav evaluate`'s default, so probe and evaluation see the same tasks."""


@dataclass(frozen=True)
class Contender:
    """A policy to roll out, under a name, with its kind (degenerate, traveling, random, agent)."""

    name: str
    kind: str
    policy: Policy
    env_kwargs: dict = field(default_factory=dict)
    """what the policy needs of the env besides map and rulebook: a trained agent's training env
    (its lidar scaling, say), so it is probed on the observations it learned from."""


@dataclass(frozen=True)
class Standing:
    """One contender's results over the episodes."""

    name: str
    kind: str
    episodes: int
    mean_return: float
    return_stderr: float
    return_per_step: float
    success_rate: float
    """Avoid: survived the whole episode; Goal: reached the goal."""
    collision_rate: float
    path_length_m: float
    time_s: float


@dataclass(frozen=True)
class ProbeResult:
    rulebook: str
    map: str
    task: str
    episodes: int
    seed: int
    standings: list[Standing]
    """ranked by mean return, best first."""
    warnings: list[str]
    wall_time_s: float
    cpu_time_s: float
    """this process's CPU time for the rollout (on a shared machine, the wall time is not it)."""
    env: dict = field(default_factory=dict)
    """the env's arguments besides map and rulebook (given, or the agents' training env)."""

    def to_dict(self) -> dict:
        out = asdict(self)
        out["success_name"] = success_name(self.task)
        return out


def success_name(task: str) -> str:
    return "survival" if task == "avoid" else "success"


def scripted(task: str, lidar: Lidar = DEFAULT_LIDAR, seed: int = 0, names: list[str] | None = None) -> list[Contender]:
    """The scripted drivers for a task (all that fit it, or `names`), as contenders."""
    out = []
    for name in [resolve(n, task) for n in names] if names else driver_names(task):
        out.append(Contender(name, kind_on(name, task), make_driver(name, lidar, seed)))
    return out


def trained_agent(run_dir: Path, name: str | None = None) -> Contender:
    """The deterministic actor of a training run, loaded as `fuzzynav evaluate` loads it."""
    import torch

    from agents import checkpoint
    from agents.config import Config
    from agents.networks import Actor

    data = checkpoint.load(Path(run_dir))
    config = Config.from_dict(data["config"])
    actor = Actor(int(data["obs_dim"]), int(data["act_dim"]), list(config.actor_hidden))
    actor.load_state_dict(data["agent"]["actor"])
    actor.eval()
    obs_dim = int(data["obs_dim"])

    def policy(obs: np.ndarray) -> np.ndarray:
        if obs.shape[1] != obs_dim:
            raise EnvError(f"agent {run_dir} takes {obs_dim} observations, the probe's env gives {obs.shape[1]}")
        with torch.no_grad():
            return actor(torch.from_numpy(np.ascontiguousarray(obs, dtype=np.float32))).numpy()

    run = Path(run_dir)
    name = name or f"agent {(run if run.is_dir() else run.parent).name}"
    return Contender(name, "agent", policy, env_setting(config.env_kwargs))


def agents_env(agents: list[Contender], env_kwargs: dict) -> dict:
    """The env every agent was trained on (their env kwargs, which must agree with each other
    and with `env_kwargs`); ValueError naming the first disagreement."""
    out, source = dict(env_kwargs), dict.fromkeys(env_kwargs, "the probe's env")
    for agent in agents:
        for key, value in agent.env_kwargs.items():
            if key in out and out[key] != value:
                raise ValueError(
                    f"{agent.name} was trained with {key}={value!r}, {source[key]} has {key}={out[key]!r}: "
                    "probe agents trained on different envs separately"
                )
            out[key], source[key] = value, agent.name
    return out


def rollout(contenders: list[Contender], env_id: str, env_kwargs: dict, episodes: int, seed: int) -> dict:
    """Per contender name, arrays [episodes] of return, steps, success, collision, path length
    and time: every contender drives episodes 0..episodes-1 from the same starts."""
    per_chunk = max(1, MAX_ROBOTS // len(contenders))
    columns = ("return", "steps", "success", "collision", "path_length", "time")
    out = {c.name: {k: np.zeros(episodes) for k in columns} for c in contenders}
    envs = None
    for first in range(0, episodes, per_chunk):
        tasks = np.arange(first, min(first + per_chunk, episodes))
        n = len(tasks) * len(contenders)
        if envs is None or envs.num_envs != n:
            if envs is not None:
                envs.close()
            envs = make_envs(env_id, n, env_kwargs)
        chunk = _drive(envs, contenders, [episode_seed(seed, int(k)) for k in tasks])
        for j, c in enumerate(contenders):
            rows = slice(j * len(tasks), (j + 1) * len(tasks))
            for key in columns:
                out[c.name][key][tasks] = chunk[key][rows]
    envs.close()
    return out


def _drive(envs, contenders: list[Contender], seeds: list[int]) -> dict:
    """One batched rollout: contender j drives rows [j m, (j + 1) m) from `seeds`."""
    m = len(seeds)
    rows = [slice(j * m, (j + 1) * m) for j in range(len(contenders))]

    def policy(obs: np.ndarray) -> np.ndarray:
        actions = np.empty((len(obs), 2), dtype=np.float32)
        for c, r in zip(contenders, rows):
            actions[r] = np.clip(np.asarray(c.policy(obs[r]), dtype=np.float32).reshape(m, 2), -1.0, 1.0)
        return actions

    return drive_episodes(envs, policy, seeds * len(contenders))


def standings(outcomes: dict, kinds: dict[str, str]) -> list[Standing]:
    """The table's rows, ranked by mean return (best first)."""
    rows = []
    for name, o in outcomes.items():
        k = len(o["return"])
        stderr = float(np.std(o["return"], ddof=1) / math.sqrt(k)) if k > 1 else float("nan")
        rows.append(
            Standing(
                name=name,
                kind=kinds[name],
                episodes=k,
                mean_return=float(np.mean(o["return"])),
                return_stderr=stderr,
                return_per_step=float(o["return"].sum() / max(o["steps"].sum(), 1)),
                success_rate=float(np.mean(o["success"])),
                collision_rate=float(np.mean(o["collision"])),
                path_length_m=float(np.mean(o["path_length"])),
                time_s=float(np.mean(o["time"])),
            )
        )
    return sorted(rows, key=lambda s: -s.mean_return)


def warnings_for(rows: list[Standing]) -> list[str]:
    """What a reward designer must hear: a degenerate driver out-earning a traveling one, and a
    trained agent earning less than the best scripted driver."""
    out = []
    traveling = [s for s in rows if s.kind == "traveling"]
    for d in (s for s in rows if s.kind == "degenerate"):
        beaten = [t for t in traveling if d.mean_return > t.mean_return]
        # a traveler paid more per step that still earns less has lost by crashing, not by the reward
        paid_less = [t for t in beaten if t.return_per_step <= d.return_per_step]
        crashed = [t for t in beaten if t.return_per_step > d.return_per_step]
        if paid_less:
            names = ", ".join(f"{t.name} ({t.mean_return:.1f})" for t in paid_less)
            out.append(
                f"degenerate driver '{d.name}' ({_what(d)}) earns more than traveling {names}: "
                f"{d.mean_return:.1f}; this reward pays for not going anywhere"
            )
        if crashed:
            names = ", ".join(
                f"{t.name} ({t.mean_return:.1f}, {t.return_per_step:.3f} a step, {t.time_s:.0f} s)" for t in crashed
            )
            out.append(
                f"degenerate driver '{d.name}' ({_what(d)}) earns more than traveling {names}: "
                f"{d.mean_return:.1f} ({d.return_per_step:.3f} a step, {d.time_s:.0f} s) only by lasting longer; "
                "the reward pays them more a step, but on this map they crash first"
            )
    scripted = [s for s in rows if s.kind != "agent"]
    if scripted:
        best = max(scripted, key=lambda s: s.mean_return)
        for a in (s for s in rows if s.kind == "agent"):
            if a.mean_return < best.mean_return:
                out.append(
                    f"trained {a.name} earns less than the scripted driver '{best.name}': "
                    f"{a.mean_return:.1f} vs {best.mean_return:.1f}; training has not found this reward's best"
                )
    return out


def _what(s: Standing) -> str:
    return "standing still" if s.name == "stop" else "circling in place" if "circle" in s.name else s.kind


def probe(
    rulebook: str | Path,
    map_name: str = "simple",
    task: str = "avoid",
    episodes: int = 100,
    seed: int = DEFAULT_SEED,
    agents: list[Path] = (),
    drivers: list[str] | None = None,
    env_kwargs: dict | None = None,
) -> ProbeResult:
    """Roll out the scripted drivers (all that fit the task, or `drivers`) and the trained agents
    in `agents` (run directories) with the rulebook's reward on a map, and rank them."""
    if episodes < 1:
        raise ValueError("episodes must be >= 1")
    if task not in TASK_ENV_IDS:
        raise ValueError(f"task must be one of {', '.join(TASK_ENV_IDS)}, got {task!r}")
    # a run by its directory's name, a checkpoint file as run/file; runs/x/seed0 and runs/y/seed0 by their paths
    leaves = [Path(a).name if Path(a).is_dir() else f"{Path(a).parent.name}/{Path(a).name}" for a in agents]
    labels = [f"agent {a}" if leaves.count(leaf) > 1 else f"agent {leaf}" for a, leaf in zip(agents, leaves)]
    trained = [trained_agent(Path(a), label) for a, label in zip(agents, labels)]
    kwargs = {**agents_env(trained, env_kwargs or {}), "map": map_name, "rulebook": str(rulebook)}
    contenders = scripted(task, Lidar.of_env(kwargs), seed, drivers) + trained
    names = [c.name for c in contenders]
    if len(set(names)) != len(names):
        raise ValueError(f"a driver or agent is named twice: {', '.join(n for n in names if names.count(n) > 1)}")
    start, cpu = time.perf_counter(), time.process_time()
    outcomes = rollout(contenders, TASK_ENV_IDS[task], kwargs, episodes, seed)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    rows = standings(outcomes, {c.name: c.kind for c in contenders})
    return ProbeResult(
        str(rulebook), map_name, task, episodes, seed, rows, warnings_for(rows), wall, cpu, env_setting(kwargs)
    )


# --- output -------------------------------------------------------------------------------------
def text_table(result: ProbeResult) -> str:
    rate = success_name(result.task)
    env = "".join(f", {key}={value}" for key, value in result.env.items())
    lines = [
        f"{result.rulebook} on {result.map} ({result.task}{env}): {result.episodes} episodes per driver from the "
        f"same starts (seed {result.seed}), {result.wall_time_s:.1f} s ({result.cpu_time_s:.1f} s CPU)",
        "",
        f"{'rank':>4}  {'driver':<22} {'kind':<10} {'return':>16} {'per step':>9} {rate:>9} "
        f"{'collision':>9} {'path (m)':>9} {'time (s)':>9}",
    ]
    for i, s in enumerate(result.standings, 1):
        ret = f"{s.mean_return:.1f} +- {s.return_stderr:.1f}"
        lines.append(
            f"{i:>4}  {s.name:<22} {s.kind:<10} {ret:>16} {s.return_per_step:>9.4f} {100 * s.success_rate:>8.1f}% "
            f"{100 * s.collision_rate:>8.1f}% {s.path_length_m:>9.1f} {s.time_s:>9.1f}"
        )
    lines.append("")
    lines.append("return: mean over episodes +- its standard error; path and time: per episode, over all episodes")
    return "\n".join(lines) + "\n"


COLOURS = {
    "traveling": "#1a9641",
    "wandering": "#a6d96a",
    "degenerate": "#d7191c",
    "random": "#969696",
    "agent": "#2b83ba",
}


def chart_png(result: ProbeResult) -> bytes:
    """A bar chart of the mean returns (with standard errors), ranked, coloured by kind, each bar
    labelled with its survival or success rate."""
    from agents import plots

    plt = plots._pyplot()
    rows = result.standings[::-1]  # best on top
    fig, ax = plt.subplots(figsize=(7.5, 0.45 * len(rows) + 1.6))
    y = np.arange(len(rows))
    ax.barh(
        y,
        [s.mean_return for s in rows],
        xerr=[0 if math.isnan(s.return_stderr) else s.return_stderr for s in rows],
        color=[COLOURS.get(s.kind, "#969696") for s in rows],
        capsize=3,
    )
    rate = success_name(result.task)
    for i, s in enumerate(rows):
        end = max(s.mean_return, 0) + (0 if math.isnan(s.return_stderr) else s.return_stderr)
        ax.text(end, i, f"  {100 * s.success_rate:.0f}% {rate}", va="center", fontsize=8)
    ax.set_yticks(y, [s.name for s in rows])
    ax.set_xlabel("mean return per episode (+- standard error)")
    ax.set_title(f"{Path(result.rulebook).name} on {result.map} ({result.task}), {result.episodes} episodes each")
    ax.margins(x=0.2)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for k, c in COLOURS.items() if any(s.kind == k for s in rows)]
    ax.legend(handles, [k for k in COLOURS if any(s.kind == k for s in rows)], loc="lower right", fontsize=8)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=120)
    plt.close(fig)
    return buffer.getvalue()
