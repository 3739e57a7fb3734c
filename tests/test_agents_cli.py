"""`fuzzynav train` / `fuzzynav evaluate` through the installed console script, as a user runs them."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import test_agents_fake_env as fake

TESTS = Path(__file__).resolve().parent
SCRIPT = Path(sys.executable).with_name("fuzzynav")
FAKE = f"test_agents_fake_env:{fake.ENV_ID}"
FAKE_WIDE = f"test_agents_fake_env:{fake.WIDE_ENV_ID}"
SMALL = [
    "--set",
    "actor_hidden=[32,32]",
    "--set",
    "critic_hidden=[32,32]",
    "--set",
    "batch_size=32",
    "--set",
    "random_steps=40",
    "--set",
    "learning_starts=40",
]


def fuzzynav(*args, check=None, **kwargs) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run(
        [str(SCRIPT), *map(str, args)], capture_output=True, text=True, env=env, timeout=300, **kwargs
    )
    if check is not None:
        assert done.returncode == check, done.stderr
    return done


class Done:
    def __init__(self, returncode, stdout, stderr):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


def in_process(capsys, *args, check=None) -> Done:
    """The same `main` in this process: for the many error paths, without paying torch's import."""
    from agents.cli import main

    capsys.readouterr()
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    if check is not None:
        assert code == check, err
    return Done(code, out, err)


def one_line_error(done: subprocess.CompletedProcess, *words: str) -> None:
    assert done.returncode == 1, done.stderr
    assert "Traceback" not in done.stderr
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("fuzzynav: error:"), done.stderr
    for word in words:
        assert word in lines[0], lines[0]


