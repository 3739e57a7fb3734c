"""`fuzzynav experiment` end to end on a tiny budget: every cell written, finished runs reused,
Ray giving the same numbers as local processes (an interrupted population resuming exactly,
and the packing not changing any number: tests/test_experiment_packing.py)."""

import json
import os
import subprocess
import sys

import pytest
import torch
from paths import REPO, RULEBOOKS

from agents.experiment import driver, runner
from agents.experiment.executors import LocalExecutor
from agents.experiment.spec import load

TINY = f"""\
name: tiny
rulebooks:
  fuzzy: {{path: {RULEBOOKS / "paper.fz"}, paper: {{success_rate: 0.71, path_length_m: 35, execution_time_s: 120}}}}
  constant: {{path: {RULEBOOKS / "constant.fz"}, paper: {{success_rate: 0.39}}}}
seeds: [0, 1]
training:
  map: simple
  episodes: 2
  checkpoint_every: 1
  config: {{random_steps: 100, learning_starts: 100, batch_size: 16, buffer_size: 3000,
            actor_hidden: [8], critic_hidden: [8]}}
evaluation:
  tasks: 8
  num_envs: 8
  trajectories: 2
  maps: {{simple: simple, random: "random:3"}}
trajectories_map: simple
"""


def tiny_spec(tmp_path, text=TINY):
    path = tmp_path / "tiny.yaml"
    path.write_text(text)
    return load(path)


def actor_parameters(out):
    """Every trained actor's parameters, by run directory name."""
    params = {}
    for run in sorted((out / "train").iterdir()):
        data = torch.load(run / "checkpoint.pt", weights_only=True)
        params[run.name] = data["agent"]["actor"]
    return params


def cells(out):
    report = json.loads((out / "results.json").read_text())
    return [
        {
            k: c[k]
            for k in ("rulebook", "map", "seeds", "success_rate", "average_path_length_m", "average_execution_time_s")
        }
        for c in report["cells"]
    ]


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("experiment")
    spec = tiny_spec(tmp)
    out = tmp / "out"
    driver.run_experiment(spec, out, LocalExecutor(2))
    return spec, out


def test_results_have_every_cell_and_the_pictures(local_run):
    spec, out = local_run
    report = json.loads((out / "results.json").read_text())
    assert [(c["rulebook"], c["map"]) for c in report["cells"]] == [
        ("fuzzy", "simple"),
        ("fuzzy", "random"),
        ("constant", "simple"),
        ("constant", "random"),
        ("reflex driver", "simple"),  # the reference to beat, on the same tasks
        ("reflex driver", "random"),
    ]
    for c in report["cells"][4:]:
        assert c["seeds"] == [] and c["tasks_per_seed"] == 8 and c["driver"] == "reflex"
        assert 0 <= c["success_rate"]["mean"] <= 1 and c["success_rate"]["ci95"] is None
    # the reflex driver drove the evaluation's own tasks: its episodes are the probe's from that seed
    from agents.probe import probe

    reference = probe(RULEBOOKS / "paper.fz", "simple", episodes=8, seed=spec.evaluation.seed, drivers=["reflex"])
    assert report["cells"][4]["success_rate"]["mean"] == reference.standings[0].success_rate
    for c in report["cells"][:4]:
        assert c["seeds"] == [0, 1] and c["tasks_per_seed"] == 8
        sr = c["success_rate"]
        assert sr["n"] == 2 and 0 <= sr["mean"] <= 1 and sr["ci95"][0] <= sr["mean"] <= sr["ci95"][1]
    assert report["cells"][0]["success_rate"]["paper"] == 0.71
    assert len(report["evaluations"]) == 8 and len(report["trainings"]) == 4
    assert set(report["reward_cost"]) == {"fuzzy", "constant"}
    assert all(v["kernel_us_per_call"] > 0 and v["env_step_us"] > 0 for v in report["reward_cost"].values())
    work = report["work_s"]  # what the runs recorded: all of it even where a resume reused them
    assert work["training_s"] > 0 and work["evaluations_s"] > 0 and work["drivers_s"] > 0
    assert f"{sum(work.values()):.0f} s in all" in (out / "results.md").read_text()

    table = (out / "results.md").read_text()
    for rulebook in ("fuzzy", "constant"):
        for m in ("simple", "random"):
            assert f"| {rulebook} | {m} |" in table
    assert "| reflex driver | simple |" in table
    assert "0.71" in table and "reward share of a step" in table
    for picture in ("training-curves.png", "success-rate.png", "trajectories-simple-fuzzy.png"):
        assert (out / picture).stat().st_size > 1000


