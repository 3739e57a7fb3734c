"""`fuzzynav probe`: the reference drivers ranked by a rulebook's reward, as a user runs it."""

from __future__ import annotations

import json

import numpy as np
import pytest
from paths import RULEBOOKS
from test_sim_support import WILLOW, needs_shared_maps

from agents.cli import main
from agents.probe import Contender, Standing, probe, rollout, warnings_for

PAPER = RULEBOOKS / "paper.fz"
AVOID = "sim:fuzzynav/Avoid-v0"


def run_cli(capsys, *args) -> tuple[int, str, str]:
    capsys.readouterr()
    code = main(["probe", *map(str, args)])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def paper_on_simple():
    """Every Avoid driver, 100 episodes each, from the default starts: 600 robots in one env."""
    return {s.name: s for s in probe(PAPER, "simple", "avoid", episodes=100).standings}


def test_paper_reward_reflex_survives_more_often_than_either_circle(paper_on_simple):
    reflex = paper_on_simple["reflex"]
    for circle in ("circle left", "circle right"):
        assert reflex.success_rate > paper_on_simple[circle].success_rate + 0.1, circle
    assert reflex.mean_return > paper_on_simple["circle left"].mean_return  # the issue: 241 / 231 vs 199 / 215


def test_paper_reward_pays_circling_left_clearly_more_than_right(paper_on_simple):
    """Table 1's asymmetry: at VF and top speed a full left turn (L) earns A, a right turn (H) VE."""
    left, right = paper_on_simple["circle left"], paper_on_simple["circle right"]
    assert left.mean_return - right.mean_return > 3 * np.hypot(left.return_stderr, right.return_stderr)
    assert left.return_per_step > right.return_per_step + 0.05


def test_ranking_and_rates_are_consistent(paper_on_simple):
    stop = paper_on_simple["stop"]
    assert stop.path_length_m == 0 and stop.success_rate > 0.9  # standing still rarely collides (lidar noise)
    for s in paper_on_simple.values():
        assert s.episodes == 100
        assert 0 <= s.success_rate <= 1 and abs(s.success_rate + s.collision_rate - 1) < 1e-9  # Avoid: one or other
        assert 0 < s.time_s <= 100 and s.path_length_m <= 0.3 * s.time_s + 1e-9


def test_every_driver_drives_the_same_starts_whatever_its_neighbours():
    """A contender's block of robots sees the same episodes in any company and order."""
    from agents.drivers import make_driver

    stop, reflex = (Contender(n, "x", make_driver(n)) for n in ("stop", "reflex"))
    kwargs = {"map": "simple", "rulebook": str(PAPER)}
    together = rollout([stop, reflex], AVOID, kwargs, 12, seed=5)
    alone = rollout([reflex], AVOID, kwargs, 12, seed=5)
    swapped = rollout([reflex, stop], AVOID, kwargs, 12, seed=5)
    for key in ("return", "steps", "path_length", "success"):
        np.testing.assert_array_equal(together["reflex"][key], alone["reflex"][key])
        np.testing.assert_array_equal(together["stop"][key], swapped["stop"][key])


def test_json_has_the_table_fields_per_driver(capsys):
    code, out, err = run_cli(
        capsys, PAPER, "--episodes", 8, "--driver", "reflex", "--driver", "stop", "--format", "json"
    )
    assert code == 0, err
    data = json.loads(out)
    assert (data["map"], data["task"], data["episodes"], data["success_name"]) == ("simple", "avoid", 8, "survival")
    assert [s["name"] for s in data["standings"]] == ["reflex", "stop"]  # ranked by return
    fields = {
        "name",
        "kind",
        "episodes",
        "mean_return",
        "return_stderr",
        "return_per_step",
        "success_rate",
        "collision_rate",
        "path_length_m",
        "time_s",
    }
    assert all(set(s) == fields for s in data["standings"])
    assert data["warnings"] == [] and data["wall_time_s"] > 0 and data["cpu_time_s"] > 0


def test_warning_when_a_degenerate_driver_outearns_a_traveling_one(tmp_path, capsys):
    lazy = tmp_path / "lazy.fz"  # pays for standing still
    lazy.write_text(
        "rulebook lazy\nsystem mamdani\ninput linear_speed [0, 0.3]\noutput reward [0, 1] = 1 - 3 * linear_speed\n"
    )
    code, out, err = run_cli(capsys, lazy, "--episodes", 6, "--driver", "reflex", "--driver", "stop")
    assert code == 0, err
    assert out.splitlines()[3].split()[:2] == ["1", "stop"]
    assert "warning: degenerate driver 'stop' (standing still) earns more than traveling reflex" in err


