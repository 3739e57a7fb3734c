"""The one code path that decides what runs: the unfinished trainings packed into populations
(agents.experiment.packing) first, each agent's evaluations as soon as its population finishes,
then the table and the pictures. The executor only runs items.
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import FIRST_COMPLETED, wait
from pathlib import Path

from agents import rundir
from agents.envs import TASK_ENV_IDS, make_envs
from agents.experiment import results
from agents.experiment.packing import PopulationRun, pack_trainings
from agents.experiment.plan import DriverRun, TrainingRun, driver_runs, make_plan
from agents.experiment.reference import drive_one
from agents.experiment.runner import RunFailed, RunInterrupted, evaluate_one, read_marker, train_population_run
from agents.experiment.spec import Spec
from fuzzyc.atomic import make_folder, write_text_atomic


class ExperimentFailed(RuntimeError):
    """Some items failed (each already reported on its own line)."""


def _say(text: str) -> None:
    print(f"fuzzynav experiment: {text}", file=sys.stderr, flush=True)


def check_inputs(spec: Spec) -> None:
    """Fail before any work: every rulebook must compile into the env, every map must load."""
    env_id = TASK_ENV_IDS[spec.training.task]
    first = next(iter(spec.rulebooks.values())).path
    for name, entry in spec.rulebooks.items():
        task_env = TASK_ENV_IDS[spec.task_of(name)]
        make_envs(task_env, 1, {"map": spec.training.map, "rulebook": str(entry.path)}).close()
    for m in spec.evaluation.maps.values():
        make_envs(env_id, 1, {"map": m.map, "rulebook": str(first)}).close()


def run_experiment(spec: Spec, out: Path, executor, *, measure_cost: bool = True, pictures: bool = True) -> dict:
    start = time.perf_counter()
    out = Path(out)
    make_folder(out, option="--out")
    check_inputs(spec)
    plan = make_plan(spec, out)
    references = driver_runs(spec, out)  # reference drivers need no training: they start at once
    total = len(plan.trainings) + len(plan.evaluations) + len(references)
    _say(
        f"{len(plan.trainings)} trainings and {len(plan.evaluations)} evaluations on {executor.workers} "
        f"{executor.name} workers; results in {out}"
    )

    trained, evaluated, driven, failures = [], [], [], []
    finished = 0
    futures = {}

    def report(item, result) -> None:
        nonlocal finished
        finished += 1
        _say(f"[{finished}/{total}] {item.id}: {_describe(result)}")
        if isinstance(item, DriverRun):
            driven.append(result)
        elif isinstance(item, TrainingRun):
            trained.append(result)
            for evaluation in plan.evaluations_of(item):
                futures[executor.submit(evaluate_one, evaluation)] = evaluation
        else:
            evaluated.append(result)

    def fail(item, error: BaseException, count: int = 1) -> None:
        nonlocal finished
        finished += count
        message = str(error) if isinstance(error, RunFailed) else f"{item.id}: {type(error).__name__}: {error}"
        failures.append(message)
        _say(f"[{finished}/{total}] FAILED {message.splitlines()[0]}")

    try:
        pending = []
        for training in plan.trainings:  # a finished agent is reused, never retrained
            try:
                done = read_marker(Path(training.dir), training.fingerprint)
            except RunFailed as error:
                fail(training, error)
                continue
            if done is None:
                pending.append(training)
            else:
                report(training, {**done, "reused": True})
        packs = pack_trainings(pending, out, executor.workers, spec.training.population_size)
        if packs:
            sizes = " + ".join(str(len(p.members)) for p in packs)
            _say(f"{len(pending)} trainings as {len(packs)} population{'s' * (len(packs) > 1)} ({sizes} agents)")
        futures.update({executor.submit(train_population_run, p): p for p in packs})
        futures.update({executor.submit(drive_one, d): d for d in references})
        while futures:
            done, _ = wait(list(futures), return_when=FIRST_COMPLETED)
            for future in done:
                item = futures.pop(future)
                try:
                    result = future.result()
                except Exception as error:
                    cause = getattr(error, "cause", error)  # Ray wraps a task's exception
                    if isinstance(cause, RunInterrupted):
                        raise KeyboardInterrupt from None
                    fail(item, cause, len(item.members) if isinstance(item, PopulationRun) else 1)
                    continue
                if isinstance(item, PopulationRun):
                    for member, summary in zip(item.members, result):
                        report(member, summary)
                else:
                    report(item, result)
    except KeyboardInterrupt:
        executor.shutdown(cancel=True)
        raise
    executor.shutdown()
    if failures:
        raise ExperimentFailed(
            f"{len(failures)} of {total} runs failed (first: {failures[0].splitlines()[0]}); rerun to retry them"
        )

    cells = results.aggregate(spec, evaluated) + results.driver_cells(spec, driven)
    trained.sort(key=lambda t: (list(spec.rulebooks).index(t["rulebook"]), t["seed"]))
    cost = results.reward_cost(spec) if measure_cost else None
    wall = time.perf_counter() - start
    report = {
        "experiment": spec.name,
        "profile": spec.profile,
        "source": str(spec.source),
        "seeds": list(spec.seeds),
        "tasks_per_map": spec.evaluation.tasks,
        "maps": {name: m.map for name, m in spec.evaluation.maps.items()},
        "cells": cells,
        "trainings": [{k: v for k, v in t.items() if k != "fingerprint"} for t in trained],
        "evaluations": sorted(
            ({k: v for k, v in e.items() if k != "fingerprint"} for e in evaluated),
            key=lambda e: (e["rulebook"], e["seed"], e["map"]),
        ),
        "reference_drivers": sorted(
            ({k: v for k, v in d.items() if k != "fingerprint"} for d in driven), key=lambda d: (d["task"], d["map"])
        ),
        "reward_cost": cost,
        "wall_time_s": wall,
    }
    report["work_s"] = results.work_seconds(report["trainings"], report["evaluations"], report["reference_drivers"])
    if pictures:
        from agents.experiment import pictures as drawing

        report["pictures"] = drawing.draw_all(spec, plan, report, out, _say)
    rundir.write_json(out / "results.json", report)
    text = results.markdown(spec, cells, report["trainings"], cost, wall, report["work_s"])
    write_text_atomic(out / "results.md", text)
    _say(f"done in {wall:.0f} s: {out / 'results.md'}")
    return report


def _describe(result: dict) -> str:
    if "drivers" in result:
        what = ", ".join(f"{name} {s['success_rate']:.3f}" for name, s in result["drivers"].items())
        what = f"success rate {what} over {next(iter(result['drivers'].values()))['tasks']} tasks"
    elif "summary" in result:
        s = result["summary"]
        what = f"success rate {s['success_rate']:.3f} over {s['tasks']} tasks"
    else:
        what = f"{result['episodes']} episodes, {result['steps']} steps"
        if result.get("resumed_from_episode") is not None and not result.get("reused"):
            what += f", resumed from episode {result['resumed_from_episode']}"
    if result.get("reused"):
        return f"reused (finished earlier: {what})"
    return f"{what} in {result['wall_time_s']:.0f} s"