def test_restart_reuses_every_finished_run(local_run, capfd):
    spec, out = local_run
    markers = sorted(out.rglob(runner.MARKER))
    assert len(markers) == 4 + 8 + 2  # trainings, evaluations, reference drivers per map
    before = {p: p.stat().st_mtime_ns for p in markers + sorted(out.rglob("checkpoint.pt"))}
    first = cells(out)
    driver.run_experiment(spec, out, LocalExecutor(2), measure_cost=False)
    assert {p: p.stat().st_mtime_ns for p in before} == before  # nothing retrained or re-evaluated
    lines = [line for line in capfd.readouterr().err.splitlines() if "] " in line]
    assert len(lines) == 14 and all("reused" in line for line in lines)
    assert cells(out) == first


def test_a_different_experiment_in_the_same_directory_is_refused(local_run, tmp_path):
    spec, out = local_run
    other = tiny_spec(tmp_path, TINY.replace("tasks: 8", "tasks: 9"))
    with pytest.raises(driver.ExperimentFailed, match="different experiment"):
        driver.run_experiment(other, out, LocalExecutor(2), measure_cost=False, pictures=False)


def test_ray_executor_gives_the_local_results(local_run, tmp_path):
    ray = pytest.importorskip("ray")
    from agents.experiment.executors import RayExecutor

    spec, out = local_run
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        driver.run_experiment(spec, tmp_path / "ray", RayExecutor(), measure_cost=False, pictures=False)
    finally:
        ray.shutdown()
    assert cells(tmp_path / "ray") == cells(out)
    local, distributed = actor_parameters(out), actor_parameters(tmp_path / "ray")
    assert local.keys() == distributed.keys()
    for run in local:
        for key in local[run]:
            assert torch.equal(local[run][key], distributed[run][key]), (run, key)


def test_cli_errors_are_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(TINY.replace("episodes: 2", "episodes: zero"))
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    for argv, expected in (
        ([str(bad), "--out", str(tmp_path / "o")], "bad.yaml:8: training.episodes"),
        ([str(tmp_path / "none.yaml"), "--out", str(tmp_path / "o")], "cannot read experiment file"),
        (
            [str(REPO / "experiments" / "paper.yaml"), "--out", str(tmp_path / "o"), "--address", "x:1"],
            "--address is for --executor ray",
        ),
    ):
        done = subprocess.run(
            [sys.executable, "-m", "agents.cli", "experiment", *argv], capture_output=True, text=True, env=env
        )
        assert done.returncode == 1, done.stderr
        # one error line; a warning line may precede it (paper.yaml's optional willow map is
        # absent from a clone without ../shared, and saying so is right), nothing else
        lines = done.stderr.splitlines()
        errors = [line for line in lines if line.startswith("fuzzynav experiment: error: ")]
        assert len(errors) == 1 and expected in errors[0], done.stderr
        assert all(line in errors or line.startswith("fuzzynav experiment: warning: ") for line in lines), done.stderr


def test_work_seconds_count_a_population_once_and_every_evaluation():
    from agents.experiment.results import work_seconds

    pop = {"dir": "/runs/x/populations/abc", "size": 2}
    trainings = [
        {"rulebook": "a", "seed": 0, "wall_time_s": 100.0, "population": pop},
        {"rulebook": "a", "seed": 1, "wall_time_s": 100.0, "population": pop},  # the same population's time
        {"rulebook": "b", "seed": 0, "wall_time_s": 30.0},
    ]
    evaluations = [{"wall_time_s": 2.0}, {"wall_time_s": 3.0, "reused": True}]
    assert work_seconds(trainings, evaluations, [{"wall_time_s": 1.5}]) == {
        "training_s": 130.0,
        "evaluations_s": 5.0,
        "drivers_s": 1.5,
    }
