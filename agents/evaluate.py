"""`fuzzynav evaluate`: the deterministic policy on N navigation tasks per map (SPEC section 4).

Task k starts from `reset(seed=episode_seed(seed, k))`, so the task set depends only on the seed,
not on how many sub-envs run it. A task succeeds when the env reports `success` (fallback: it
reached the time limit without terminating); path length and execution time are averaged over
the successful tasks, as the paper does.
"""

from __future__ import annotations

import math
import re
import sys
import time
from pathlib import Path

import numpy as np
import torch

from agents import checkpoint, rundir
from agents.config import Config, ConfigError
from agents.envs import (
    TASK_ENV_IDS,
    ActionScale,
    dims,
    episode_seed,
    info_array,
    info_rows,
    make_envs,
    reset_some,
    supports_reset_mask,
)
from agents.metrics import summarise_tasks
from agents.networks import Actor
from agents.progress import Progress
from fuzzyc.atomic import OutputError, make_folder, refuse_existing, write_text_atomic


def output_files(out: Path, labels: list[str]) -> list[Path]:
    """What an evaluation writes into ``out`` for maps labelled ``labels``."""
    return [out / "evaluation.json", out / "evaluation.md"] + [out / trajectory_file(label) for label in labels]


def trajectory_file(label: str) -> str:
    return f"trajectories-{_file_label(label)}.png"


def evaluate_run(
    run: Path,
    *,
    maps: list[str] | None = None,
    tasks: int = 6000,
    seed: int = 12345,
    num_envs: int = 64,
    rulebook: str | None = None,
    task: str | None = None,
    env: str | None = None,
    env_args: dict | None = None,
    trajectories: int = 20,
    out: Path | None = None,
    force: bool = False,
    progress: bool = True,
) -> dict:
    """Evaluate the deterministic policy of the run (a run directory or a checkpoint file) on
    ``tasks`` tasks per map (None or empty ``maps``: the map it was trained on) and write
    ``evaluation.json``, ``evaluation.md`` and one trajectory picture per map into ``out`` (the
    run directory by default), refusing to replace earlier results unless ``force``.
    ``rulebook``, ``task``, ``env`` override the run's own, and ``env_args`` its env's other
    arguments (a quieter lidar, say). Returns the report (evaluation.json)."""
    if tasks < 1:
        raise ConfigError("--tasks must be >= 1")
    if num_envs < 1:
        raise ConfigError("--num-envs must be >= 1")
    run = Path(run)
    data = checkpoint.load(run)
    run_dir = run if run.is_dir() else run.parent
    out = Path(out) if out is not None else run_dir
    config = Config.from_dict(data["config"])
    path, _, note = rundir.rulebook_for(run_dir, data.get("rulebook_sha256"), rulebook)
    if note:
        print(f"fuzzynav: {note}", file=sys.stderr)
    env_id = env or (TASK_ENV_IDS[task] if task else config.env_id)
    env_kwargs = {**config.env_kwargs, **(env_args or {})}
    if path is not None:
        env_kwargs["rulebook"] = path
    map_names = list(maps) if maps else [env_kwargs.get("map")]
    labels = [m or env_id for m in map_names]
    # before the work, not after it: an evaluation of 6000 tasks per map takes minutes
    make_folder(out, option="--out")
    refuse_existing(output_files(out, labels), force=force, what=f"evaluating into {out}")

    actor = Actor(int(data["obs_dim"]), int(data["act_dim"]), list(config.actor_hidden))
    actor.load_state_dict(data["agent"]["actor"])
    actor.eval()

    results = {}
    for map_name, label in zip(map_names, labels):
        kwargs = dict(env_kwargs)
        if map_name is not None:
            kwargs["map"] = map_name
        bar = Progress(tasks, None, enabled=progress, unit="task")
        map_view: dict = {}
        summary, samples = evaluate_map(actor, data, env_id, kwargs, tasks, seed, num_envs, trajectories, bar, map_view)
        bar.close()
        summary.update({"map": label, "env_id": env_id, "seed": seed})
        summary["trajectories_png"] = _draw(samples, out / trajectory_file(label), label, summary, map_view)
        results[label] = summary

    report = {"run": str(run_dir), "checkpoint_episodes": data["counters"]["episodes"], "maps": results}
    if env_args:
        report["env_args"] = dict(env_args)
    rundir.write_json(out / "evaluation.json", report)
    write_text_atomic(out / "evaluation.md", markdown_table(results))
    return report


