"""`fuzzynav train` for one agent is the population trainer with K = 1, writing straight into --out:
the same agent trained alone and inside a population of 3 gives the same episodes and checkpoint
(to the last bits of one float sum); a kill -9 mid-episode then `--resume` gives the uninterrupted run; a run stopped
before its first checkpoint says how to start again."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from paths import RULEBOOKS
from test_agents_train import assert_same_tree

from agents import checkpoint
from agents.cli import main

pytest.importorskip("sim")

SCRIPT = Path(sys.executable).with_name("fuzzynav")
SHORT = ["--set", "env_kwargs={episode_steps: 40}", "--no-progress"]  # 4 s episodes
PAPER = RULEBOOKS / "paper.fz"


@pytest.fixture(autouse=True)
def one_thread():
    """`main` sets torch's thread count for the process, as the script does: put it back."""
    previous = torch.get_num_threads()
    yield
    torch.set_num_threads(previous)


def train_args(out: Path, steps: int, *extra) -> list[str]:
    return [
        "train",
        "--rulebook",
        str(PAPER),
        "--map",
        "simple",
        "--task",
        "avoid",
        "--steps",
        str(steps),
        "--out",
        str(out),
        *SHORT,
        *extra,
    ]


def records(run: Path) -> list[dict]:
    lines = (run / "training.jsonl").read_text().splitlines()
    return [{k: v for k, v in json.loads(line).items() if k != "wall_time_s"} for line in lines]


def assert_same_agent(a: dict, b: dict) -> None:
    """Everything the agent owns: networks, optimisers, buffer, noise, its generators, counters."""
    for key in ("agent", "buffer", "noise", "counters", "reward_window", "slot_episode"):
        assert_same_tree(a[key], b[key], key)
    assert a["rng"]["actions"] == b["rng"]["actions"] and a["rng"]["sampling"] == b["rng"]["sampling"]


