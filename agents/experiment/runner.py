"""Train one population / evaluate one run, in-process, with the agents' own functions.

An item is finished when its marker (`experiment-done.json`, written atomically and last) holds
the item's fingerprint; then it is reused as it is. Each training member gets its marker in
its own run directory when its population finishes. A population with a checkpoint
(`population.pt`) but no markers resumes from it exactly, mid-episode included. Failures come back
as `RunFailed` with one line; an unexpected one's traceback goes to the item's `experiment-error.log`.
"""

from __future__ import annotations

import contextlib
import json
import signal
import sys
import time
import traceback
from pathlib import Path

from agents import checkpoint, rundir
from agents.config import Config, ConfigError
from agents.envs import EnvError
from agents.experiment.packing import PACK_FILE, PopulationRun
from agents.experiment.plan import EvaluationRun
from fuzzyc.atomic import OutputError

MARKER = "experiment-done.json"
ERROR_LOG = "experiment-error.log"


class RunFailed(RuntimeError):
    """One plan item failed; the message is one line."""


class RunInterrupted(RuntimeError):
    """Ctrl-C stopped the item; a training saved its checkpoint first."""


def read_marker(directory: Path, fingerprint: str) -> dict | None:
    """The finished item's summary, or None; a marker of another experiment is an error, a
    corrupt one is reported (the item is then redone)."""
    path = Path(directory) / MARKER
    if not path.exists():
        return None
    try:
        done = json.loads(path.read_text())
        if not isinstance(done, dict):
            raise ValueError(f"a JSON {type(done).__name__}, not an object")
    except (OSError, UnicodeDecodeError, ValueError) as error:  # JSONDecodeError is a ValueError
        reason = getattr(error, "strerror", None) or str(error).splitlines()[0]
        print(f"fuzzynav experiment: warning: {path} is corrupt ({reason}); redoing {directory}", file=sys.stderr)
        return None
    if done.get("fingerprint") != fingerprint:
        raise RunFailed(
            f"{directory} holds a finished run of a different experiment (other config, rulebook or "
            "tasks); use another --out"
        )
    return done


def _write_marker(directory: Path, summary: dict) -> dict:
    rundir.write_json(Path(directory) / MARKER, summary)
    return summary


def _one_line(item_id: str, directory: str, error: BaseException) -> RunFailed:
    """A failure as one line; an unexpected one (a bug, not the user's input) also leaves its
    full traceback in the item's ERROR_LOG, which the line names."""
    known = (ConfigError, checkpoint.CheckpointError, rundir.RunDirError, EnvError, RunFailed, OutputError)
    text = str(error).strip().splitlines()[0] if str(error).strip() else ""
    if isinstance(error, known):
        return RunFailed(f"{item_id}: {text}")
    log = Path(directory) / ERROR_LOG
    trace = "".join(traceback.format_exception(type(error), error, error.__traceback__))
    try:
        Path(directory).mkdir(parents=True, exist_ok=True)
        with open(log, "a", encoding="utf-8") as handle:  # appended: each failed attempt stays readable
            handle.write(f"--- {time.strftime('%Y-%m-%d %H:%M:%S')} {item_id}\n{trace}")
        where = f" (traceback in {log})"
    except OSError as write_error:
        where = f" (traceback not saved: {log}: {write_error.strerror or write_error})"
    return RunFailed(f"{item_id}: {type(error).__name__}: {text}{where}")


# --- training -----------------------------------------------------------------------------------
def train_population_run(pack: PopulationRun) -> list[dict]:
    """Train every member of `pack` in one population; one summary (and marker) per member."""
    try:
        return _train(pack)
    except (RunInterrupted, RunFailed):
        raise
    except Exception as error:  # foreign code (simulator, compiler, torch): one line, not a crash
        raise _one_line(pack.id, pack.dir, error) from None


