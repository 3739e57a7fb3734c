"""`fuzzynav probe RULEBOOK --map MAP [--task avoid|goal] [--episodes N] [--seed S] [--agent RUN_DIR ...]
[--driver NAME ...] [--env-arg KEY=VALUE ...] [--format text|json] [-o chart.png [--force]]`.

Exit 0 with the table (warnings on stderr, and in the JSON); 1 with one error (a rulebook's
diagnostics in full); 2 for usage. An existing chart is never overwritten without --force.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

EXIT_ERROR = 1


def add_parser(commands) -> argparse.ArgumentParser:
    from agents.drivers import DRIVERS
    from agents.envs import ENV_ARG_HELP, TASK_ENV_IDS
    from agents.probe import DEFAULT_SEED

    parser = commands.add_parser(
        "probe",
        help="rank scripted reference drivers (and trained agents) by a rulebook's reward",
        description="Roll out scripted reference drivers (stop, reflex, circle left/right, wall-follow, "
        "potential field, cautious, random; goal-seek on goal) and, with --agent, trained agents, all from the same "
        "seeded starts with the rulebook's reward, and rank them by return. Warns when a degenerate driver "
        "(stopping, circling) out-earns a traveling one, and when a trained agent earns less than the best "
        "scripted driver.",
    )
    parser.add_argument("rulebook", type=Path, metavar="RULEBOOK", help="reward rulebook (.fz or .yaml)")
    parser.add_argument("--map", default="simple", help="map name or ROS map YAML path (default simple)")
    parser.add_argument("--task", choices=sorted(TASK_ENV_IDS), default="avoid", help="fuzzynav task (default avoid)")
    parser.add_argument("--episodes", type=int, default=100, help="episodes per driver (default 100)")
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED, help=f"seed of the starts (default {DEFAULT_SEED})")
    parser.add_argument(
        "--agent", action="append", type=Path, default=[], metavar="RUN_DIR", help="a trained run to rank too"
    )
    parser.add_argument(
        "--driver",
        action="append",
        metavar="NAME",
        help=f"only these scripted drivers (repeatable; default all that fit the task): {', '.join(DRIVERS)}",
    )
    parser.add_argument(
        "--env-arg",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help=ENV_ARG_HELP,
    )
    parser.add_argument("--format", choices=("text", "json"), default="text", help="output format (default text)")
    parser.add_argument("-o", "--output", type=Path, metavar="CHART.png", help="write a bar chart of the returns")
    parser.add_argument("--force", action="store_true", help="overwrite an existing chart")
    parser.set_defaults(handler=run)
    return parser


def run(args: argparse.Namespace) -> int:
    from agents import checkpoint
    from agents.envs import EnvError, env_arguments

    def fail(message: str) -> int:
        print(f"fuzzynav probe: error: {message}", file=sys.stderr)
        return EXIT_ERROR

    if args.episodes < 1:
        return fail("--episodes must be >= 1")
    try:
        env_kwargs = env_arguments(args.env_arg, {"map": "--map", "rulebook": "RULEBOOK"})
    except ValueError as error:
        return fail(str(error))
    if args.output is not None:
        if args.output.suffix.lower() != ".png":
            return fail(f"-o {args.output}: the chart is a PNG; name it CHART.png")
        if args.output.exists() and not args.force:
            return fail(f"-o {args.output} exists; pass --force to overwrite it")
    import fuzzyc

    try:
        fuzzyc.load(args.rulebook)  # its own report, in full, before any env is built
    except fuzzyc.RulebookError as error:
        print(str(error), file=sys.stderr)
        return EXIT_ERROR
    from agents.probe import chart_png, probe, text_table

    try:
        result = probe(
            args.rulebook, args.map, args.task, args.episodes, args.seed, args.agent, args.driver, env_kwargs
        )
    except (EnvError, checkpoint.CheckpointError, ValueError) as error:
        return fail(str(error).strip().splitlines()[0])
    except OSError as error:
        return fail(f"{error.strerror or error}: {error.filename or ''}".rstrip(": "))
    if args.output is not None:
        from agents import plots
        from fuzzyc.atomic import write_bytes_atomic

        try:
            write_bytes_atomic(args.output, chart_png(result))
        except plots.PlotUnavailable as hint:
            print(f"fuzzynav probe: {hint}", file=sys.stderr)
    if args.format == "json":
        print(json.dumps(result.to_dict(), indent=2))
    else:
        print(text_table(result), end="")
    for warning in result.warnings:
        print(f"fuzzynav probe: warning: {warning}", file=sys.stderr)
    return 0