def test_warnings_name_what_is_wrong():
    def row(name, kind, ret):
        return Standing(name, kind, 10, ret, 1.0, ret / 1000, 0.5, 0.5, 10.0, 50.0)

    fine = [row("reflex", "traveling", 200), row("circle left", "degenerate", 150), row("agent a", "agent", 250)]
    assert warnings_for(fine) == []
    bad = [row("circle left", "degenerate", 150), row("wall-follow", "traveling", 100), row("agent a", "agent", 120)]
    (circling, agent) = warnings_for(bad)
    assert "'circle left' (circling in place) earns more than traveling wall-follow (100.0)" in circling
    assert "agent a earns less than the scripted driver 'circle left': 120.0 vs 150.0" in agent
    assert "this reward pays for not going anywhere" in circling


def test_a_degenerate_driver_that_outlasts_a_better_paid_traveler_is_blamed_on_the_crashes():
    """Willow Garage's case: standing still earns more than the reflex driver, which the reward
    pays three times as much a step but which crashes after 20 s."""
    stop = Standing("stop", "degenerate", 10, 93.8, 1.0, 0.094, 0.9, 0.1, 0.0, 99.0)
    reflex = Standing("reflex", "traveling", 10, 50.3, 1.0, 0.28, 0.03, 0.97, 5.9, 18.0)
    (warning,) = warnings_for([stop, reflex])
    assert warning == (
        "degenerate driver 'stop' (standing still) earns more than traveling reflex (50.3, 0.280 a step, 18 s): "
        "93.8 (0.094 a step, 99 s) only by lasting longer; the reward pays them more a step, but on this map "
        "they crash first"
    )


def test_trained_agent_beside_the_drivers(tmp_path, capsys):
    run = tmp_path / "tiny"
    small = ["--set", "actor_hidden=[16,16]", "--set", "critic_hidden=[16,16]", "--set", "batch_size=16"]
    small += ["--set", "random_steps=50", "--set", "learning_starts=50"]
    assert main(["train", "--rulebook", str(PAPER), "--steps", "150", "--out", str(run), "--no-progress", *small]) == 0
    code, out, err = run_cli(capsys, PAPER, "--episodes", 6, "--driver", "reflex", "--agent", run, "--format", "json")
    assert code == 0, err
    rows = {s["name"]: s for s in json.loads(out)["standings"]}
    assert rows["agent tiny"]["kind"] == "agent" and rows["agent tiny"]["episodes"] == 6
    assert rows["agent tiny"]["mean_return"] < rows["reflex"]["mean_return"]  # 150 steps of training, seeded
    assert "warning: trained agent tiny earns less than the scripted driver 'reflex'" in err


def test_an_agent_is_probed_on_the_env_it_was_trained_on(tmp_path, capsys, monkeypatch):
    small = ["--set", "actor_hidden=[8]", "--set", "critic_hidden=[8]", "--set", "batch_size=8", "--no-progress"]
    runs = {}
    for scaling in ("log", "linear"):
        runs[scaling] = tmp_path / scaling
        env = f"env_kwargs={{lidar_scaling: {scaling}, episode_steps: 30}}"
        argv = ["train", "--rulebook", str(PAPER), "--steps", "40", "--out", str(runs[scaling]), "--set", env]
        assert main([*argv, *small]) == 0
    seen = {}

    def rollout(contenders, env_id, kwargs, episodes, seed):
        seen.update(kwargs=kwargs, lidar=contenders[0].policy.lidar.scaling)
        return {
            c.name: {k: np.zeros(episodes) for k in ("return", "steps", "success", "collision", "path_length", "time")}
            for c in contenders
        }

    monkeypatch.setattr("agents.probe.rollout", rollout)
    probe(PAPER, "simple", episodes=2, agents=[runs["log"]], drivers=["reflex"])
    assert seen["kwargs"]["lidar_scaling"] == "log" and seen["kwargs"]["episode_steps"] == 30 and seen["lidar"] == "log"
    code, _, err = run_cli(capsys, PAPER, "--episodes", 2, "--agent", runs["log"], "--agent", runs["linear"])
    assert (
        code == 1 and "agent linear was trained with lidar_scaling='linear', agent log has lidar_scaling='log'" in err
    )


