"""`fuzzynav train` for several rulebooks and/or seeds: one population, one run directory each.

    fuzzynav train --rulebook rulebooks/paper.fz --rulebook rulebooks/constant.fz --seeds 0,1,2 \\
        --map simple --task avoid --steps 20000 --out runs/pop
    fuzzynav train --resume runs/pop [--steps 10000]        # exactly where it stopped

Agent (rulebook R, seed S) writes `OUT/<R's name>-seed<S>/`, the layout of an ordinary run, so
`fuzzynav evaluate OUT/paper-seed0` works on it; `OUT/population.pt` is the checkpoint of all.
"""

from __future__ import annotations

import argparse
import copy
import sys
from pathlib import Path

from agents import checkpoint, rundir
from agents.config import Config, ConfigError, apply_overrides, extended_budget
from agents.envs import EnvError
from agents.metrics import MovingAverage
from agents.population import store
from agents.population.members import Counters, stop_reason


def parse_seeds(text: str) -> list[int]:
    try:
        seeds = [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise ConfigError(f"--seeds needs integers separated by commas, like 0,1,2; got {text!r}") from None
    if not seeds or len(set(seeds)) != len(seeds):
        raise ConfigError(f"--seeds needs distinct integers like 0,1,2; got {text!r}")
    return seeds


def member_name(rulebook: str | None, seed: int) -> str:
    return f"{Path(rulebook).stem if rulebook else 'run'}-seed{seed}"


def new_members(args: argparse.Namespace, new_config) -> list[tuple[Config, Path, str | None]]:
    """(config, run directory, rulebook sha256) of every (rulebook, seed), run directories made."""
    rulebooks = args.rulebook or [None]
    seeds = parse_seeds(args.seeds) if args.seeds else [args.seed if args.seed is not None else 0]
    if args.seed is not None and args.seeds:
        raise ConfigError("give either --seed or --seeds")
    if len(set(rulebooks)) != len(rulebooks):
        raise ConfigError("a rulebook is given twice with --rulebook; each one trains its own agents once")
    names = {}
    for rulebook in rulebooks:
        name = member_name(rulebook, seeds[0])
        if name in names and names[name] != rulebook:
            raise ConfigError(
                f"rulebooks {names[name]} and {rulebook} would share the run directory {name}; rename one"
            )
        names[name] = rulebook
    configs = []  # every config first: a bad option or rulebook fails before anything is written
    for rulebook in rulebooks:
        for seed in seeds:
            single = copy.copy(args)
            single.rulebook, single.seed = rulebook, seed
            configs.append(new_config(single))
    for rulebook in rulebooks:
        if rulebook is not None and not Path(rulebook).is_file():
            raise rundir.RunDirError(f"cannot read rulebook {rulebook}: no such file")
    out = args.out
    if out.exists() and not out.is_dir():
        raise rundir.RunDirError(f"--out {out} exists and is not a directory")
    if out.exists() and any(out.iterdir()) and not args.force:
        raise rundir.RunDirError(f"--out {out} is not empty; use --resume {out} to continue or --force to start over")
    out.mkdir(parents=True, exist_ok=True)
    if store.path(out).exists():
        store.path(out).unlink()
    members = []
    for config in configs:
        run = out / member_name(config.env_kwargs.get("rulebook"), config.seed)
        rundir.prepare_new(run, args.force)
        sha = None
        if config.env_kwargs.get("rulebook"):
            _, sha = rundir.store_rulebook(run, config.env_kwargs["rulebook"])
        rundir.write_json(run / rundir.CONFIG, config.to_dict())
        members.append((config, run, sha))
    return members


def resumed_members(args: argparse.Namespace, apply_settings, flag_overrides) -> tuple[list, dict]:
    """Configs of a stopped population, with the budget extended as `fuzzynav train --resume` does."""
    out = args.resume
    if args.out is not None and args.out.resolve() != out.resolve():
        raise ConfigError("--resume continues in its own directory; drop --out")
    for option in ("env", "map", "task", "config", "seed", "seeds", "num_envs", "rulebook"):
        if getattr(args, option, None) is not None:
            raise ConfigError(f"--{option.replace('_', '-')} cannot change on --resume of a population")
    data = store.load(out)
    members, done = [], []
    for entry in data["members"]:
        run = out / entry["name"]
        config = Config.from_dict(entry["config"])
        path, sha, _ = rundir.rulebook_for(run, entry.get("rulebook_sha256"), None)
        overrides: dict = {}
        if path is not None:
            overrides["env_kwargs"] = {**config.env_kwargs, "rulebook": path}
        counters = entry["counters"]
        overrides.update(extended_budget(counters, args.episodes, args.steps))
        overrides.update(flag_overrides(args))
        apply_settings(config, overrides, args.set)
        config = apply_overrides(config, overrides)
        rundir.truncate_log(run, counters["episodes"])
        rundir.write_json(run / rundir.CONFIG, config.to_dict())
        members.append((config, run, sha))
        average = MovingAverage(config.average_window, list(entry["reward_window"])).mean
        reason = stop_reason(config, Counters(**counters), average)
        done.append(reason and f"{run.name} {resume_note(reason, config, counters)}")
    if all(done):
        raise ConfigError(f"every agent of {out} is done: {'; '.join(done)}")
    return members, data


def resume_note(reason: str, config: Config, counters: dict) -> str:
    """What `--resume` says of a run that `stop_reason` calls done, and what to pass to go on."""
    if reason == "average reward":
        return (
            f"already reached its stop_average_reward {config.stop_average_reward:g} (its windowed average); "
            "pass a higher --stop-average-reward R, or --set stop_average_reward=null, to train on"
        )
    return (
        f"already finished its budget ({counters['episodes']} episodes, {counters['global_step']} steps); "
        "pass --episodes N or --steps N to train that much more"
    )


def run_population(args: argparse.Namespace) -> int:
    import torch

    from agents import cli
    from agents.population import selection
    from agents.population.progress import PopulationProgress
    from agents.population.trainer import AgentSpec, Interrupted, train_population

    if args.resume is not None:
        members, data = resumed_members(args, cli._apply_settings, cli._flag_overrides)
        out = args.resume
    else:
        if args.out is None:
            raise ConfigError("train needs --out DIR (or --resume DIR)")
        members, data, out = new_members(args, cli._new_config), None, args.out
    specs = [AgentSpec(config, run, sha) for config, run, sha in members]
    torch.set_num_threads(specs[0].config.torch_threads)
    progress = PopulationProgress(len(specs), enabled=not args.no_progress)
    try:
        results = train_population(
            specs, out, resume=data, progress=progress, checkpoint_minutes=args.checkpoint_minutes
        )
    except EnvError:
        if data is None:  # a new population that never started: leave no half-made directories behind
            for spec in specs:
                rundir.discard_new(spec.run_dir)
            rundir.discard_new(out)
        raise
    except Interrupted as stop:
        print(
            f"\nfuzzynav: interrupted; checkpoint saved to {stop}. Continue with: fuzzynav train --resume {out}",
            file=sys.stderr,
        )
        for spec in specs:
            cli._plot_training(spec.run_dir, spec.config)
        return cli.EXIT_INTERRUPTED
    for spec, result in zip(specs, results):
        cli._plot_training(spec.run_dir, spec.config)
        c = result.counters
        average = f"average reward {result.average_reward:.3f}" if c.episodes else "no episode finished"
        print(f"{spec.run_dir}: stopped on {result.reason}: {c.episodes} episodes, {c.global_step} steps, {average}")
        if (best := selection.summary(spec.run_dir)) is not None:
            print(f"{spec.run_dir}: {best}")
    return 0


def is_population(args: argparse.Namespace) -> bool:
    if args.resume is not None:  # a population's directory: its checkpoint, or members without one yet
        return store.is_population(args.resume) or any(args.resume.glob(f"*/{rundir.CONFIG}"))
    return bool(args.seeds) or len(args.rulebook or []) > 1


def no_checkpoint_hint(run: Path) -> str:
    """What `--resume` says about a run that stopped before its first checkpoint."""
    if (run / rundir.CONFIG).exists() and not (run / checkpoint.FILENAME).exists():
        return (
            f"{run} has no checkpoint yet (it stopped before its first one); start it again with the "
            f"same options and --out {run} --force"
        )
    return ""