def evaluate_map(actor, data, env_id, kwargs, tasks, seed, num_envs, keep_paths, progress, map_view=None):
    """Run the tasks; `map_view` (a dict), if given, receives the env's map for the picture."""
    envs = make_envs(env_id, min(num_envs, tasks), kwargs)
    if map_view is not None:
        map_view.update(env_map(envs))
    n = envs.num_envs
    obs_dim, act_dim = dims(envs)
    checkpoint.check_compatible(data, obs_dim, act_dim, f"{env_id} {kwargs}")
    scale = ActionScale(envs.single_action_space)
    # without masked resets the env's own autoreset starts the next task (seeded by the env's
    # generator, so then the task set also depends on num_envs)
    seeded = supports_reset_mask(envs)
    pending = np.zeros(n, dtype=bool)

    start = time.perf_counter()
    slot_task = np.arange(n)
    active = np.ones(n, dtype=bool)
    next_task = n
    obs = np.zeros((n, obs_dim), dtype=np.float32)
    first_infos = reset_some(envs, active, [episode_seed(seed, k) for k in slot_task], obs)
    reward = np.zeros(n)
    length = np.zeros(n, dtype=np.int64)
    paths: dict[int, list] = {}
    _start_paths(paths, first_infos, np.ones(n, dtype=bool), slot_task, keep_paths, n)
    results: list[dict] = []
    successes = 0
    steps = 0

    with torch.no_grad():
        while active.any():
            actions = actor(torch.from_numpy(obs)).numpy()
            next_obs, rewards, terminated, truncated, info = envs.step(scale(actions))
            obs = np.asarray(next_obs, dtype=np.float32).copy()
            stepped = ~pending
            reward[stepped] += np.asarray(rewards)[stepped]
            length[stepped] += 1
            steps += int(stepped.sum())
            if pending.any():  # these rows are the first observations of their new tasks
                _start_paths(paths, info, pending & active, slot_task, keep_paths, n)
                pending[:] = False
            poses = info_rows(info, "pose", n, 3)
            if poses is not None:
                for i, k in enumerate(slot_task):
                    if active[i] and stepped[i] and isinstance(paths.get(k), list):
                        paths[k].append((float(poses[i, 0]), float(poses[i, 1])))
            done = np.logical_or(terminated, truncated) & active & stepped
            if not done.any():
                continue
            success = info_array(info, "success", n) if "success" in info else None
            collision = info_array(info, "collision", n) if "collision" in info else None
            path_length = info_array(info, "path_length", n)
            elapsed = info_array(info, "elapsed_time", n)
            for i in np.flatnonzero(done):
                ok = (
                    bool(success[i])
                    if success is not None and not np.isnan(success[i])
                    else bool(truncated[i] and not terminated[i])
                )
                hit = (
                    bool(collision[i])
                    if collision is not None and not np.isnan(collision[i])
                    else bool(terminated[i] and not ok)
                )
                results.append(
                    {
                        "task": int(slot_task[i]),
                        "success": ok,
                        "collision": hit,
                        "path_length": _finite(path_length[i]),
                        "elapsed_time": _finite(elapsed[i]),
                        "length": int(length[i]),
                        "reward": float(reward[i]),
                    }
                )
                successes += ok
                if slot_task[i] in paths:
                    paths[slot_task[i]] = {"xy": paths[slot_task[i]], "success": ok, "collision": hit}
                if next_task < tasks:
                    slot_task[i] = next_task
                    next_task += 1
                else:
                    active[i] = False
            restart = done & active
            if restart.any():
                reward[restart] = 0.0
                length[restart] = 0
                if seeded:
                    infos = reset_some(envs, restart, [episode_seed(seed, k) for k in slot_task], obs)
                    _start_paths(paths, infos, restart, slot_task, keep_paths, n)
                else:
                    pending = restart.copy()
            progress.update(
                len(results), steps, float(np.mean([r["reward"] for r in results])), successes / len(results)
            )
    wall = time.perf_counter() - start
    envs.close()
    results.sort(key=lambda r: r["task"])
    summary = summarise_tasks(results, wall)
    summary["env_steps"] = int(sum(r["length"] for r in results))
    summary["env_steps_per_s"] = summary["env_steps"] / wall if wall > 0 else None
    samples = [p for k, p in sorted(paths.items()) if isinstance(p, dict)]
    return summary, samples


