"""`fuzzynav train` and `fuzzynav evaluate` (`experiment` and `probe` bring their own parsers).

Every failure a user can cause (bad option, unreadable or corrupt checkpoint, wrong rulebook,
an env that cannot be built) is one line on stderr and exit status 1; Ctrl-C during training
saves a checkpoint and exits 130.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch

from agents import checkpoint, rundir
from agents.config import (
    DEFAULT_PRESET,
    PRESETS,
    Config,
    ConfigError,
    apply_overrides,
    extended_budget,
    load_file,
    parse_value,
    preset,
    split_setting,
)
from agents.envs import ENV_ARG_HELP, TASK_ENV_IDS, EnvError, env_arguments
from fuzzyc.atomic import OutputError

EXIT_ERROR = 1
EXIT_INTERRUPTED = 130


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="fuzzynav", description="Train and evaluate DDPG navigation agents.")
    commands = parser.add_subparsers(dest="command", required=True)

    train = commands.add_parser(
        "train",
        help="train a DDPG agent",
        description="Train a DDPG agent.",
        epilog=_config_keys(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _env_options(train)
    budget = train.add_argument_group("budget (with --resume: this many more)")
    budget.add_argument("--episodes", type=int, help="stop after N episodes")
    budget.add_argument("--steps", type=int, help="stop after N environment steps")
    train.add_argument("--seed", type=int, help="the run's seed (default 0)")
    train.add_argument(
        "--seeds", metavar="S,S,...", help="train one agent per seed (and per --rulebook) as one population"
    )
    train.add_argument(
        "--checkpoint-minutes",
        type=float,
        default=5.0,
        metavar="M",
        help="also checkpoint every M minutes (default 5; 0: only every K episodes)",
    )
    train.add_argument("--out", type=Path, help="run directory to create")
    train.add_argument("--resume", type=Path, metavar="DIR", help="continue the run in DIR from its checkpoint")
    train.add_argument("--force", action="store_true", help="reuse a non-empty --out, deleting its old run files")
    train.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        default=DEFAULT_PRESET,
        help=f"hyperparameter preset (default {DEFAULT_PRESET})",
    )
    train.add_argument("--config", type=Path, help="YAML or JSON file of config overrides")
    train.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override one config field")
    train.add_argument("--num-envs", type=int, help="sub-environments stepped together")
    train.add_argument("--checkpoint-every", type=int, metavar="K", help="checkpoint every K episodes")
    train.add_argument(
        "--stop-average-reward", type=float, metavar="R", help="stop when the windowed average reaches R"
    )
    train.add_argument("--threads", type=int, help="torch intra-op threads (default 1)")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")

    evaluate = commands.add_parser("evaluate", help="evaluate a trained agent", description="Evaluate a trained agent.")
    evaluate.add_argument("run", type=Path, metavar="DIR", help="run directory (or checkpoint file)")
    evaluate.add_argument(
        "--maps", help="comma-separated maps: names (simple, complex, office, random:SEED) or YAML paths"
    )
    evaluate.add_argument("--tasks", type=int, default=6000, help="navigation tasks per map (default 6000)")
    evaluate.add_argument("--seed", type=int, default=12345, help="seed of the task starts (default 12345)")
    evaluate.add_argument("--num-envs", type=int, default=64, help="sub-environments stepped together (default 64)")
    evaluate.add_argument("--rulebook", help="use this rulebook instead of the one stored with the run")
    evaluate.add_argument("--task", choices=sorted(TASK_ENV_IDS), help="override the run's task")
    evaluate.add_argument("--env", help="override the run's gymnasium env id")
    evaluate.add_argument("--env-arg", action="append", default=[], metavar="KEY=VALUE", help=ENV_ARG_HELP)
    evaluate.add_argument("--trajectories", type=int, default=20, help="sample trajectories drawn per map")
    evaluate.add_argument("--out", type=Path, help="where to write results (default: the run directory)")
    evaluate.add_argument(
        "--force", action="store_true", help="replace the evaluation.json, evaluation.md and pictures already there"
    )
    evaluate.add_argument("--threads", type=int, default=1, help="torch intra-op threads (default 1)")
    evaluate.add_argument("--no-progress", action="store_true", help="no progress bar")

    from agents.experiment.command import add_parser as add_experiment  # its own errors and exit codes

    add_experiment(commands)
    from agents.probe_command import add_parser as add_probe  # its own errors and exit codes

    add_probe(commands)
    return parser


def _config_keys() -> str:
    fields = [f"{name}={value!r}" for name, value in Config().to_dict().items()]
    lines, line = [], " "
    for item in fields:
        if len(line) + len(item) > 96:
            lines.append(line)
            line = " "
        line += " " + item
    lines.append(line)
    return (
        "config keys for --set and --config (the 'large' preset's values; agents/config.py\nexplains each):\n"
        + "\n".join(lines)
    )


def _env_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("environment")
    group.add_argument(
        "--rulebook",
        action="append",
        help="reward rulebook file (.fz or .yaml); several train one agent each, as one population",
    )
    group.add_argument("--map", help="map name (simple, complex, office, random:SEED) or ROS map YAML path")
    group.add_argument("--task", choices=sorted(TASK_ENV_IDS), help="fuzzynav task (default avoid)")
    group.add_argument("--env", help="any gymnasium env id instead of the fuzzynav task (e.g. Pendulum-v1)")


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.command in ("experiment", "probe"):
        return args.handler(args)
    try:
        if args.command == "train":
            return run_train(args)
        torch.set_num_threads(args.threads)  # the process's choice, made here and nowhere in the library
        return run_evaluate(args)
    except (ConfigError, checkpoint.CheckpointError, rundir.RunDirError, EnvError, OutputError) as error:
        print(f"fuzzynav: error: {error}", file=sys.stderr)
        return EXIT_ERROR
    except OSError as error:
        print(f"fuzzynav: error: {error.strerror or error}: {error.filename or ''}".rstrip(": "), file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:  # outside the training loop (which saves first): nothing to keep
        print("\nfuzzynav: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


# --- train ------------------------------------------------------------------------------------
def run_train(args: argparse.Namespace) -> int:
    from agents.population import command as population
    from agents.population.progress import AgentProgress
    from agents.train import Interrupted, train

    if population.is_population(args):
        return population.run_population(args)
    args.rulebook = args.rulebook[0] if args.rulebook else None
    if args.resume is not None and population.no_checkpoint_hint(args.resume):
        raise ConfigError(population.no_checkpoint_hint(args.resume))
    if args.resume is not None:
        run, config, data, rulebook_sha = _resume_config(args)
    else:
        if args.out is None:
            raise ConfigError("train needs --out DIR (or --resume DIR)")
        run = args.out
        config = _new_config(args)
        rundir.prepare_new(run, args.force)
        rulebook_sha = None
        if config.env_kwargs.get("rulebook"):
            _, rulebook_sha = rundir.store_rulebook(run, config.env_kwargs["rulebook"])
        data = None
    rundir.write_json(run / rundir.CONFIG, config.to_dict())
    torch.set_num_threads(config.torch_threads)  # the process's choice: train() leaves it alone

    progress = AgentProgress(config.episodes, config.steps, enabled=not args.no_progress)
    try:
        result = train(
            config,
            run,
            resume=data,
            rulebook_sha256=rulebook_sha,
            progress=progress,
            checkpoint_minutes=args.checkpoint_minutes,
        )
    except EnvError:
        if data is None:  # a new run that never started: leave no half-made directory behind
            rundir.discard_new(run)
        raise
    except Interrupted as stop:
        print(
            f"\nfuzzynav: interrupted; checkpoint saved to {stop}. Continue with: fuzzynav train --resume {run}",
            file=sys.stderr,
        )
        _plot_training(run, config)
        return EXIT_INTERRUPTED
    _plot_training(run, config)
    c = result.counters
    average = f"average reward {result.average_reward:.3f}" if c.episodes else "no episode finished"
    print(f"stopped on {result.reason}: {c.episodes} episodes, {c.global_step} steps, {average}; run directory {run}")
    from agents.population import selection

    if (best := selection.summary(run)) is not None:
        print(best)
    return 0


def _new_config(args: argparse.Namespace) -> Config:
    config = preset(args.preset)
    overrides: dict = {}
    if args.config is not None:
        overrides.update(load_file(args.config))
    if args.env is not None:
        overrides["env_id"] = args.env
    elif args.task is not None or "env_id" not in overrides:
        overrides["env_id"] = TASK_ENV_IDS[args.task or "avoid"]
    env_kwargs = dict(overrides.get("env_kwargs", config.env_kwargs))
    if args.map is not None:
        env_kwargs["map"] = args.map
    rulebook = args.rulebook[0] if isinstance(args.rulebook, list) else args.rulebook  # --rulebook appends
    if rulebook is not None:
        env_kwargs["rulebook"] = str(Path(rulebook))
    overrides["env_kwargs"] = env_kwargs
    overrides.update(_flag_overrides(args))
    if args.episodes is not None or args.steps is not None:
        overrides["episodes"] = args.episodes
        overrides["steps"] = args.steps
    _apply_settings(config, overrides, args.set)
    return apply_overrides(config, overrides)


def _flag_overrides(args: argparse.Namespace) -> dict:
    flags = {
        "seed": args.seed,
        "num_envs": args.num_envs,
        "checkpoint_every": args.checkpoint_every,
        "stop_average_reward": args.stop_average_reward,
        "torch_threads": args.threads,
    }
    return {k: v for k, v in flags.items() if v is not None}


def _resume_config(args: argparse.Namespace):
    from agents.metrics import MovingAverage
    from agents.population import command as population
    from agents.population.members import Counters, stop_reason

    run = args.resume
    if args.out is not None and args.out.resolve() != run.resolve():
        raise ConfigError("--resume continues in its own directory; drop --out")
    for option in ("env", "map", "task", "config", "seed", "num_envs"):
        if getattr(args, option) is not None:
            raise ConfigError(f"--{option.replace('_', '-')} cannot change on --resume (the run keeps its own)")
    data = checkpoint.load(run)
    config = Config.from_dict(data["config"])
    path, rulebook_sha, note = rundir.rulebook_for(run, data.get("rulebook_sha256"), args.rulebook)
    if note:
        print(f"fuzzynav: {note}", file=sys.stderr)
    if args.rulebook is not None:  # training goes on with it: the run now keeps this one
        copy, rulebook_sha = rundir.store_rulebook(run, args.rulebook)
        path = str(copy)
    if not data.get("exact", False):
        print(
            "fuzzynav: note: this checkpoint was taken mid-episode; the interrupted episodes start over",
            file=sys.stderr,
        )
    overrides: dict = {}
    if path is not None:
        overrides["env_kwargs"] = {**config.env_kwargs, "rulebook": path}
    counters = data["counters"]
    overrides.update(extended_budget(counters, args.episodes, args.steps))
    overrides.update(_flag_overrides(args))
    _apply_settings(config, overrides, args.set)
    config = apply_overrides(config, overrides)
    reason = stop_reason(config, Counters(**counters), MovingAverage(config.average_window, data["reward_window"]).mean)
    if reason:
        raise ConfigError(f"{run} {population.resume_note(reason, config, counters)}")
    rundir.truncate_log(run, counters["episodes"])
    return run, config, data, rulebook_sha


def _apply_settings(config: Config, overrides: dict, settings: list[str]) -> None:
    """`--set key=value`, in order; `env_kwargs` merges into the env's arguments."""
    for item in settings:
        key, value = split_setting(item, "--set")
        parsed = parse_value(config, key, value)
        if key == "env_kwargs":
            parsed = {**overrides.get("env_kwargs", config.env_kwargs), **parsed}
        overrides[key] = parsed


