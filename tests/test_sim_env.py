"""Single envs: gymnasium and SB3 env checkers, seeding, episode rules, info contract, rendering."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from test_sim_support import TURTLEBOT, WILLOW, FakeKernel, needs_shared_maps

import sim
from sim.core import SIGNALS

IDS = sim.ENV_IDS


def make(env_id="fuzzynav/Avoid-v0", **kw):
    kw.setdefault("map", "simple")
    kw.setdefault("rulebook", FakeKernel())
    return gym.make(env_id, **kw)


RULEBOOKS = ["fake", "default"]  # the default is the compiled paper.fz: a broken compiler fails here


@pytest.mark.parametrize("rulebook", RULEBOOKS)
@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_env_checker_passes_without_warnings(env_id, rulebook):
    env = make(env_id, render_mode="rgb_array", rulebook=FakeKernel() if rulebook == "fake" else None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id", IDS)
def test_stable_baselines3_env_checker_passes(env_id):
    sb3 = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3.check_env(make(env_id).unwrapped, warn=True)
    assert [str(w.message) for w in caught] == []


def test_make_works_in_a_fresh_process():
    # Gymnasium 1.x dropped plugin entry points: "sim:" makes gymnasium import us first.
    code = (
        "import gymnasium as gym; from test_sim_support import FakeKernel; "
        "e = gym.make('sim:fuzzynav/Avoid-v0', map='office', rulebook=FakeKernel()); "
        "print(e.reset(seed=0)[0].shape)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=__file__.rsplit("/", 1)[0])
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "(7,)"


def rollout(env, seed, steps=150):
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    trace = [obs]
    for _ in range(steps):
        obs, reward, term, trunc, info = env.step(env.action_space.sample())
        trace.append(np.concatenate([obs, [reward, term, trunc], info["pose"]]))
        if term or trunc:
            obs, info = env.reset()
            trace.append(obs)
    return np.concatenate(trace)


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_rollout_different_seed_different(env_id):
    a, b, c = (rollout(make(env_id), s) for s in (3, 3, 4))
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_info_contract_and_signals():
    env = make(rulebook=FakeKernel())
    obs, info = env.reset(seed=1)
    assert set(info) == {"pose", "path_length", "elapsed_time", "collision", "success", "signals"}
    assert set(info["signals"]) == set(SIGNALS)
    assert info["path_length"] == 0.0 and info["elapsed_time"] == 0.0
    total = 0.0
    for t in range(1, 21):
        a = np.array([1.0, -0.5], dtype=np.float32)
        obs, reward, term, trunc, info = env.step(a)
        total += 0.3 * 0.1
        s = info["signals"]
        assert s["linear_speed"] == pytest.approx(0.3) and s["angular_speed"] == pytest.approx(-0.15)
        assert info["path_length"] == pytest.approx(total) and info["elapsed_time"] == pytest.approx(0.1 * t)
        assert isinstance(info["pose"], np.ndarray) and info["pose"].shape == (3,)
        readings = (obs + 1) * 12.0 / 2
        assert s["obstacle_distance"] == pytest.approx(readings.min(), abs=1e-5)
        assert s["front_distance"] == pytest.approx(readings[3], abs=1e-5)
        assert reward == pytest.approx(0.015 * s["obstacle_distance"] ** 2 + 2 * 0.3**2 - 0.3 * 0.15**2)
        if term:
            break


def test_start_pose_is_free_with_clearance():
    env = make(map="complex").unwrapped
    for seed in range(30):
        obs, info = env.reset(seed=seed)
        x, y, _ = info["pose"]
        assert not env.core.grid.is_occupied(x, y)
        assert env.core.lidar.ranges(info["pose"][None]).min() >= 0.5


def test_collision_ends_the_episode_and_is_a_failure():
    env = make(map="simple")
    env.reset(seed=0)
    for _ in range(1000):
        obs, reward, term, trunc, info = env.step(np.array([1.0, 0.0], dtype=np.float32))  # straight on
        if term:
            break
    assert term and info["collision"] and not info["success"] and info["signals"]["collision"] == 1.0
    assert info["signals"]["obstacle_distance"] <= 0.25


def test_avoid_success_at_the_time_limit():
    env = make(episode_steps=25)
    env.reset(seed=2)
    for _ in range(25):
        obs, reward, term, trunc, info = env.step(np.array([-1.0, 0.0], dtype=np.float32))  # stand still
    assert trunc and not term and info["success"] and info["elapsed_time"] == pytest.approx(2.5)


def test_goal_success_within_tolerance():
    env = make("fuzzynav/Goal-v0", goal_tolerance=50.0)  # any pose is "at" the goal
    obs, info = env.reset(seed=0)
    assert obs.shape == (9,)
    obs, reward, term, trunc, info = env.step(np.zeros(2, dtype=np.float32))
    assert term and info["success"] and not info["collision"]
    assert info["signals"]["goal_distance"] <= 50.0


def _two_sealed_rooms():
    occ = np.zeros((20, 30), dtype=bool)
    occ[0], occ[-1], occ[:, 0], occ[:, -1] = True, True, True, True
    occ[:, 12] = True  # a wall with no door: rooms of 11 x 18 and 17 x 18 cells
    return sim.OccupancyGrid(occ, 1.0, (0.0, 0.0), "two sealed rooms")


@pytest.mark.parametrize(
    "grid, min_rooms",
    [(_two_sealed_rooms(), 2), pytest.param(str(WILLOW), 1, marks=needs_shared_maps)],
    ids=["two-rooms", "willow"],
)
def test_goals_lie_in_the_start_component(grid, min_rooms):
    env = make("fuzzynav/Goal-v0", map=grid).unwrapped
    g = env.core.grid
    labels = g.free_components
    rooms = set()
    for seed in range(40):
        obs, info = env.reset(seed=seed)
        start = g.world_to_cell(*info["pose"][:2])
        goal = g.world_to_cell(*env.core.goal[0])
        assert labels[start] >= 0 and labels[start] == labels[goal]
        assert not env.core.grid.is_occupied(*env.core.goal[0])
        rooms.add(int(labels[start]))
    assert len(rooms) >= min_rooms  # starts still cover every room that has room to drive


def test_goals_never_behind_a_gap_the_robot_cannot_pass():
    # two rooms at 0.1 m cells joined by a 0.3 m door: a point robot fits, a robot that
    # collides at 0.25 m from a wall does not, so a goal must stay in the start's room
    occ = np.zeros((40, 81), dtype=bool)
    occ[0], occ[-1], occ[:, 0], occ[:, -1] = True, True, True, True
    occ[:, 40] = True
    occ[18:21, 40] = False  # the door: 3 cells
    grid = sim.OccupancyGrid(occ, 0.1, (0.0, 0.0), "two rooms, narrow door")
    assert grid.free_components[5, 5] == grid.free_components[5, 75]  # one free region for a point
    env = make("fuzzynav/Goal-v0", map=grid).unwrapped
    sides = set()
    for seed in range(30):
        obs, info = env.reset(seed=seed)
        start_x, goal_x = info["pose"][0], env.core.goal[0][0]
        assert (start_x < 4.0) == (goal_x < 4.0)
        sides.add(start_x < 4.0)
    assert sides == {True, False}


def test_goal_signals_and_progress():
    env = make("fuzzynav/Goal-v0", map="office").unwrapped
    obs, info = env.reset(seed=5)
    goal = env.core.goal[0]
    obs, r, term, trunc, info = env.step(np.array([0.0, 0.0], dtype=np.float32))
    x, y, th = info["pose"]
    s = info["signals"]
    assert s["goal_distance"] == pytest.approx(np.hypot(*(goal - (x, y))))
    bearing = np.arctan2(goal[1] - y, goal[0] - x) - th
    assert s["goal_bearing"] == pytest.approx(np.arctan2(np.sin(bearing), np.cos(bearing)))
    assert obs[-1] == pytest.approx(s["goal_bearing"] / np.pi, abs=1e-6)
    before = s["goal_distance"]
    obs, r, term, trunc, info = env.step(np.array([0.0, 0.0], dtype=np.float32))
    assert info["signals"]["progress"] == pytest.approx(before - info["signals"]["goal_distance"])


def test_lidar_parameters_and_body_radius():
    env = make(lidar_beams=5, lidar_fov=np.pi, lidar_range=6.0, lidar_noise=0.0, body_radius=0.3)
    obs, info = env.reset(seed=0)
    assert obs.shape == (5,) and env.observation_space.shape == (5,)
    np.testing.assert_allclose(env.unwrapped.core.lidar.angles, np.linspace(-np.pi / 2, np.pi / 2, 5))
    np.testing.assert_allclose((obs + 1) * 3.0, env.unwrapped.core.lidar.ranges(info["pose"][None])[0], atol=1e-5)


def test_log_lidar_scaling_spreads_the_near_ranges_and_is_the_same_in_single_and_vector_envs():
    single = make(lidar_scaling="log", lidar_range=8.0)
    vector = gym.make_vec(
        "fuzzynav/Avoid-v0",
        num_envs=3,
        vectorization_mode="vector_entry_point",
        rulebook=FakeKernel(),
        lidar_scaling="log",
        lidar_range=8.0,
    )
    obs, _ = single.reset(seed=5)
    vobs, _ = vector.reset(seed=5)
    for _ in range(20):  # step_one's float path and the batched step give the same observation
        np.testing.assert_array_equal(obs, vobs[0])
        r = np.clip(single.unwrapped.core.readings[0], 0.25, 8.0)
        np.testing.assert_allclose(obs, 2 * np.log(r / 0.25) / np.log(8.0 / 0.25) - 1, atol=1e-6)
        assert single.observation_space.contains(obs)
        obs, *_ = single.step(np.array([1.0, 0.3], dtype=np.float32))
        vobs, *_ = vector.step(np.tile([1.0, 0.3], (3, 1)).astype(np.float32))
    # 0.5 m and 1 m are 0.36 apart on the log scale, 0.08 on the linear one
    log, linear = sim.lidar.LidarConfig(scaling="log"), sim.lidar.LidarConfig()
    assert np.diff(log.observe(np.array([0.5, 1.0])))[0] == pytest.approx(0.358, abs=1e-3)
    assert np.diff(linear.observe(np.array([0.5, 1.0])))[0] == pytest.approx(1 / 12)


def test_bad_lidar_scaling_is_refused_with_the_choices():
    with pytest.raises(ValueError, match="lidar scaling must be one of linear, log, got 'lg'"):
        make(lidar_scaling="lg")
    with pytest.raises(ValueError, match="log lidar scaling needs a max_range above 0.25 m"):
        make(lidar_scaling="log", lidar_range=0.2)


def test_unknown_signal_is_rejected_at_make_time():
    with pytest.raises(sim.RewardBindingError, match="Available signals: linear_speed"):
        make(rulebook=FakeKernel(signals=("linear_speed", "battery_level")))


def test_rgb_array_render():
    env = make(render_mode="rgb_array", map="office")
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.action_space.sample())
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert len(np.unique(img.reshape(-1, 3), axis=0)) >= 4  # map, robot, beams, hits
    plain = make()
    plain.reset(seed=0)
    assert plain.render() is None


@needs_shared_maps
def test_runs_on_a_real_map_file():
    env = make(map=str(TURTLEBOT))
    obs, info = env.reset(seed=0)
    for _ in range(20):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs)
