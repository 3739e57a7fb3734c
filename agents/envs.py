"""The agent's only door to a simulator: gymnasium ids, Box spaces, vector envs, seeded resets.

Every episode is started by us with `reset(seed=episode_seed(...))` (the `reset_mask` option of
gymnasium 1.x vector envs), so an episode's start depends only on the run seed and the episode's
index. That is what makes resume exact and evaluation independent of `num_envs`.
"""

from __future__ import annotations

import difflib
import importlib
import inspect
import re
from typing import Any

import gymnasium
import numpy as np
from gymnasium.envs.registration import load_env_creator

from agents.config import ConfigError, split_setting, yaml_value

# gymnasium 1.x reads no plugin entry points: the `module:` prefix makes gymnasium import the
# simulator package that registers these ids (agents itself never imports it).
TASK_ENV_IDS = {"avoid": "sim:fuzzynav/Avoid-v0", "goal": "sim:fuzzynav/Goal-v0"}


class EnvError(RuntimeError):
    """The environment cannot be built or does not fit the agent; printed as one line."""


def episode_seed(run_seed: int, index: int) -> int:
    """A well-mixed 32-bit seed for episode (or evaluation task) number `index`."""
    return int(np.random.SeedSequence([int(run_seed), int(index)]).generate_state(1)[0])


def env_setting(env_kwargs: dict) -> dict:
    """An env's keyword arguments besides its map and its reward (`map`, `rulebook`): how it senses
    and runs (a lidar scaling, say), which a policy must see again wherever it drives."""
    return {k: v for k, v in env_kwargs.items() if k not in ("map", "rulebook")}


ENV_ARG_HELP = "an env argument to set or override (repeatable; YAML values): lidar_noise=0, lidar_scaling=log, ..."


def env_arguments(items: list[str], own: dict[str, str]) -> dict:
    """`--env-arg KEY=VALUE` items as env keyword arguments, each value read as YAML (0.05, log,
    true), as `--set` reads them; ValueError (a ConfigError) for an item without `=`, or for a key
    in `own` (an argument that has its own option: `own[key]` names it, e.g. {"map": "--maps"})."""
    out = {}
    for item in items:
        key, text = split_setting(item, "--env-arg")
        if key in own:
            raise ConfigError(f"--env-arg {key}=...: give the {key} as {own[key]}")
        out[key] = yaml_value(text)
    return out


def make_envs(env_id: str, num_envs: int, env_kwargs: dict[str, Any]) -> gymnasium.vector.VectorEnv:
    """A vector env: the env's native one when it registers a vector entry point, else sync.

    `module:Env-v0` imports `module` first (gymnasium's convention), so any registered env works."""
    if ":" in env_id:
        module, _, env_id = env_id.rpartition(":")
        try:
            importlib.import_module(module)
        except ImportError as error:
            raise EnvError(f"cannot import {module!r} for the environment: {error}") from None
    try:
        spec = gymnasium.spec(env_id)
    except gymnasium.error.Error as error:
        raise EnvError(f"unknown environment {env_id!r}: {error}") from None
    mode = "vector_entry_point" if spec.vector_entry_point is not None else "sync"
    try:
        envs = gymnasium.make_vec(env_id, num_envs=num_envs, vectorization_mode=mode, **env_kwargs)
    except Exception as error:  # foreign code (simulator, rulebook compiler): report, don't crash
        reason = (str(error).strip().splitlines() or [""])[0]
        unknown = re.search(r"unexpected keyword argument '(\w+)'", reason) if isinstance(error, TypeError) else None
        if unknown is not None and unknown.group(1) in env_kwargs:  # ours, not a call inside the env
            raise EnvError(unknown_argument(spec, mode, unknown.group(1))) from None
        raise EnvError(f"cannot make {env_id} with {env_kwargs}: {type(error).__name__}: {reason}") from None
    check_spaces(envs, env_id)
    mode = envs.metadata.get("autoreset_mode")
    if mode is not None and getattr(mode, "name", str(mode)) == "SAME_STEP":
        raise EnvError(f"{env_id}: autoreset mode SAME_STEP is not supported (NEXT_STEP or DISABLED)")
    return envs


def unknown_argument(spec, mode: str, name: str) -> str:
    """An env argument its constructor does not take, with the closest it does and all of them."""
    entry = spec.vector_entry_point if mode == "vector_entry_point" else spec.entry_point
    try:
        creator = load_env_creator(entry) if isinstance(entry, str) else entry
        parameters = inspect.signature(creator).parameters.values()
    except (ImportError, AttributeError, TypeError, ValueError):
        return f"{spec.id} takes no argument {name!r}"
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    known = [p.name for p in parameters if p.kind in kinds and p.name not in ("self", "num_envs")]
    close = difflib.get_close_matches(name, known, n=1)
    return (
        f"{spec.id} takes no argument {name!r}"
        + (f"; did you mean {close[0]!r}?" if close else "")
        + f" (its arguments: {', '.join(known)})"
    )