def _plot_training(run: Path, config: Config) -> None:
    from agents import plots

    records = rundir.read_log(run)
    if not records:
        return
    try:
        plots.training_curves(
            records, run / rundir.CURVES, title=f"{config.env_id} {config.env_kwargs.get('map', '')}".strip()
        )
    except plots.PlotUnavailable as hint:
        print(f"fuzzynav: {hint}", file=sys.stderr)
    except OutputError as error:  # the run itself is complete
        print(f"fuzzynav: warning: no training curves: {error}", file=sys.stderr)


# --- evaluate ---------------------------------------------------------------------------------
def run_evaluate(args: argparse.Namespace) -> int:
    from agents.evaluate import evaluate_run, markdown_table

    env_args = env_arguments(args.env_arg, {"map": "--maps", "rulebook": "--rulebook"})  # ConfigError: one line
    report = evaluate_run(
        args.run,
        maps=[m.strip() for m in args.maps.split(",") if m.strip()] if args.maps else None,
        tasks=args.tasks,
        seed=args.seed,
        num_envs=args.num_envs,
        rulebook=args.rulebook,
        task=args.task,
        env=args.env,
        env_args=env_args,
        trajectories=args.trajectories,
        out=args.out,
        force=args.force,
        progress=not args.no_progress,
    )
    print(markdown_table(report["maps"]), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