def test_chart_is_written_and_never_overwritten_unasked(tmp_path, capsys):
    pytest.importorskip("matplotlib", reason="the chart needs matplotlib (pip install 'fuzzyc[plot]')")
    chart = tmp_path / "probe.png"
    code, _, err = run_cli(capsys, PAPER, "--episodes", 4, "--driver", "stop", "-o", chart)
    assert code == 0, err
    assert chart.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    code, _, err = run_cli(capsys, PAPER, "--episodes", 4, "--driver", "stop", "-o", chart)
    assert code == 1 and "exists; pass --force" in err
    code, _, err = run_cli(capsys, PAPER, "--episodes", 4, "--driver", "stop", "-o", chart, "--force")
    assert code == 0, err


def test_bad_input_is_one_clear_error(tmp_path, capsys):
    broken = tmp_path / "broken.fz"
    broken.write_text("rulebook b\ninput x [0, 1]\n    A: triangle(0, 0.5)\noutput reward [0, 1] = x\n")
    code, out, err = run_cli(capsys, broken, "--episodes", 2)
    assert code == 1 and out == "" and "broken.fz:3:" in err and "Traceback" not in err
    code, _, err = run_cli(capsys, PAPER, "--episodes", 0)
    assert code == 1 and err.strip() == "fuzzynav probe: error: --episodes must be >= 1"
    code, _, err = run_cli(capsys, PAPER, "--map", "nowhere.yaml", "--episodes", 2)
    assert code == 1 and err.startswith("fuzzynav probe: error:") and len(err.strip().splitlines()) == 1
    code, _, err = run_cli(capsys, PAPER, "--driver", "stop", "--driver", "Stop")
    assert code == 1 and err.strip() == "fuzzynav probe: error: a driver or agent is named twice: stop, stop"
    code, _, err = run_cli(capsys, PAPER, "--driver", "goal-seek")
    assert code == 1 and "needs the goal task's observations (--task goal)" in err
    code, _, err = run_cli(capsys, tmp_path / "missing.fz", "--episodes", 2)
    assert code == 1 and "missing.fz" in err and "Traceback" not in err


DEGENERATE = ("circle left", "circle right", "stop")


def travelers_clearly_above_degenerates(rulebook: str) -> dict:
    """The variant's probe on simple: every traveling driver's mean return above every circling
    and stopping one's by more than three standard errors of the difference, and no warning.
    Returns the standings by driver name."""
    result = probe(RULEBOOKS / rulebook, "simple", "avoid", episodes=100)
    rows = {s.name: s for s in result.standings}
    assert result.warnings == []
    for traveler in ("reflex", "wall-follow"):
        t = rows[traveler]
        for degenerate in DEGENERATE:
            d = rows[degenerate]
            assert t.mean_return - d.mean_return > 3 * np.hypot(t.return_stderr, d.return_stderr), (
                traveler,
                degenerate,
            )
    return rows


def test_turn_cost_variant_ranks_traveling_drivers_clearly_above_circling_and_stopping():
    rows = travelers_clearly_above_degenerates("paper-turn-cost.fz")
    for traveler in ("reflex", "wall-follow"):
        for degenerate in DEGENERATE:  # per step too: what a discounting learner sees
            assert rows[traveler].return_per_step > rows[degenerate].return_per_step, (traveler, degenerate)


@pytest.mark.parametrize("name", ["paper-clearance.fz", "paper-open-ahead.fz"])
def test_crash_priced_variants_rank_traveling_drivers_clearly_above_circling_and_stopping(name):
    rows = travelers_clearly_above_degenerates(name)
    # per step, the wall follower clearly; the reflex driver only just beats circling left (0.216
    # against 0.213, open-ahead 0.346 against 0.338: the clearance cost takes from it where its
    # side beams pass walls under 1 m)
    assert all(rows["wall-follow"].return_per_step > rows[d].return_per_step + 0.01 for d in ("circle left", "stop"))
    assert rows["reflex"].return_per_step > rows["circle left"].return_per_step


@pytest.mark.parametrize("name", ["goal-fuzzy.fz", "goal-constant.fz"])
def test_goal_rewards_rank_the_goal_seeker_first(name):
    result = probe(RULEBOOKS / name, "simple", "goal", episodes=60)
    first, *others = result.standings
    assert first.name == "goal-seek" and first.success_rate > 0.3
    assert all(first.mean_return > s.mean_return + 3 * np.hypot(first.return_stderr, s.return_stderr) for s in others)
    assert result.warnings == []
    kinds = {s.name: s.kind for s in result.standings}
    assert kinds["reflex"] == kinds["wall-follow"] == "wandering"  # blind to the goal
    stop = next(s for s in others if s.name == "stop")
    assert abs(stop.mean_return) < 15  # a step that changes nothing earns (about) nothing