def check_spaces(envs: gymnasium.vector.VectorEnv, env_id: str) -> None:
    obs_space, act_space = envs.single_observation_space, envs.single_action_space
    if not isinstance(obs_space, gymnasium.spaces.Box) or len(obs_space.shape) != 1:
        raise EnvError(f"{env_id}: DDPG needs a flat Box observation space, got {obs_space}")
    if not isinstance(act_space, gymnasium.spaces.Box) or len(act_space.shape) != 1:
        raise EnvError(f"{env_id}: DDPG needs a flat Box action space, got {act_space}")
    if not (np.all(np.isfinite(act_space.low)) and np.all(np.isfinite(act_space.high))):
        raise EnvError(f"{env_id}: the action space must be bounded, got {act_space}")


def supports_reset_mask(envs) -> bool:
    """Can single sub-envs be reset with our seeds (`options['reset_mask']`, gymnasium 1.x)?

    gymnasium's own vector envs can. For any other vector env we probe once, at construction: a
    masked reset of sub-env 0 must leave the other sub-envs' observations alone. Without it the
    loop falls back to the env's own NEXT_STEP autoreset."""
    n = envs.num_envs
    if n == 1:
        return True
    if isinstance(envs.unwrapped, (gymnasium.vector.SyncVectorEnv, gymnasium.vector.AsyncVectorEnv)):
        return True
    seeds = [episode_seed(987_654, i) for i in range(n)]
    before, _ = envs.reset(seed=seeds)
    mask = np.zeros(n, dtype=bool)
    mask[0] = True
    try:
        after, _ = envs.reset(seed=[seeds[0] + 1] + [None] * (n - 1), options={"reset_mask": mask})
    except (TypeError, KeyError, ValueError):
        return False
    return bool(np.array_equal(np.asarray(before)[1:], np.asarray(after)[1:]))


def dims(envs: gymnasium.vector.VectorEnv) -> tuple[int, int]:
    return int(envs.single_observation_space.shape[0]), int(envs.single_action_space.shape[0])


class ActionScale:
    """The actor works in [-1, 1]; the env gets its own Box bounds (identity for fuzzynav)."""

    def __init__(self, space: gymnasium.spaces.Box):
        self.low = space.low.astype(np.float32)
        self.high = space.high.astype(np.float32)
        self.identity = bool(np.all(self.low == -1.0) and np.all(self.high == 1.0))

    def __call__(self, action: np.ndarray) -> np.ndarray:
        if self.identity:
            return action
        return self.low + (action + 1.0) * 0.5 * (self.high - self.low)


def reset_some(envs, mask: np.ndarray, seeds, obs: np.ndarray) -> dict:
    """Reset the sub-envs in `mask` with their seeds, writing their first observations into obs.

    Returns the reset infos (arrays over all sub-envs, meaningful where `mask`)."""
    if mask.all():
        new_obs, infos = envs.reset(seed=[int(s) for s in seeds])
        obs[:] = new_obs
        return infos
    full_seeds = [int(s) if m else None for s, m in zip(seeds, mask)]
    try:
        new_obs, infos = envs.reset(seed=full_seeds, options={"reset_mask": mask.copy()})
    except (TypeError, KeyError, ValueError) as error:
        raise EnvError(
            f"this vector env cannot reset single sub-envs (options['reset_mask']): {error}; "
            "use one sub-env (num_envs=1)"
        ) from None
    obs[mask] = np.asarray(new_obs)[mask]
    return infos


def info_array(info: dict, key: str, num_envs: int, dtype=np.float64, default=np.nan) -> np.ndarray:
    """info[key] of a vector step as an array [N] (default where a sub-env did not report it)."""
    out = np.full(num_envs, default, dtype=dtype)
    if key in info:
        values = np.asarray(info[key])
        present = np.asarray(info.get("_" + key, np.ones(num_envs, dtype=bool)), dtype=bool)
        out[present] = values.reshape(num_envs, *values.shape[1:])[present] if values.ndim else values
    return out


def info_rows(info: dict, key: str, num_envs: int, width: int) -> np.ndarray | None:
    """info[key] with a trailing dimension (e.g. pose [N, 3]); None when absent."""
    if key not in info:
        return None
    values = np.asarray(info[key], dtype=np.float64)
    if values.ndim == 1 and values.shape[0] == width and num_envs != width:
        values = values[None, :]
    return values.reshape(num_envs, -1)[:, :width]


def drive_episodes(envs, policy, seeds: list[int]) -> dict:
    """Every sub-env drives one episode from its seed under `policy` (observations [N, obs] ->
    actions [N, act]), and the arrays [N] of return, steps, success, collision, path length and
    time come back. A finished row is reset to its own seed and replays its episode, ignored: an
    autoreset would draw a start nobody asked for (and could fail on it)."""
    n = envs.num_envs
    obs, _ = envs.reset(seed=[int(s) for s in seeds])
    obs = np.asarray(obs, dtype=np.float32)
    live = np.ones(n, dtype=bool)
    result = {k: np.zeros(n) for k in ("return", "steps", "success", "collision", "path_length", "time")}
    while live.any():
        obs, reward, terminated, truncated, info = envs.step(policy(obs))
        obs = np.asarray(obs, dtype=np.float32)
        result["return"][live] += np.asarray(reward)[live]
        result["steps"][live] += 1
        ended = np.asarray(terminated) | np.asarray(truncated)
        done = live & ended
        if done.any():
            for key in ("success", "collision", "path_length"):
                result[key][done] = info_array(info, key, n)[done]
            result["time"][done] = info_array(info, "elapsed_time", n)[done]
            live &= ~done
        if ended.any() and live.any():
            reset_some(envs, ended, seeds, obs)
    return result