def assert_close_tree(a, b, atol: float, path: str = "") -> None:
    if isinstance(a, torch.Tensor):
        assert a.shape == b.shape and a.dtype == b.dtype, path
        torch.testing.assert_close(a, b, atol=atol, rtol=0, msg=path)
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for key in a:
            assert_close_tree(a[key], b[key], atol, f"{path}/{key}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            assert_close_tree(x, y, atol, f"{path}[{i}]")
    elif isinstance(a, float):
        assert a == pytest.approx(b, rel=atol, abs=atol), path
    else:
        assert a == b, path


def test_one_agent_alone_follows_the_same_agent_in_a_population_of_three(tmp_path):
    """The same loop, seeds, generators and rulebook: the one difference left is in the last bits.
    MKL's batched sgemm (K > 1) sums the action path's weight gradient [2 x 128] @ [128 x 25] in
    another order than its sgemm for one agent (`torch.bmm` with a batch of 1), so now and then an
    Adam step rounds one ulp apart (`agents/population/networks.py` `_layer_grads`, not this
    trainer; tests/test_population_train.py's population of six happens to stay bitwise equal)."""
    single, population = tmp_path / "single", tmp_path / "population"
    assert main(train_args(single, 330, "--seed", "1")) == 0
    assert main(train_args(population, 330, "--seeds", "0,1,2")) == 0
    member = population / "paper-seed1"
    # the single run's layout: its files straight in --out, no population file, no member folder
    names = {p.name for p in single.iterdir()}
    assert {"config.json", "training.jsonl", "checkpoint.pt", "rulebook.fz", "rulebook.sha256"} <= names
    assert "population.pt" not in names and not [p for p in single.iterdir() if p.is_dir()]
    assert json.loads((single / "config.json").read_text()) == json.loads((member / "config.json").read_text())
    alone, together = records(single), records(member)
    assert len(alone) >= 7 and len(alone) == len(together)
    for x, y in zip(alone, together):
        floats = ("reward", "q0", "path_length", "average_reward")
        assert {k: v for k, v in x.items() if k not in floats} == {k: v for k, v in y.items() if k not in floats}
        assert [x[k] for k in floats] == pytest.approx([y[k] for k in floats], rel=1e-6, abs=1e-6)
    a, b = checkpoint.load(single), checkpoint.load(member)
    assert a["counters"]["updates"] > 150
    for key in ("counters", "noise", "reward_window", "slot_episode", "config"):
        assert_close_tree(a[key], b[key], 1e-6, key)
    assert a["rng"]["actions"] == b["rng"]["actions"] and a["rng"]["sampling"] == b["rng"]["sampling"]
    assert_close_tree(a["agent"], b["agent"], 1e-5, "agent")
    assert_close_tree(a["buffer"], b["buffer"], 1e-5, "buffer")
    assert not torch.equal(  # and the population's other agents are other agents
        b["agent"]["actor"]["net.0.weight"],
        checkpoint.load(population / "paper-seed0")["agent"]["actor"]["net.0.weight"],
    )


def stop_mid_run(out: Path, sig: signal.Signals, *options: str) -> subprocess.Popen:
    """`fuzzynav train` in its own process, sent `sig` once it has a checkpoint and 3 episodes."""
    process = subprocess.Popen(
        [str(SCRIPT), *train_args(out, 400, *options)], stderr=subprocess.PIPE, text=True, env=dict(os.environ)
    )
    deadline = time.monotonic() + 240
    log = out / "training.jsonl"
    while time.monotonic() < deadline and not (
        (out / "checkpoint.pt").exists() and log.exists() and log.read_text().count("\n") >= 3
    ):
        assert process.poll() is None, process.stderr.read()
        time.sleep(0.05)
    process.send_signal(sig)
    process.wait(timeout=120)
    return process


def resume_equals_whole(stopped: Path, whole: Path) -> None:
    data = checkpoint.load(stopped)
    assert data["counters"]["global_step"] < 400  # stopped mid-run
    done = subprocess.run(
        [str(SCRIPT), "train", "--resume", str(stopped), "--no-progress"], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert data["exact"] and "start over" not in done.stderr  # the robot's state came back with it
    assert records(stopped) == records(whole)
    assert_same_agent(checkpoint.load(stopped), checkpoint.load(whole))
    # wall time goes on from the checkpoint's: the resumed run's total includes the first process
    walls = [json.loads(line)["wall_time_s"] for line in (stopped / "training.jsonl").read_text().splitlines()]
    assert walls == sorted(walls) and data["wall_time_s"] > 0
    assert checkpoint.load(stopped)["wall_time_s"] > data["wall_time_s"]


def test_kill_9_then_resume_gives_the_uninterrupted_run(tmp_path):
    """Checkpoints every few hundredths of a second land mid-episode as a rule; the resume goes on there."""
    often = ["--set", "checkpoint_every=0", "--checkpoint-minutes", "0.001"]
    assert main(train_args(tmp_path / "whole", 400, *often)) == 0
    process = stop_mid_run(tmp_path / "killed", signal.SIGKILL, *often)
    assert process.returncode == -signal.SIGKILL
    resume_equals_whole(tmp_path / "killed", tmp_path / "whole")


def test_ctrl_c_then_resume_gives_the_uninterrupted_run(tmp_path):
    every = ["--set", "checkpoint_every=1"]
    assert main(train_args(tmp_path / "whole", 400, *every)) == 0
    process = stop_mid_run(tmp_path / "stopped", signal.SIGINT, *every)
    stderr = process.stderr.read()
    assert process.returncode == 130 and "checkpoint saved" in stderr and "Traceback" not in stderr, stderr
    resume_equals_whole(tmp_path / "stopped", tmp_path / "whole")


def test_resume_before_the_first_checkpoint_says_how_to_start_again(tmp_path, capsys):
    run = tmp_path / "early"
    assert main(train_args(run, 60, "--set", "checkpoint_every=0")) == 0
    (run / "checkpoint.pt").unlink()  # as a kill before the first checkpoint leaves it
    capsys.readouterr()
    assert main(["train", "--resume", str(run), "--steps", "10"]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "no checkpoint yet" in err and f"--out {run} --force" in err
