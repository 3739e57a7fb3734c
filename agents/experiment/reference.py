"""The experiment's reference rows: scripted drivers (agents.drivers) on the tasks the trained
agents are evaluated on, summarised with the evaluation's own metrics, so every results table
has a row to beat. Finished items are reused by their marker, as trainings and evaluations are.
"""

from __future__ import annotations

import time
from pathlib import Path

from agents import rundir
from agents.envs import TASK_ENV_IDS
from agents.experiment.plan import DriverRun
from agents.experiment.runner import MARKER, RunFailed, RunInterrupted, read_marker
from agents.metrics import summarise_tasks


def drive_one(item: DriverRun) -> dict:
    try:
        return _drive(item)
    except (RunInterrupted, RunFailed):
        raise
    except KeyboardInterrupt:
        raise RunInterrupted(f"{item.id}: interrupted") from None
    except Exception as error:  # foreign code (simulator, compiler): one line, not a crash
        text = (str(error).strip().splitlines() or [""])[0]
        raise RunFailed(f"{item.id}: {type(error).__name__}: {text}") from None


def _drive(item: DriverRun) -> dict:
    from agents.drivers import Lidar
    from agents.probe import rollout, scripted

    directory = Path(item.dir)
    done = read_marker(directory, item.fingerprint)
    if done is not None:
        return {**done, "reused": True}
    start = time.perf_counter()
    kwargs = {**dict(item.env_kwargs), "map": item.map_arg, "rulebook": item.rulebook_path}
    contenders = scripted(item.task, Lidar.of_env(kwargs), seed=item.task_seed, names=list(item.drivers))
    outcomes = rollout(contenders, TASK_ENV_IDS[item.task], kwargs, item.tasks, item.task_seed)
    wall = time.perf_counter() - start
    summaries = {}
    for name, o in outcomes.items():
        tasks = [
            {
                "success": bool(o["success"][k]),
                "collision": bool(o["collision"][k]),
                "path_length": float(o["path_length"][k]),
                "elapsed_time": float(o["time"][k]),
                "reward": float(o["return"][k]),
            }
            for k in range(item.tasks)
        ]
        summaries[name] = summarise_tasks(tasks, wall / len(outcomes))
    directory.mkdir(parents=True, exist_ok=True)
    summary = {
        "fingerprint": item.fingerprint,
        "task": item.task,
        "map": item.map_name,
        "rulebook": item.rulebook,
        "drivers": summaries,
        "wall_time_s": wall,
    }
    rundir.write_json(directory / MARKER, summary)
    return summary
