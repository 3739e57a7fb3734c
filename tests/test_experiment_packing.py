"""`fuzzynav experiment` packs its trainings into populations: how they are packed, that the
results do not depend on the packing (bit for bit), and that an interrupted population resumes
from its checkpoint while a finished agent is never retrained. In-process (the executors only
run items; tests/test_experiment_run.py runs the same through processes and Ray)."""

import json
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import Future
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
from paths import REPO, RULEBOOKS

from agents import checkpoint, rundir
from agents.experiment import driver, runner
from agents.experiment.packing import PACK_FILE, pack_trainings
from agents.experiment.plan import make_plan
from agents.experiment.spec import load
from agents.population import store

pytest.importorskip("sim")

TINY = f"""\
name: tiny-packing
rulebooks:
  fuzzy: {{path: {RULEBOOKS / "paper.fz"}}}
  constant: {{path: {RULEBOOKS / "constant.fz"}}}
seeds: [0, 1]
training:
  map: simple
  steps: 300
  checkpoint_every: 1
  config: {{random_steps: 60, learning_starts: 60, batch_size: 16, buffer_size: 2000,
            actor_hidden: [8], critic_hidden: [8], env_kwargs: {{episode_steps: 150}}}}
evaluation:
  tasks: 6
  num_envs: 6
  trajectories: 0
  drivers: []
  maps: {{simple: simple}}
trajectories_map: simple
"""


class InlineExecutor:
    """Runs each item at once in this process: what the driver packs is all that differs."""

    name = "inline"

    def __init__(self, workers: int):
        self.workers = workers

    def submit(self, fn, item) -> Future:
        future = Future()
        try:
            future.set_result(fn(item))
        except Exception as error:
            future.set_exception(error)
        return future

    def shutdown(self, cancel: bool = False) -> None:
        pass


pytestmark = pytest.mark.usefixtures("one_torch_thread")


def spec_of(tmp_path, text=TINY, **overrides):
    path = tmp_path / "tiny.yaml"
    path.write_text(text)
    return load(path, overrides=overrides or None)


def run(spec, out, workers):
    return driver.run_experiment(spec, out, InlineExecutor(workers), measure_cost=False, pictures=False)


def packs_of(out):
    return sorted(len(json.loads(p.read_text())["members"]) for p in (out / "populations").glob(f"*/{PACK_FILE}"))


def numbers(report):
    """results.json without wall times and the packing itself."""

    def strip(value):
        if isinstance(value, dict):
            return {
                k: strip(v)
                for k, v in value.items()
                if k not in ("wall_time_s", "work_s", "population", "source", "env_steps_per_s", "wall_time_per_task_s")
            }
        if isinstance(value, list):
            return [strip(v) for v in value]
        return value

    return strip(report)


def records(out, name):
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rundir.read_log(out / "train" / name)]


def test_packs_follow_workers_tasks_and_population_size(tmp_path):
    two_tasks = TINY.replace(
        "  constant: {", f"  goal: {{path: {RULEBOOKS / 'goal-constant.fz'}, task: goal}}\n  constant: {{"
    ).replace("seeds: [0, 1]", "seeds: [0, 1, 2]")
    spec = spec_of(tmp_path, two_tasks)
    trainings = list(make_plan(spec, tmp_path / "out").trainings)
    assert len(trainings) == 9
    packs = pack_trainings(trainings, tmp_path / "out", workers=2)
    # avoid (fuzzy, constant: 6) and goal (3) never share a population; at most ceil(9 / 2) each
    assert sorted(len(p.members) for p in packs) == [3, 3, 3]
    for p in packs:
        assert len({m.config["env_id"] for m in p.members}) == 1
    assert [len(p.members) for p in pack_trainings(trainings, tmp_path / "out", workers=1)] == [6, 3]
    capped = pack_trainings(trainings, tmp_path / "out", workers=1, population_size=4)
    assert sorted(len(p.members) for p in capped) == [3, 3, 3]  # 6 avoid agents as 3 + 3, not 4 + 2
    assert sorted(m.dir for p in capped for m in p.members) == sorted(t.dir for t in trainings)
    assert len({p.dir for p in capped}) == 3
    with pytest.raises(Exception, match="population_size"):
        spec_of(tmp_path, TINY.replace("  steps: 300", "  steps: 300\n  population_size: 0"))