def _start_paths(paths, infos, mask, slot_task, keep, n) -> None:
    poses = info_rows(infos or {}, "pose", n, 3)
    for i in np.flatnonzero(mask):
        k = int(slot_task[i])
        if k < keep:
            paths[k] = [] if poses is None else [(float(poses[i, 0]), float(poses[i, 1]))]


def _finite(value) -> float | None:
    return float(value) if value is not None and math.isfinite(value) else None


def _file_label(label: str) -> str:
    stem = Path(label).stem if label.endswith((".yaml", ".yml")) else label
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", stem).strip("-") or "map"


def env_map(envs) -> dict:
    """The map as the env documents it (`occupancy`: bool [rows, cols], row 0 on top; `extent`:
    (x_min, x_max, y_min, y_max) m, the frame of info["pose"]), or, for an env without one,
    `missing`: why (the picture then draws the trajectories alone and says so)."""
    base = envs.unwrapped
    try:
        if hasattr(base, "get_attr"):  # gymnasium's Sync/AsyncVectorEnv: sub-env 0's attributes
            occupancy, extent = base.get_attr("occupancy")[0], base.get_attr("extent")[0]
        else:  # a native vector env carries them itself
            occupancy, extent = base.occupancy, base.extent
        occupancy = np.asarray(occupancy, dtype=bool)
        extent = tuple(float(v) for v in extent)
    except AttributeError:
        return {"missing": f"{_env_name(envs)} has no occupancy/extent attributes"}
    except Exception as error:  # a picture is a nicety: never fail an evaluation over it
        return {
            "missing": f"reading the map of {_env_name(envs)} failed ({type(error).__name__}: {_first_line(error)})"
        }
    if occupancy.ndim != 2 or len(extent) != 4:
        return {"missing": f"{_env_name(envs)} has an occupancy of shape {occupancy.shape}, extent {extent}"}
    return {"occupancy": occupancy, "extent": extent}


def _env_name(envs) -> str:
    return getattr(getattr(envs, "spec", None), "id", None) or type(envs.unwrapped).__name__


def _first_line(error: BaseException) -> str:
    return (str(error).strip().splitlines() or [""])[0][:160]


FREE_GREY, BLOCKED_GREY = 0.96, 0.45
OUTCOME_COLOURS = {"success": "#1a9641", "collision": "#d7191c", "other": "#fdae61"}  # other: time-out (Goal)


def _outcome(sample: dict) -> str:
    return "success" if sample["success"] else "collision" if sample["collision"] else "other"