def test_potential_field_survives_the_simple_map_and_outearns_every_other_driver_there(paper_on_simple):
    """Keeping away from walls beats waiting for one ahead: on simple the reflex and wall-follow
    drivers die of the lidar noise near walls (75 % and 92 % of 200 starts survive); the
    potential field survives every start and earns the paper's reward faster than any."""
    rows = paper_on_simple
    field = rows["potential field"]
    assert max(rows.values(), key=lambda s: s.mean_return) is field
    assert field.success_rate >= 0.95 and field.success_rate >= rows["stop"].success_rate
    for other in ("reflex", "wall-follow"):
        assert field.success_rate > rows[other].success_rate
        margin = 3 * np.hypot(field.return_stderr, rows[other].return_stderr)
        assert field.mean_return - rows[other].mean_return > margin


def test_env_arguments_reach_the_env_and_are_named_in_the_table_and_the_json(capsys):
    code, out, err = run_cli(capsys, PAPER, "--episodes", 6, "--driver", "stop", "--env-arg", "lidar_noise=0")
    assert code == 0, err
    assert out.splitlines()[0].startswith(f"{PAPER} on simple (avoid, lidar_noise=0): 6 episodes")
    assert " 100.0% " in out.splitlines()[3]  # no noise, no collision for a robot standing still
    code, out, err = run_cli(
        capsys, PAPER, "--episodes", 3, "--driver", "stop", "--env-arg", "lidar-scaling=log", "--format", "json"
    )
    assert code == 0, err
    assert json.loads(out)["env"] == {"lidar_scaling": "log"}
    noisy = probe(PAPER, "simple", "avoid", episodes=40, drivers=["reflex"]).standings[0]
    quiet = probe(PAPER, "simple", "avoid", episodes=40, drivers=["reflex"], env_kwargs={"lidar_noise": 0.0})
    assert quiet.env == {"lidar_noise": 0.0} and quiet.standings[0].success_rate > noisy.success_rate + 0.05


def test_bad_env_arguments_are_one_clear_error(capsys):
    for arg, message in [
        ("lidar_noise", "--env-arg needs KEY=VALUE, got 'lidar_noise'"),
        ("map=office", "--env-arg map=...: give the map as --map"),
        ("rulebook=x.fz", "--env-arg rulebook=...: give the rulebook as RULEBOOK"),
    ]:
        code, _, err = run_cli(capsys, PAPER, "--env-arg", arg)
        assert code == 1 and err.strip() == f"fuzzynav probe: error: {message}"
    code, _, err = run_cli(capsys, PAPER, "--episodes", 2, "--env-arg", "lidar_scaling=lg")
    assert code == 1 and "lidar scaling must be one of linear, log, got 'lg'" in err and "Traceback" not in err
    code, _, err = run_cli(capsys, PAPER, "--episodes", 2, "--env-arg", "lidar_nois=0")
    assert code == 1 and len(err.strip().splitlines()) == 1
    assert "takes no argument 'lidar_nois'; did you mean 'lidar_noise'?" in err


@needs_shared_maps
def test_on_willow_garage_every_driver_that_travels_survives_less_than_standing_still():
    """What 90 % survival on the real Willow Garage map asks for (docs/results.md): under the env's
    lidar noise standing still is the safest driver there, the more a driver travels the less it
    survives, and without the noise the potential field survives as often as it does on simple."""
    rows = {s.name: s for s in probe(PAPER, str(WILLOW), "avoid", episodes=150, drivers=DRIVEN).standings}
    stop, cautious, field = rows["stop"], rows["cautious"], rows["potential field"]
    assert stop.success_rate > cautious.success_rate > field.success_rate + 0.1
    assert stop.path_length_m == 0 < cautious.path_length_m < field.path_length_m
    quiet = probe(PAPER, str(WILLOW), "avoid", episodes=150, drivers=DRIVEN, env_kwargs={"lidar_noise": 0.0})
    rows = {s.name: s for s in quiet.standings}
    assert rows["stop"].success_rate == 1 and rows["potential field"].success_rate > field.success_rate + 0.15


DRIVEN = ["stop", "cautious", "potential field"]