def test_results_do_not_depend_on_the_packing(tmp_path):
    spec = spec_of(tmp_path)
    one = run(spec, tmp_path / "one", workers=1)  # one population of 4
    four = run(spec, tmp_path / "four", workers=4)  # four populations of 1
    assert packs_of(tmp_path / "one") == [4] and packs_of(tmp_path / "four") == [1, 1, 1, 1]
    assert {t["population"]["size"] for t in one["trainings"]} == {4}
    assert numbers(one) == numbers(four)
    rates = [c["success_rate"]["mean"] for c in one["cells"]]
    assert min(rates) < 1.0, rates  # some tasks fail: the numbers compared are not all trivial
    names = [f"{r}-seed{s}" for r in ("fuzzy", "constant") for s in (0, 1)]
    for name in names:
        assert len(records(tmp_path / "one", name)) >= 2
        assert records(tmp_path / "one", name) == records(tmp_path / "four", name), name
        a = checkpoint.load(tmp_path / "one" / "train" / name)["agent"]
        b = checkpoint.load(tmp_path / "four" / "train" / name)["agent"]
        for part in ("actor", "critic"):
            for key in a[part]:
                assert torch.equal(a[part][key], b[part][key]), (name, part, key)
    # the agents did learn different things: equal numbers are not equal nothings
    assert records(tmp_path / "one", "fuzzy-seed0") != records(tmp_path / "one", "constant-seed0")


def test_interrupted_population_resumes_and_finished_agents_are_reused(tmp_path, capfd):
    spec = spec_of(tmp_path)
    whole = run(spec, tmp_path / "whole", workers=1)
    out = tmp_path / "part"
    plan = make_plan(spec, out)
    first, rest = plan.trainings[0], list(plan.trainings[1:])
    # an earlier run: one agent finished alone; a population of the other three stopped at
    # step 170 (mid-episode: episodes last at most 150 steps), leaving a checkpoint and no markers
    runner.train_population_run(pack_trainings([first], out, workers=1)[0])
    (pack,) = pack_trainings(rest, out, workers=1)
    cut = tuple(replace(m, config={**m.config, "steps": 170}) for m in pack.members)
    runner.train_population_run(replace(pack, members=cut))
    for m in pack.members:
        (Path(m.dir) / runner.MARKER).unlink()
    stopped = store.load(Path(pack.dir))
    assert any(np.any(np.asarray(m["episodes_in_progress"]["length"]) > 0) for m in stopped["members"])
    finished = Path(first.dir) / "checkpoint.pt"
    before = finished.stat().st_mtime_ns

    capfd.readouterr()
    report = run(spec, out, workers=3)  # other workers: the stopped population is kept as it was
    err = capfd.readouterr().err
    assert "train fuzzy seed 0: reused" in err and "3 trainings as 1 population (3 agents)" in err
    assert finished.stat().st_mtime_ns == before  # never retrained
    by_agent = {(t["rulebook"], t["seed"]): t for t in report["trainings"]}
    assert all(by_agent[(m.rulebook, m.seed)]["resumed_from_episode"] for m in pack.members)
    assert numbers(report)["cells"] == numbers(whole)["cells"]
    for m in plan.trainings:
        name = Path(m.dir).name
        assert records(out, name) == records(tmp_path / "whole", name), name
        a, b = checkpoint.load(Path(m.dir)), checkpoint.load(tmp_path / "whole" / "train" / name)
        for part in ("actor", "critic"):
            for key in a["agent"][part]:
                assert torch.equal(a["agent"][part][key], b["agent"][part][key]), (name, part, key)


def test_a_corrupt_population_checkpoint_is_one_line_that_says_what_to_do(tmp_path):
    spec = spec_of(tmp_path)
    (pack,) = pack_trainings(list(make_plan(spec, tmp_path / "out").trainings), tmp_path / "out", workers=1)
    Path(pack.dir).mkdir(parents=True)
    (Path(pack.dir) / "population.pt").write_bytes(b"PK\x03\x04 cut short by a full disk")
    with pytest.raises(runner.RunFailed) as failed:
        runner.train_population_run(pack)
    message = str(failed.value)
    assert len(message.splitlines()) == 1 and "truncated or corrupt" in message
    assert f"delete {pack.dir} to train these agents again from the start" in message


def test_kill_9_of_the_experiment_then_rerun_resumes_the_population(tmp_path, capfd):
    """The whole process group killed (a closed terminal, an OOM kill) after a population
    checkpoint: the same command resumes it and ends with the uninterrupted numbers."""
    text = TINY.replace("steps: 300", "steps: 1500")
    spec = spec_of(tmp_path, text)
    whole = run(spec, tmp_path / "whole", workers=1)
    out = tmp_path / "killed"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    argv = [sys.executable, "-m", "agents.cli", "experiment", str(tmp_path / "tiny.yaml"), "--out", str(out)]
    process = subprocess.Popen([*argv, "--workers", "1"], env=env, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 120
    while not list(out.glob("populations/*/population.pt")) and time.monotonic() < deadline:
        assert process.poll() is None, "the experiment ended before its first checkpoint"
        time.sleep(0.05)
    time.sleep(0.5)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    assert not list(out.rglob(runner.MARKER)), "killed after its trainings finished: nothing was resumed"
    capfd.readouterr()
    report = run(spec, out, workers=1)
    assert "resumed from episode" in capfd.readouterr().err
    assert numbers(report)["cells"] == numbers(whole)["cells"]
    for m in make_plan(spec, out).trainings:
        name = Path(m.dir).name
        assert records(out, name) == records(tmp_path / "whole", name), name