@pytest.fixture(scope="module")
def rulebook(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rulebooks") / "reward.fz"
    path.write_text("# a stand-in rulebook: the fake env only records its path\n")
    return path


@pytest.fixture(scope="module")
def trained(tmp_path_factory, rulebook) -> Path:
    run = tmp_path_factory.mktemp("runs") / "run"
    fuzzynav(
        "train",
        "--env",
        FAKE,
        "--rulebook",
        rulebook,
        "--map",
        "room",
        "--episodes",
        3,
        "--seed",
        1,
        "--out",
        run,
        *SMALL,
        check=0,
    )
    return run


def test_train_leaves_a_complete_run_directory(trained, rulebook):
    names = {p.name for p in trained.iterdir()}
    assert {"config.json", "rulebook.fz", "rulebook.sha256", "training.jsonl", "checkpoint.pt", "training.png"} <= names
    assert (trained / "rulebook.fz").read_text() == rulebook.read_text()
    records = [json.loads(line) for line in (trained / "training.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in records] == [1, 2, 3]
    for key in ("reward", "average_reward", "q0", "length", "success", "collision", "path_length"):
        assert all(key in r for r in records)
    config = json.loads((trained / "config.json").read_text())
    assert config["env_kwargs"] == {"map": "room", "rulebook": str(rulebook)} and config["seed"] == 1


def test_evaluate_prints_and_writes_the_papers_metrics(trained, tmp_path):
    out = tmp_path / "eval"
    done = fuzzynav(
        "evaluate",
        trained,
        "--maps",
        "room,hall",
        "--tasks",
        7,
        "--num-envs",
        3,
        "--seed",
        4,
        "--out",
        out,
        "--no-progress",
        check=0,
    )
    assert "success rate [95% CI]" in done.stdout and "| room |" in done.stdout
    report = json.loads((out / "evaluation.json").read_text())
    for name in ("room", "hall"):
        summary = report["maps"][name]
        assert summary["tasks"] == 7
        low, high = summary["success_rate_ci95"]
        assert 0 <= low <= summary["success_rate"] <= high <= 1
        assert {"collision_rate", "average_path_length_m", "average_execution_time_s", "wall_time_per_task_s"} <= set(
            summary
        )
        assert (out / f"trajectories-{name}.png").stat().st_size > 0
    assert (out / "evaluation.md").read_text() == done.stdout
    fuzzynav(
        "evaluate",
        trained,
        "--maps",
        "room",
        "--tasks",
        7,
        "--num-envs",
        2,
        "--seed",
        4,
        "--out",
        tmp_path / "again",
        "--no-progress",
        check=0,
    )
    first = report["maps"]["room"]
    second = json.loads((tmp_path / "again" / "evaluation.json").read_text())["maps"]["room"]
    # the task set depends on the seed only, not on how many sub-envs ran it (the float sums of
    # a batch of 2 and of 3 through the actor may differ in the last bits)
    assert first["successes"] == second["successes"]
    assert first["average_reward"] == pytest.approx(second["average_reward"], rel=1e-6)


def test_resume_continues_the_run(trained, tmp_path, capsys):
    import shutil

    run = tmp_path / "copy"
    shutil.copytree(trained, run)
    fuzzynav("train", "--resume", run, "--episodes", 2, "--no-progress", check=0)
    records = [json.loads(line) for line in (run / "training.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in records] == [1, 2, 3, 4, 5]
    finished = in_process(capsys, "train", "--resume", run)
    one_line_error(finished, "already finished")


def test_non_empty_out_needs_resume_or_force(trained, rulebook, tmp_path, capsys):
    run = tmp_path / "busy"
    run.mkdir()
    (run / "notes.txt").write_text("mine")
    one_line_error(in_process(capsys, "train", "--env", FAKE, "--out", run, "--episodes", 1), "not empty", "--force")
    in_process(
        capsys, "train", "--env", FAKE, "--out", run, "--episodes", 1, "--force", "--no-progress", *SMALL, check=0
    )
    assert (run / "notes.txt").read_text() == "mine"  # --force removes only run files


def test_corrupt_and_truncated_checkpoints_are_refused(trained, tmp_path, capsys):
    import shutil

    for damage in ("truncate", "flip"):
        run = tmp_path / damage
        shutil.copytree(trained, run)
        path = run / "checkpoint.pt"
        data = bytearray(path.read_bytes())
        if damage == "truncate":
            data = data[: len(data) // 2]
        else:
            middle = len(data) // 2
            data[middle : middle + 64] = bytes(b ^ 0xFF for b in data[middle : middle + 64])
        path.write_bytes(bytes(data))
        if damage == "truncate":  # once through the real script: no traceback reaches the user
            one_line_error(fuzzynav("evaluate", run, "--tasks", 2), "corrupt")
        one_line_error(in_process(capsys, "evaluate", run, "--tasks", 2), "corrupt")
        one_line_error(in_process(capsys, "train", "--resume", run, "--episodes", 1), "corrupt")


def test_rulebook_hash_mismatch_is_refused_unless_overridden(trained, tmp_path, rulebook, capsys):
    import shutil

    run = tmp_path / "edited"
    shutil.copytree(trained, run)
    (run / "rulebook.fz").write_text("# edited after training\n")
    one_line_error(in_process(capsys, "evaluate", run, "--tasks", 2), "sha256", "--rulebook")
    other = tmp_path / "other.fz"
    other.write_text("# another reward\n")
    done = in_process(capsys, "evaluate", run, "--tasks", 2, "--rulebook", other, "--no-progress", check=0)
    assert "differs from the rulebook" in done.stderr


def test_other_observation_size_is_refused(trained, capsys):
    one_line_error(in_process(capsys, "evaluate", trained, "--env", FAKE_WIDE, "--tasks", 2), "size 7", "9")


def test_bad_options_are_one_line_errors(tmp_path, capsys):
    one_line_error(
        in_process(capsys, "train", "--env", FAKE, "--out", tmp_path / "x", "--set", "actor_lrr=1"), "actor_lrr"
    )
    one_line_error(in_process(capsys, "train", "--env", "NoSuchEnv-v0", "--out", tmp_path / "y"), "NoSuchEnv")
    one_line_error(in_process(capsys, "evaluate", tmp_path / "nothing"), "no checkpoint")
    config = tmp_path / "c.yaml"
    config.write_text("gamma: [1, 2\n")
    one_line_error(in_process(capsys, "train", "--env", FAKE, "--out", tmp_path / "z", "--config", config), "c.yaml")


def test_config_file_sets_fields(tmp_path, capsys):
    config = tmp_path / "c.yaml"
    config.write_text("actor_hidden: [8]\ncritic_hidden: [8]\nbatch_size: 16\nrandom_steps: 20\nlearning_starts: 20\n")
    run = tmp_path / "cfg"
    in_process(
        capsys, "train", "--env", FAKE, "--config", config, "--episodes", 1, "--out", run, "--no-progress", check=0
    )
    saved = json.loads((run / "config.json").read_text())
    assert saved["actor_hidden"] == [8] and saved["batch_size"] == 16


def test_ctrl_c_saves_a_checkpoint_and_exits_130(tmp_path):
    run = tmp_path / "interrupted"
    env = {**os.environ, "PYTHONPATH": str(TESTS)}
    process = subprocess.Popen(
        [str(SCRIPT), "train", "--env", FAKE, "--episodes", "100000", "--out", str(run), *SMALL],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    log = run / "training.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (log.exists() and log.read_text().count("\n") >= 2):
        time.sleep(0.1)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr and "checkpoint saved" in stderr and f"--resume {run}" in stderr
    done = fuzzynav("train", "--resume", run, "--episodes", 1, "--no-progress", check=0)
    assert "start over" in done.stderr  # the interrupted episode restarts


def test_end_to_end_on_fuzzynav(tmp_path):
    rulebook = Path(__file__).resolve().parents[1] / "rulebooks" / "paper.fz"
    run = tmp_path / "nav"
    short = ["--set", "env_kwargs={episode_steps: 60}"]  # 6 s episodes keep the test short
    done = fuzzynav(
        "train",
        "--rulebook",
        rulebook,
        "--map",
        "simple",
        "--task",
        "avoid",
        "--steps",
        250,
        "--seed",
        0,
        "--out",
        run,
        "--preset",
        "matlab",
        "--no-progress",
        *short,
        check=0,
    )
    assert "stopped on steps" in done.stdout
    config = json.loads((run / "config.json").read_text())
    assert config["env_kwargs"] == {"map": "simple", "rulebook": str(rulebook), "episode_steps": 60}
    records = [json.loads(line) for line in (run / "training.jsonl").read_text().splitlines()]
    assert records and all(r["path_length"] is not None and r["success"] is not None for r in records)
    fuzzynav("evaluate", run, "--maps", "simple,complex", "--tasks", 6, "--num-envs", 3, "--no-progress", check=0)
    report = json.loads((run / "evaluation.json").read_text())["maps"]
    assert report["simple"]["tasks"] == report["complex"]["tasks"] == 6
    assert (run / "trajectories-simple.png").exists() and (run / "training.png").exists()
    quiet = tmp_path / "quiet"  # the same agent under a noiseless lidar
    evaluate = ("evaluate", run, "--maps", "simple", "--tasks", 6, "--num-envs", 3, "--no-progress", "--out", quiet)
    fuzzynav(*evaluate, "--env-arg", "lidar_noise=0", check=0)
    written = json.loads((quiet / "evaluation.json").read_text())
    assert written["env_args"] == {"lidar_noise": 0} and written["maps"]["simple"]["tasks"] == 6
    assert written["maps"]["simple"] != report["simple"]  # the noise reached the env
    one_line_error(fuzzynav(*evaluate, "--env-arg", "lidar_nois=0", "--force"), "did you mean 'lidar_noise'?")
    one_line_error(fuzzynav(*evaluate, "--env-arg", "map=office", "--force"), "give the map as --maps")


def test_resume_with_another_rulebook_keeps_that_one(trained, tmp_path, capsys):
    import shutil

    run = tmp_path / "switch"
    shutil.copytree(trained, run)
    other = tmp_path / "other.yaml"
    other.write_text("# another reward, another format\n")
    done = in_process(capsys, "train", "--resume", run, "--rulebook", other, "--episodes", 1, "--no-progress", check=0)
    assert "differs from the rulebook" in done.stderr
    assert sorted(p.name for p in run.glob("rulebook.*")) == ["rulebook.sha256", "rulebook.yaml"]
    in_process(capsys, "train", "--resume", run, "--episodes", 1, "--no-progress", check=0)  # hash matches now


def test_a_run_whose_env_cannot_be_made_names_the_fix_and_leaves_nothing_behind(tmp_path, capsys):
    typo = ["--set", "env_kwargs={lidar_nois: 0}"]
    for out, more in [(tmp_path / "one", []), (tmp_path / "population", ["--seeds", "0,1"])]:
        done = in_process(capsys, "train", "--steps", 10, "--out", out, *typo, *more)
        one_line_error(done, "fuzzynav/Avoid-v0 takes no argument 'lidar_nois'; did you mean 'lidar_noise'?")
        assert not out.exists()  # the same command, mended, runs without --force
    one_line_error(in_process(capsys, "train", "--steps", 10, "--map", "nowhere.yaml", "--out", out), "nowhere.yaml")
    assert not out.exists()
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    one_line_error(in_process(capsys, "train", "--steps", 10, "--out", mine, "--force", *typo), "lidar_nois")
    assert [p.name for p in mine.iterdir()] == ["notes.txt"]  # only what the failed start wrote went