def _train(pack: PopulationRun) -> list[dict]:
    from agents.population import store
    from agents.population.trainer import AgentSpec, train_population
    from agents.train import Interrupted

    directory = Path(pack.dir)
    start = time.perf_counter()
    try:
        data = store.load(directory) if store.is_population(directory) else None
    except checkpoint.CheckpointError as error:
        raise RunFailed(f"{pack.id}: {error}; delete {directory} to train these agents again from the start") from None
    if data is not None and not _same_population(data, pack):
        data = None  # a checkpoint of an older version of these items: start over
    specs, resumed_from = [], {}
    wall_before = 0.0  # the population's wall time in earlier processes, for a resumed one
    if data is not None:
        wall_before = max(float(entry.get("wall_time_s", 0.0)) for entry in data["members"])
        for run, entry in zip(pack.members, data["members"]):
            episodes = entry["counters"]["episodes"]
            resumed_from[run.dir] = episodes
            _, sha, _ = rundir.rulebook_for(Path(run.dir), entry.get("rulebook_sha256"), run.rulebook_path)
            rundir.truncate_log(Path(run.dir), episodes)
            specs.append(AgentSpec(Config.from_dict(run.config), Path(run.dir), sha))
    else:
        for run in pack.members:
            member = Path(run.dir)
            rundir.prepare_new(member, force=True)  # no marker: what is there is an unfinished try
            _, sha = rundir.store_rulebook(member, run.rulebook_path)
            rundir.write_json(member / rundir.CONFIG, run.config)
            specs.append(AgentSpec(Config.from_dict(run.config), member, sha))
        directory.mkdir(parents=True, exist_ok=True)
        rundir.write_json(directory / PACK_FILE, pack.pack_record())
    try:
        train_population(specs, directory, resume=data)
    except Interrupted as stop:
        raise RunInterrupted(f"{pack.id}: interrupted; checkpoint {stop}") from None
    wall = wall_before + time.perf_counter() - start
    summaries = []
    for run in pack.members:
        records = rundir.read_log(Path(run.dir))
        last = records[-1] if records else {}
        summary = {
            "fingerprint": run.fingerprint,
            "rulebook": run.rulebook,
            "seed": run.seed,
            "episodes": last.get("episode", 0),
            "steps": last.get("step", 0),
            "average_reward": last.get("average_reward"),
            "wall_time_s": wall,
            "resumed_from_episode": resumed_from.get(run.dir),
            "population": {"dir": pack.dir, "size": len(pack.members)},
        }
        summaries.append(_write_marker(Path(run.dir), summary))
    return summaries


def _same_population(data: dict, pack: PopulationRun) -> bool:
    """The checkpoint holds these members in this order, each the same run budget aside."""
    members = data["members"]
    return len(members) == len(pack.members) and all(
        entry["name"] == Path(run.dir).name and _same_run(entry["config"], run.config)
        for entry, run in zip(members, pack.members)
    )


def _same_run(saved: dict, wanted: dict) -> bool:
    """The checkpoint is this item's, budget aside (a run cut short continues to the budget)."""

    def strip(c: dict) -> dict:
        kwargs = {k: v for k, v in c["env_kwargs"].items() if k != "rulebook"}  # a path; the hash is checked
        return {**c, "env_kwargs": kwargs, "episodes": None, "steps": None}

    return strip(saved) == strip(wanted)


# --- evaluation ---------------------------------------------------------------------------------
def evaluate_one(item: EvaluationRun) -> dict:
    try:
        return _evaluate(item)
    except (RunInterrupted, RunFailed):
        raise
    except KeyboardInterrupt:
        raise RunInterrupted(f"{item.id}: interrupted") from None
    except Exception as error:
        raise _one_line(item.id, item.dir, error) from None


def _evaluate(item: EvaluationRun) -> dict:
    from agents.evaluate import evaluate_run

    directory = Path(item.dir)
    done = read_marker(directory, item.fingerprint)
    if done is not None:
        return {**done, "reused": True}
    start = time.perf_counter()
    with _interruptible():
        report = evaluate_run(
            Path(item.training_dir) / rundir.BEST if item.checkpoint == "best" else Path(item.training_dir),
            maps=[item.map_arg],
            tasks=item.tasks,
            seed=item.task_seed,
            num_envs=item.num_envs,
            trajectories=item.trajectories,
            out=directory,
            force=True,  # the item's own folder: without a marker, what is there is an unfinished try
            progress=False,
        )
    summary = report["maps"][item.map_arg]
    return _write_marker(
        directory,
        {
            "fingerprint": item.fingerprint,
            "rulebook": item.rulebook,
            "seed": item.seed,
            "map": item.map_name,
            "summary": summary,
            "checkpoint_episodes": report["checkpoint_episodes"],
            "wall_time_s": time.perf_counter() - start,
        },
    )


@contextlib.contextmanager
def _interruptible():
    """Workers ignore Ctrl-C while idle; an evaluation may stop on it (nothing to save)."""
    try:
        previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
