"""The population trainer in-process on fuzzynav: independence, exact resume, rewards per rulebook."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
import torch
from paths import RULEBOOKS
from test_single_run import assert_close_tree

from agents import checkpoint, rundir
from agents.config import apply_overrides, preset
from agents.population import store
from agents.population.trainer import AgentSpec, train_population
from agents.train import train

pytest.importorskip("sim")


pytestmark = pytest.mark.usefixtures("one_torch_thread")


SHORT = {"map": "simple", "episode_steps": 60}  # 6 s episodes: several per agent in a short run


def config(rulebook, seed, steps, **changes):
    kwargs = {**SHORT, "rulebook": str(rulebook)}
    base = dict(env_id="sim:fuzzynav/Avoid-v0", env_kwargs=kwargs, seed=seed, steps=steps, episodes=None)
    return apply_overrides(preset("matlab"), {**base, "checkpoint_every": 0, **changes})


def population(out, members, steps, resume=None, **changes):
    specs = []
    for rulebook, seed in members:
        run = out / f"{rulebook.stem}-seed{seed}"
        run.mkdir(parents=True, exist_ok=True)
        specs.append(AgentSpec(config(rulebook, seed, steps, **changes), run))
    return train_population(specs, out, resume=resume, checkpoint_minutes=0)


def without_wall_time(records):
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in records]


def assert_same_tensors(a, b, path=""):
    if isinstance(a, torch.Tensor):
        assert torch.equal(a, b), path
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for key in a:
            assert_same_tensors(a[key], b[key], f"{path}/{key}")
    elif isinstance(a, (list, tuple)):
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same_tensors(x, y, f"{path}[{i}]")


PAPER, CONSTANT = RULEBOOKS / "paper.fz", RULEBOOKS / "constant.fz"


FLOATS = ("reward", "q0", "path_length", "average_reward")


def test_an_agent_alone_follows_the_same_agent_in_a_population_of_six(tmp_path):
    """Everything an agent draws, steps and counts is its own, so alone and among five others it
    lives the same episodes. Not quite bit for bit: MKL's batched sgemm (K > 1) sums some of the
    update's small products (e.g. the action path's weight gradient, [2 x 128] @ [128 x 25]) in
    another order than its sgemm for a batch of one, so an Adam step now and then rounds one ulp
    apart. Bounded here after more than 2 000 updates: the same episodes, step for step, and
    every float within 1e-5 (measured: rewards 2e-6 apart, weights 5e-7)."""
    steps = 2300
    alone = population(tmp_path / "alone", [(PAPER, 0)], steps)[0]
    six = [(CONSTANT, 1), (PAPER, 2), (PAPER, 0), (CONSTANT, 0), (PAPER, 1), (CONSTANT, 2)]
    together = population(tmp_path / "six", six, steps)
    first, second = without_wall_time(alone.records), without_wall_time(together[2].records)
    assert len(first) >= 30 and len(first) == len(second)
    for x, y in zip(first, second):
        assert {k: v for k, v in x.items() if k not in FLOATS} == {k: v for k, v in y.items() if k not in FLOATS}
        assert [x[k] for k in FLOATS] == pytest.approx([y[k] for k in FLOATS], rel=1e-5, abs=1e-5)
    a = checkpoint.load(tmp_path / "alone" / "paper-seed0")
    b = checkpoint.load(tmp_path / "six" / "paper-seed0")
    assert a["counters"]["updates"] > 2000
    assert_close_tree(a["agent"], b["agent"], 1e-5, "agent")
    assert a["counters"] == b["counters"] and a["rng"]["sampling"] == b["rng"]["sampling"]
    assert not torch.equal(
        a["agent"]["actor"]["net.0.weight"],
        checkpoint.load(tmp_path / "six" / "paper-seed1")["agent"]["actor"]["net.0.weight"],
    )


def test_a_population_of_one_is_the_single_run(tmp_path):
    """`agents.train.train` (a single `fuzzynav train`, its files straight in its run directory)
    is the population of one: the same episodes and checkpoint, bit for bit (the same K, so the same sums)."""
    steps = 300
    ours = population(tmp_path / "pop", [(PAPER, 0)], steps)[0]
    run = tmp_path / "single"
    run.mkdir()
    theirs = train(config(PAPER, 0, steps), run)
    assert len(ours.records) >= 4 and without_wall_time(ours.records) == without_wall_time(theirs.records)
    assert rundir.read_log(run) == theirs.records
    a, b = checkpoint.load(tmp_path / "pop" / "paper-seed0"), checkpoint.load(run)
    assert a["counters"] == b["counters"] and a["counters"]["updates"] > 100
    for key in ("agent", "buffer", "noise"):
        assert_same_tensors(a[key], b[key], key)
    assert b["env"] is not None and not (run / store.FILENAME).exists()  # one file: the robots in it


def test_resume_of_a_population_is_exact_mid_episode(tmp_path):
    members = [(PAPER, 0), (CONSTANT, 0), (PAPER, 1)]
    population(tmp_path / "whole", members, 330)
    population(tmp_path / "part", members, 170)  # stops mid-episode: 170 is no multiple of 60
    data = store.load(tmp_path / "part")
    assert data["env"] is not None and any(
        np.any(np.asarray(m["episodes_in_progress"]["length"]) > 0) for m in data["members"]
    )
    resumed = population(tmp_path / "part", members, 330, resume=data)
    assert all(r.records for r in resumed)
    for rulebook, seed in members:
        name = f"{rulebook.stem}-seed{seed}"
        assert without_wall_time(rundir.read_log(tmp_path / "whole" / name)) == without_wall_time(
            rundir.read_log(tmp_path / "part" / name)
        )
        a, b = checkpoint.load(tmp_path / "whole" / name), checkpoint.load(tmp_path / "part" / name)
        assert_same_tensors(a["agent"], b["agent"], name)
        assert_same_tensors(a["buffer"], b["buffer"], name)
        assert a["counters"] == b["counters"]


def test_each_agent_is_rewarded_by_its_own_rulebook(tmp_path):
    """Two rulebooks one table cell apart, the same seed, random actions throughout (so both
    robots drive the same path): the reward streams differ, each as its rulebook alone gives it."""
    variant = tmp_path / "variant.fz"
    text = PAPER.read_text()
    assert "    NR   M  |  P   P" in text
    variant.write_text(text.replace("    NR   M  |  P   P", "    NR   M  |  VG  P", 1))
    warm = dict(random_steps=10_000, learning_starts=10_000)
    pair = population(tmp_path / "pair", [(PAPER, 0), (variant, 0)], 300, **warm)
    alone = population(tmp_path / "alone", [(variant, 0)], 300, **warm)
    assert [r["length"] for r in pair[0].records] == [r["length"] for r in pair[1].records]  # the same path
    rewards = [
        checkpoint.load(tmp_path / "pair" / name)["buffer"]["rewards"] for name in ("paper-seed0", "variant-seed0")
    ]
    assert not torch.equal(rewards[0], rewards[1])
    assert torch.equal(rewards[1], checkpoint.load(tmp_path / "alone" / "variant-seed0")["buffer"]["rewards"])
    assert without_wall_time(pair[1].records) == without_wall_time(alone[0].records)


def test_an_agent_finished_early_keeps_its_final_state(tmp_path):
    """One agent's budget ends first; the others go on; its run directory and the population file
    hold it as it was at its finish."""
    out = tmp_path / "mixed"
    specs = []
    for seed, steps in ((0, 120), (1, 240)):
        run = out / f"paper-seed{seed}"
        run.mkdir(parents=True)
        specs.append(AgentSpec(config(PAPER, seed, steps), run))
    results = train_population(specs, out, checkpoint_minutes=0)
    assert [r.counters.global_step for r in results] == [120, 240]
    data = store.load(out)
    assert [m["counters"]["global_step"] for m in data["members"]] == [120, 240]
    alone = tmp_path / "alone"
    shutil.rmtree(alone, ignore_errors=True)
    population(alone, [(PAPER, 0)], 120)
    assert_same_tensors(checkpoint.load(out / "paper-seed0")["agent"], checkpoint.load(alone / "paper-seed0")["agent"])
