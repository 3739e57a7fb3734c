"""Reference drivers in experiments: planned per (task, map), run on the agents' own tasks,
reused when finished, and shown as rows of the results table. No training here."""

import pytest
from paths import REPO, RULEBOOKS

from agents.experiment import driver, results
from agents.experiment.plan import driver_runs, make_plan
from agents.experiment.reference import drive_one
from agents.experiment.runner import RunFailed
from agents.experiment.spec import SpecError, load

TWO_TASKS = f"""\
name: two-tasks
rulebooks:
  paper: {{path: {RULEBOOKS / "paper.fz"}}}
  goal: {{path: {RULEBOOKS / "goal-constant.fz"}, task: goal}}
seeds: [0]
training: {{map: simple, steps: 100}}
evaluation:
  tasks: 6
  drivers: [reflex, goal-seek, stop]
  maps: {{simple: simple, random: "random:3"}}
"""


def spec_of(tmp_path, text=TWO_TASKS):
    path = tmp_path / "two.yaml"
    path.write_text(text)
    return load(path)


def test_a_rulebook_trains_on_its_own_task(tmp_path):
    plan = make_plan(spec_of(tmp_path), tmp_path / "out")
    assert {t.rulebook: t.config["env_id"] for t in plan.trainings} == {
        "paper": "sim:fuzzynav/Avoid-v0",
        "goal": "sim:fuzzynav/Goal-v0",
    }


def test_drivers_are_planned_per_task_and_map_with_the_drivers_that_fit(tmp_path):
    runs = driver_runs(spec_of(tmp_path), tmp_path / "out")
    assert [(r.task, r.map_name, r.drivers, r.rulebook) for r in runs] == [
        ("avoid", "simple", ("reflex", "stop"), "paper"),
        ("avoid", "random", ("reflex", "stop"), "paper"),
        ("goal", "simple", ("reflex", "goal-seek", "stop"), "goal"),
        ("goal", "random", ("reflex", "goal-seek", "stop"), "goal"),
    ]
    assert len({r.fingerprint for r in runs}) == 4 and all(r.tasks == 6 and r.task_seed == 12345 for r in runs)
    again = driver_runs(spec_of(tmp_path, TWO_TASKS.replace("tasks: 6", "tasks: 7")), tmp_path / "out")
    assert not {r.fingerprint for r in runs} & {r.fingerprint for r in again}  # a changed task set is another run


def test_drivers_see_the_env_the_trainings_see(tmp_path, monkeypatch):
    plain = driver_runs(spec_of(tmp_path), tmp_path / "out")
    assert all(r.env_kwargs == () for r in plain)
    logged = TWO_TASKS.replace("steps: 100}", "steps: 100, config: {env_kwargs: {lidar_scaling: log}}}")
    runs = driver_runs(spec_of(tmp_path, logged), tmp_path / "out")
    assert all(r.env_kwargs == (("lidar_scaling", "log"),) for r in runs)
    assert not {r.fingerprint for r in plain} & {r.fingerprint for r in runs}
    seen = {}

    def rollout(contenders, env_id, kwargs, episodes, seed):  # what the drivers are given
        seen.update(kwargs=kwargs, lidar=contenders[0].policy.lidar)
        raise RuntimeError("stop here")

    monkeypatch.setattr("agents.probe.rollout", rollout)
    with pytest.raises(RunFailed, match="stop here"):
        drive_one(runs[0])
    assert seen["kwargs"]["lidar_scaling"] == "log" and seen["lidar"].scaling == "log"


def test_unknown_driver_is_one_located_error(tmp_path):
    with pytest.raises(SpecError, match=r"two.yaml:\d+: evaluation.drivers.*no driver 'reflexx'"):
        spec_of(tmp_path, TWO_TASKS.replace("[reflex, goal-seek", "[reflexx, goal-seek"))


def test_driver_run_is_reused_and_becomes_table_rows(tmp_path, capfd):
    spec = spec_of(tmp_path)
    runs = driver_runs(spec, tmp_path / "out")
    done = [drive_one(r) for r in (runs[0], runs[2])]
    assert set(done[1]["drivers"]) == {"reflex", "goal-seek", "stop"}
    assert done[1]["drivers"]["stop"]["success_rate"] == 0  # standing still never reaches a goal
    assert drive_one(runs[0])["reused"] is True
    cells = results.driver_cells(spec, done)
    labels = [(c["rulebook"], c["map"]) for c in cells]
    assert labels == [
        ("reflex driver (avoid)", "simple"),
        ("stop driver (avoid)", "simple"),
        ("reflex driver (goal)", "simple"),
        ("goal-seek driver (goal)", "simple"),
        ("stop driver (goal)", "simple"),
    ]
    table = results.markdown(spec, cells, [], None, 1.0)
    assert "| goal-seek driver (goal) | simple |" in table and "scripted reference drivers" in table


def test_variants_experiment_loads_and_every_reward_fits_its_task():
    for profile in ("default", "quick", "tasks-1k"):
        spec = load(REPO / "experiments" / "variants.yaml", profile)
        tasks = {n: spec.task_of(n) for n in spec.rulebooks}
        assert tasks == {
            "paper": "avoid",
            "turn-cost": "avoid",
            "clearance": "avoid",
            "open-ahead": "avoid",
            "constant": "avoid",
            "goal-fuzzy": "goal",
            "goal-constant": "goal",
        }
    driver.check_inputs(spec)  # every rulebook compiles into its task's env, every map loads


def test_log_lidar_experiment_differs_between_profiles_only_in_the_scaling():
    specs = {p: load(REPO / "experiments" / "log-lidar.yaml", p) for p in ("default", "linear", "quick")}
    plans = {p: make_plan(s, REPO / "runs" / "unused") for p, s in specs.items()}
    log, linear = (plans[p].trainings[0].config for p in ("default", "linear"))
    assert log["env_kwargs"]["lidar_scaling"] == "log" and linear["env_kwargs"]["lidar_scaling"] == "linear"
    same = {k: v for k, v in log.items() if k != "env_kwargs"}
    assert same == {k: v for k, v in linear.items() if k != "env_kwargs"} and same["eval_every"] == 10000
    assert {e.checkpoint for p in plans.values() for e in p.evaluations} == {"best"}
    drivers = driver_runs(specs["default"], REPO / "runs" / "unused")
    assert drivers[0].drivers[0] == "potential field" and dict(drivers[0].env_kwargs) == {"lidar_scaling": "log"}
    driver.check_inputs(specs["quick"])


def test_evaluating_the_best_actor_needs_evaluations_during_training(tmp_path):
    best = TWO_TASKS.replace("  tasks: 6\n", "  tasks: 6\n  checkpoint: best\n")
    with pytest.raises(SpecError, match=r"two.yaml:\d+: evaluation.checkpoint: best needs evaluations during training"):
        spec_of(tmp_path, best)
    spec = spec_of(tmp_path, best.replace("steps: 100}", "steps: 100, config: {eval_every: 50}}"))
    last = make_plan(spec_of(tmp_path), tmp_path / "out").evaluations
    chosen = make_plan(spec, tmp_path / "out").evaluations
    assert {e.checkpoint for e in last} == {"last"} and {e.checkpoint for e in chosen} == {"best"}
    assert not {e.fingerprint for e in last} & {e.fingerprint for e in chosen}