def trajectory_figure(samples: list[dict], title: str, map_view: dict):
    """The figure: the map in grey (free light, blocked dark) under the paths, each coloured by
    its outcome, with start (circle) and end (square: success, cross: collision) markers."""
    from agents import plots

    plt = plots._pyplot()
    occupancy, extent = map_view.get("occupancy"), map_view.get("extent")
    aspect = (extent[1] - extent[0]) / (extent[3] - extent[2]) if extent else 1.0
    width = 7.0 if aspect <= 1.2 else 8.5
    fig, ax = plt.subplots(figsize=(width, min(8.5, max(3.5, width / aspect + 1.2))))
    if occupancy is not None:
        grey = np.where(occupancy, BLOCKED_GREY, FREE_GREY)
        ax.imshow(
            grey, cmap="gray", vmin=0.0, vmax=1.0, extent=extent, origin="upper", interpolation="nearest", zorder=0
        )
        ax.set_xlim(extent[0], extent[1])
        ax.set_ylim(extent[2], extent[3])
    counts = {"success": 0, "collision": 0, "other": 0}
    for sample in samples:
        xy = np.asarray(sample["xy"], dtype=float).reshape(-1, 2)
        if len(xy) == 0:
            continue
        outcome = _outcome(sample)
        counts[outcome] += 1
        colour = OUTCOME_COLOURS[outcome]
        ax.plot(xy[:, 0], xy[:, 1], color=colour, lw=1.3, alpha=0.9, zorder=2, solid_capstyle="round")
        ax.plot(*xy[0], "o", ms=5, mfc="white", mec="#08306b", mew=1.3, zorder=3)
        if outcome == "collision":
            ax.plot(*xy[-1], "X", ms=8, color=colour, mec="black", mew=0.6, zorder=4)
        else:
            ax.plot(*xy[-1], "s", ms=5.5, color=colour, mec="black", mew=0.6, zorder=4)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    handles = [
        plt.Line2D(
            [],
            [],
            color=OUTCOME_COLOURS["success"],
            lw=2,
            marker="s",
            mec="black",
            mew=0.6,
            label=f"success ({counts['success']})",
        ),
        plt.Line2D(
            [],
            [],
            color=OUTCOME_COLOURS["collision"],
            lw=2,
            marker="X",
            ms=8,
            mec="black",
            mew=0.6,
            label=f"collision ({counts['collision']})",
        ),
    ]
    if counts["other"]:
        handles.append(
            plt.Line2D(
                [],
                [],
                color=OUTCOME_COLOURS["other"],
                lw=2,
                marker="s",
                mec="black",
                mew=0.6,
                label=f"time limit ({counts['other']})",
            )
        )
    handles.append(plt.Line2D([], [], ls="", marker="o", mfc="white", mec="#08306b", mew=1.3, label="start"))
    ax.legend(
        handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=len(handles), fontsize=8, frameon=False
    )
    fig.tight_layout()
    return fig, ax


def _draw(samples, picture: Path, label: str, summary: dict, map_view: dict):
    """The trajectory picture, or None (and stderr says why) when it cannot be drawn."""
    from agents import plots

    if not samples or not any(s["xy"] for s in samples):
        return None
    title = f"{label}: success {100 * summary['success_rate']:.1f}% of {summary['tasks']} tasks ({len(samples)} drawn)"
    if "missing" in map_view:
        print(f"fuzzynav: warning: {picture.name} shows no map: {map_view['missing']}", file=sys.stderr)
    try:
        fig, _ = trajectory_figure(samples, title, map_view)
        return str(plots.save_figure(fig, picture, dpi=120))
    except plots.PlotUnavailable as hint:
        print(f"fuzzynav: {hint}", file=sys.stderr)
    except OutputError as error:  # the results themselves are still written and returned
        print(f"fuzzynav: warning: no trajectory picture: {error}", file=sys.stderr)
    return None


def _fmt(value, pattern: str) -> str:
    return "-" if value is None else pattern.format(value)


def markdown_table(results: dict) -> str:
    lines = [
        "| map | tasks | success rate [95% CI] | collision rate | avg path length (m) | avg execution time (s) "
        "| wall time / task (ms) |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for label, s in results.items():
        low, high = s["success_rate_ci95"]
        lines.append(
            f"| {label} | {s['tasks']} | {s['success_rate']:.3f} [{low:.3f}, {high:.3f}] | "
            f"{_fmt(s['collision_rate'], '{:.3f}')} | {_fmt(s['average_path_length_m'], '{:.2f}')} | "
            f"{_fmt(s['average_execution_time_s'], '{:.1f}')} | {_fmt(1e3 * s['wall_time_per_task_s'], '{:.2f}')} |"
        )
    return "\n".join(lines) + "\n"
