"""What an experiment runs: one training per (rulebook, seed), one evaluation per (training, map).

Every item is plain data (picklable for processes and Ray) with a fixed directory under --out
and a fingerprint of everything that decides its result, so a finished item can be reused and
a changed experiment is never mistaken for a finished one.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from agents.checkpoint import sha256_text
from agents.config import apply_overrides, preset
from agents.drivers import driver_names
from agents.envs import TASK_ENV_IDS, env_setting
from agents.experiment.spec import Spec


@dataclass(frozen=True)
class TrainingRun:
    rulebook: str
    seed: int
    rulebook_path: str
    config: dict
    """a full agents.config.Config as a dict."""
    dir: str
    fingerprint: str

    @property
    def id(self) -> str:
        return f"train {self.rulebook} seed {self.seed}"


@dataclass(frozen=True)
class EvaluationRun:
    rulebook: str
    seed: int
    map_name: str
    map_arg: str
    training_dir: str
    tasks: int
    task_seed: int
    num_envs: int
    trajectories: int
    dir: str
    fingerprint: str
    checkpoint: str = "last"
    """'last' (the training's checkpoint.pt) or 'best' (its best.pt)."""

    @property
    def id(self) -> str:
        return f"evaluate {self.rulebook} seed {self.seed} on {self.map_name}"


@dataclass(frozen=True)
class Plan:
    trainings: tuple[TrainingRun, ...]
    evaluations: tuple[EvaluationRun, ...]

    def evaluations_of(self, training: TrainingRun) -> list[EvaluationRun]:
        return [e for e in self.evaluations if e.training_dir == training.dir]


def _digest(data) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def training_config(spec: Spec, rulebook_path: Path, seed: int, task: str | None = None) -> dict:
    t = spec.training
    overrides = dict(t.config)
    overrides.update(
        env_id=TASK_ENV_IDS[task or t.task],
        env_kwargs={**overrides.get("env_kwargs", {}), "map": t.map, "rulebook": str(rulebook_path)},
        seed=seed,
        episodes=t.episodes,
        steps=t.steps,
        checkpoint_every=t.checkpoint_every,
        torch_threads=1,  # one intra-op thread per worker (SPEC section 5)
    )
    return apply_overrides(preset(t.preset), overrides).to_dict()


def make_plan(spec: Spec, out: Path) -> Plan:
    out = Path(out).resolve()
    trainings, evaluations = [], []
    ev = spec.evaluation
    best = ["best"] if ev.checkpoint == "best" else []
    for name, entry in spec.rulebooks.items():
        rulebook_sha = sha256_text(entry.path.read_text(encoding="utf-8"))
        for seed in spec.seeds:
            config = training_config(spec, entry.path, seed, spec.task_of(name))
            # the rulebook's path may move; its text and the rest of the config decide the run
            key = {**config, "env_kwargs": {**config["env_kwargs"], "rulebook": rulebook_sha}}
            run = TrainingRun(
                name, seed, str(entry.path), config, str(out / "train" / f"{name}-seed{seed}"), _digest(key)
            )
            trainings.append(run)
            for map_name, m in ev.maps.items():
                evaluations.append(
                    EvaluationRun(
                        rulebook=name,
                        seed=seed,
                        map_name=map_name,
                        map_arg=m.map,
                        training_dir=run.dir,
                        tasks=ev.tasks,
                        task_seed=ev.seed,
                        num_envs=ev.num_envs,
                        trajectories=ev.trajectories,
                        dir=str(out / "evaluate" / f"{name}-seed{seed}" / map_name),
                        # the task set depends on the seed only, not on num_envs (agents.evaluate);
                        # 'last' adds nothing, so evaluations made before `checkpoint` keep theirs
                        fingerprint=_digest([run.fingerprint, m.map, ev.tasks, ev.seed, *best]),
                        checkpoint=ev.checkpoint,
                    )
                )
    return Plan(tuple(trainings), tuple(evaluations))


@dataclass(frozen=True)
class DriverRun:
    """Scripted reference drivers on one map, on the tasks every agent of `task` is evaluated
    on (the same seeded starts), with the reward of that task's first rulebook."""

    task: str
    rulebook: str
    rulebook_path: str
    drivers: tuple[str, ...]
    map_name: str
    map_arg: str
    tasks: int
    task_seed: int
    dir: str
    fingerprint: str
    env_kwargs: tuple[tuple[str, object], ...] = ()
    """the trainings' env keyword arguments besides map and rulebook (a lidar scaling, say), so
    the drivers see what the agents see."""

    @property
    def id(self) -> str:
        return f"drive {', '.join(self.drivers)} on {self.map_name} ({self.task})"


def driver_runs(spec: Spec, out: Path) -> tuple[DriverRun, ...]:
    """One item per (task, map) of the experiment: its drivers need no training, and their
    success, path length and time do not depend on the reward."""
    out = Path(out).resolve()
    ev = spec.evaluation
    if not ev.drivers:
        return ()
    first_of: dict[str, str] = {}
    for name in spec.rulebooks:
        first_of.setdefault(spec.task_of(name), name)
    env = env_setting(spec.training.config.get("env_kwargs", {}))
    extra = [sorted(env.items())] if env else []  # no extra: the fingerprints of runs made before env_kwargs
    runs = []
    for task, rulebook in first_of.items():
        drivers = tuple(d for d in ev.drivers if d in driver_names(task))
        if not drivers:
            continue
        path = spec.rulebooks[rulebook].path
        sha = sha256_text(path.read_text(encoding="utf-8"))
        for map_name, m in ev.maps.items():
            runs.append(
                DriverRun(
                    task=task,
                    rulebook=rulebook,
                    rulebook_path=str(path),
                    drivers=drivers,
                    map_name=map_name,
                    map_arg=m.map,
                    tasks=ev.tasks,
                    task_seed=ev.seed,
                    dir=str(out / "drivers" / task / map_name),
                    fingerprint=_digest(["drivers", task, list(drivers), sha, m.map, ev.tasks, ev.seed, *extra]),
                    env_kwargs=tuple(sorted(env.items())),
                )
            )
    return tuple(runs)
