"""Scripted reference drivers: what each does with a scan, vectorised over the batch, deterministic."""

import numpy as np
import pytest

from agents.drivers import DRIVERS, LEFT, RIGHT, Lidar, driver_names, make_driver, resolve

LIDAR = Lidar()  # 7 beams over 135 degrees, 12 m: the env's defaults


def scan(*ranges_m, goal=None) -> np.ndarray:
    """One observation from readings in metres (right to left), as the env scales them."""
    obs = [2 * r / LIDAR.max_range - 1 for r in ranges_m]
    if goal is not None:  # (distance m, bearing rad)
        obs += [2 * min(goal[0], LIDAR.max_range) / LIDAR.max_range - 1, goal[1] / np.pi]
    return np.array([obs], dtype=np.float32)


def many_scans(n=257, goal=False, seed=3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    obs = rng.uniform(-1, 1, size=(n, 9 if goal else 7)).astype(np.float32)
    return obs


@pytest.mark.parametrize("name", [n for n in DRIVERS if n != "random"])
def test_a_batch_is_its_rows_one_by_one_and_the_same_twice(name):
    driver = make_driver(name)
    obs = many_scans(goal=True)  # goal-seek reads the two goal entries; the others ignore them
    batch = driver(obs)
    assert batch.shape == (len(obs), 2) and batch.dtype == np.float32
    assert np.all(np.abs(batch) <= 1)
    rows = np.concatenate([driver(obs[i : i + 1]) for i in range(len(obs))])
    np.testing.assert_array_equal(batch, rows)
    np.testing.assert_array_equal(driver(obs), batch)


def test_random_driver_is_seeded():
    obs = many_scans()
    a, b, c = (make_driver("random", seed=s) for s in (7, 7, 8))
    first = a(obs)
    np.testing.assert_array_equal(first, b(obs))
    assert not np.array_equal(first, c(obs))
    assert not np.array_equal(first, a(obs))  # a fresh draw each step
    assert first.min() < -0.9 and first.max() > 0.9


def test_constant_drivers():
    obs = many_scans(5)
    np.testing.assert_array_equal(make_driver("stop")(obs), [[-1, 0]] * 5)  # v = 0
    np.testing.assert_array_equal(make_driver("circle left")(obs), [[1, LEFT]] * 5)
    np.testing.assert_array_equal(make_driver("circle right")(obs), [[1, RIGHT]] * 5)


def test_reflex_goes_straight_until_something_is_close_ahead_then_turns_to_the_open_side():
    reflex = make_driver("reflex")
    np.testing.assert_array_equal(reflex(scan(3, 3, 2, 1.6, 2, 3, 3)), [[1, 0]])
    # 1.4 m straight ahead: left (last beams) more open -> full turn left
    np.testing.assert_array_equal(reflex(scan(1, 1, 2, 1.4, 2, 5, 5)), [[1, LEFT]])
    np.testing.assert_array_equal(reflex(scan(5, 5, 2, 1.4, 2, 1, 1)), [[1, RIGHT]])
    # a front beam is any within 30 degrees: the one at +22.5 degrees counts, the one at 45 does not
    np.testing.assert_array_equal(reflex(scan(5, 5, 5, 5, 1.2, 5, 5)), [[1, RIGHT]])  # away from it
    np.testing.assert_array_equal(reflex(scan(5, 5, 5, 5, 5, 1.2, 5)), [[1, 0]])


def test_wall_follow_keeps_the_right_wall_at_its_distance():
    follow = make_driver("wall-follow")
    lateral = np.sin(np.deg2rad(67.5))
    at = follow.wall_distance / lateral  # the right-most beam's reading with the wall exactly there
    v, w = follow(scan(at, 10, 10, 10, 10, 10, 10))[0]
    assert v == 1 and abs(w) < 1e-6
    assert follow(scan(0.8 * at, 10, 10, 10, 10, 10, 10))[0, 1] > 0  # too close: away (left)
    assert follow(scan(1.3 * at, 10, 10, 10, 10, 10, 10))[0, 1] < 0  # too far: toward it (right)
    assert follow(scan(12, 12, 12, 12, 12, 12, 12))[0, 1] == RIGHT  # no wall: look for one
    np.testing.assert_array_equal(follow(scan(at, 10, 10, 1.0, 10, 10, 10)), [[1, LEFT]])  # the reflex first


def test_goal_seek_turns_toward_the_goal_and_only_exists_on_goal():
    seek = make_driver("goal-seek")
    clear = [8] * 7
    assert seek(scan(*clear, goal=(5, 0.2)))[0, 1] > 0  # goal to the left
    assert seek(scan(*clear, goal=(5, -1.0)))[0, 1] == RIGHT
    assert seek(scan(*clear, goal=(5, 0.0)))[0, 1] == 0
    # a wall under 1 m on the left turns it right, even with the goal to the left
    assert seek(scan(8, 8, 8, 8, 8, 8, 0.8, goal=(5, 0.5)))[0, 1] == RIGHT
    np.testing.assert_array_equal(seek(scan(8, 8, 8, 1.2, 8, 8, 8, goal=(5, -0.5))), [[1, LEFT]])  # blocked ahead
    assert "goal-seek" in driver_names("goal") and "goal-seek" not in driver_names("avoid")


def test_unknown_driver_names_the_known_ones():
    with pytest.raises(ValueError, match="reflex"):
        make_driver("reflexx")


def test_driver_names_are_spelled_freely_and_checked_against_the_task():
    assert resolve("circle-left") == resolve("Circle_Left") == resolve("circle left") == "circle left"
    assert resolve("wall follow") == "wall-follow"
    with pytest.raises(ValueError, match="--task goal"):
        resolve("goal-seek", "avoid")


def test_potential_field_slows_toward_what_is_ahead_and_steers_away_from_the_nearer_side():
    field = make_driver("potential field")
    assert resolve("potential-field") == "potential field"
    v, w = field(scan(*[8] * 7))[0]
    assert v == 1 and abs(w) < 1e-6  # open all round: top speed, straight
    v_far, _ = field(scan(8, 8, 8, 2.4, 8, 8, 8))[0]
    v_near, _ = field(scan(8, 8, 8, 1.6, 8, 8, 8))[0]
    assert 1 > v_far > v_near > -1  # slower the nearer the thing ahead
    assert field(scan(0.8, 3, 8, 8, 8, 8, 8))[0, 1] > 0  # wall near on the right: bear left
    assert field(scan(8, 8, 8, 8, 8, 3, 0.8))[0, 1] < 0
    v, w = field(scan(1, 1, 2, 1.2, 2, 5, 5))[0]
    assert -1 < v < -0.5 and w == LEFT  # nearly blocked: crawl, full turn to the open side
    np.testing.assert_array_equal(field(scan(1, 1, 2, 0.9, 2, 5, 5)), [[-1, LEFT]])  # blocked: turn in place


@pytest.mark.parametrize("scaling", ["linear", "log"])
def test_lidar_of_env_reads_the_env_observation_back_as_its_readings(scaling):
    import gymnasium

    import sim  # noqa: F401  (registers the environments)

    kwargs = {"lidar_beams": 5, "lidar_fov": 2.0, "lidar_range": 8.0, "lidar_scaling": scaling}
    lidar = Lidar.of_env(kwargs)
    assert (lidar.beams, lidar.fov, lidar.max_range, lidar.scaling) == (5, 2.0, 8.0, scaling)
    assert Lidar.of_env({}) == LIDAR
    envs = gymnasium.make_vec("fuzzynav/Avoid-v0", num_envs=16, vectorization_mode="vector_entry_point", **kwargs)
    obs, _ = envs.reset(seed=4)
    for _ in range(5):
        truth = envs.unwrapped.core.readings
        floor = 0.25 if scaling == "log" else 0.0  # the log scaling sees nothing nearer
        np.testing.assert_allclose(lidar.ranges(obs), np.maximum(truth, floor), rtol=1e-5, atol=1e-5)
        obs, *_ = envs.step(np.zeros((16, 2), dtype=np.float32))


def test_cautious_stands_still_while_anything_is_within_a_metre_and_is_a_slower_potential_field_otherwise():
    from agents.drivers import PotentialField

    cautious, slower = make_driver("cautious"), PotentialField(LIDAR, stop_at=1.5, slow_from=3.5)
    np.testing.assert_array_equal(cautious(scan(0.9, 8, 8, 8, 8, 8, 8)), [[-1, 0]])  # near at a side: no turn
    np.testing.assert_array_equal(cautious(scan(8, 8, 8, 0.95, 8, 8, 8)), [[-1, 0]])
    clear = scan(1.1, 3, 8, 2.5, 8, 5, 5)  # nothing within 1 m: the potential field, from 3.5 m
    np.testing.assert_array_equal(cautious(clear), slower(clear))
    v, w = cautious(clear)[0]
    assert -1 < v < make_driver("potential field")(clear)[0, 0] and w > 0
    obs = many_scans()
    near = LIDAR.ranges(obs).min(axis=1) < 1.0
    assert 0 < near.sum() < len(obs)
    np.testing.assert_array_equal(cautious(obs)[~near], slower(obs)[~near])
    assert (cautious(obs)[near] == [-1, 0]).all()
