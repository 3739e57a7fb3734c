"""Evaluation during training (`eval_every`): the same episodes as without it, one entry per
multiple of eval_every, best.pt the actor of the best entry, and resume carrying the history on."""

from __future__ import annotations

import json

import numpy as np
import pytest
from paths import RULEBOOKS
from test_population_train import PAPER, assert_same_tensors, population, without_wall_time

from agents import checkpoint, rundir
from agents.envs import TASK_ENV_IDS
from agents.population import store
from agents.population.selection import BEST, LOG
from agents.probe import rollout, trained_agent

pytest.importorskip("sim")

pytestmark = pytest.mark.usefixtures("one_torch_thread")

CONSTANT = RULEBOOKS / "constant.fz"
MEMBERS = [(PAPER, 0), (CONSTANT, 1)]
EVAL = {"eval_every": 100, "eval_episodes": 3, "eval_seed": 7}


def history(run):
    return json.loads((run / LOG).read_text())


def test_evaluations_change_no_episode_and_come_at_every_multiple(tmp_path):
    plain = population(tmp_path / "plain", MEMBERS, 330)
    judged = population(tmp_path / "judged", MEMBERS, 330, **EVAL)
    for a, b in zip(plain, judged):
        assert len(a.records) >= 4 and without_wall_time(a.records) == without_wall_time(b.records)
    for rulebook, seed in MEMBERS:
        run = tmp_path / "judged" / f"{rulebook.stem}-seed{seed}"
        entries = history(run)["evaluations"]
        assert [e["step"] for e in entries] == [100, 200, 300]  # 330: no fourth multiple
        best = max(entries, key=lambda e: e["mean_return"])
        assert history(run)["best"] == best and [e["best"] for e in entries][0] is True
        assert all(0 <= e["success_rate"] <= 1 and e["return_stderr"] >= 0 for e in entries)
        assert not (tmp_path / "plain" / run.name / BEST).exists()


def test_best_pt_is_the_actor_that_earned_the_best_mean_return(tmp_path):
    population(tmp_path / "run", [(PAPER, 0)], 330, **EVAL)
    run = tmp_path / "run" / "paper-seed0"
    best = history(run)["best"]
    saved = checkpoint.load(run / BEST)
    assert saved["counters"]["global_step"] == best["step"]
    # the saved actor, driven again on the same tasks by probe's rollout (evaluate's actor code)
    env_kwargs = {**saved["config"]["env_kwargs"]}
    agent = trained_agent(run / BEST, "best")
    again = rollout([agent], TASK_ENV_IDS["avoid"], env_kwargs, EVAL["eval_episodes"], EVAL["eval_seed"])
    assert again["best"]["return"].mean() == pytest.approx(best["mean_return"], rel=1e-4)


def test_resume_goes_on_with_the_evaluations_made_before(tmp_path):
    population(tmp_path / "whole", MEMBERS, 330, **EVAL)
    population(tmp_path / "part", MEMBERS, 170, **EVAL)
    resumed = population(tmp_path / "part", MEMBERS, 330, resume=store.load(tmp_path / "part"), **EVAL)
    assert all(r.records for r in resumed)
    for rulebook, seed in MEMBERS:
        name = f"{rulebook.stem}-seed{seed}"
        whole, part = history(tmp_path / "whole" / name), history(tmp_path / "part" / name)
        assert whole == part and len(whole["evaluations"]) == 3
        a, b = checkpoint.load(tmp_path / "whole" / name / BEST), checkpoint.load(tmp_path / "part" / name / BEST)
        assert_same_tensors(a["agent"]["actor"], b["agent"]["actor"], name)
        assert without_wall_time(rundir.read_log(tmp_path / "whole" / name)) == without_wall_time(
            rundir.read_log(tmp_path / "part" / name)
        )


def test_a_population_shares_its_evaluation_schedule(tmp_path):
    from test_population_train import config

    from agents.envs import EnvError
    from agents.population.trainer import AgentSpec, train_population

    specs = []
    for i, every in enumerate((100, 200)):
        run = tmp_path / f"a{i}"
        run.mkdir()
        specs.append(AgentSpec(config(PAPER, i, 100, eval_every=every), run))
    with pytest.raises(EnvError, match="a population needs one eval_every for every agent"):
        train_population(specs, tmp_path, checkpoint_minutes=0)
    assert np.all([not (s.run_dir / BEST).exists() for s in specs])


def test_starting_over_with_force_removes_an_old_best(tmp_path):
    population(tmp_path / "run", [(PAPER, 0)], 120, **EVAL)
    run = tmp_path / "run" / "paper-seed0"
    (run / "notes.txt").write_text("mine")
    assert (run / BEST).exists() and (run / LOG).exists()
    rundir.prepare_new(run, force=True)  # what `fuzzynav train --out RUN --force` does first
    assert [p.name for p in run.iterdir()] == ["notes.txt"]  # a stale best.pt would pass for the new run's


def test_train_command_names_the_best_actor_and_evaluate_reads_it(tmp_path, capsys):
    from agents.cli import main

    out = tmp_path / "run"
    args = ["train", "--rulebook", str(PAPER), "--seed", "0", "--steps", "200", "--out", str(out), "--no-progress"]
    sets = ["--set", "eval_every=100", "--set", "eval_episodes=2", "--set", "env_kwargs={episode_steps: 60}"]
    assert main(args + sets) == 0
    printed = capsys.readouterr().out
    assert f"best actor {out / BEST}: step " in printed and "(2 evaluations)" in printed
    code = main(["evaluate", str(out / BEST), "--tasks", "2", "--trajectories", "0", "--out", str(tmp_path / "e")])
    assert code == 0 and (tmp_path / "e" / "evaluation.json").exists()
