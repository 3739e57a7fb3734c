"""The batched update against today's autograd `DDPG`, and an agent's rows against its K."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from agents.config import apply_overrides, preset
from agents.ddpg import DDPG
from agents.population.learner import BatchedDDPG
from agents.train import make_agent

OBS, ACT = 7, 2


pytestmark = pytest.mark.usefixtures("one_torch_thread")


def matlab(**changes):
    return apply_overrides(preset("matlab"), changes)


def matlab_z(**changes):  # with the penalty on the actor's output before tanh
    return matlab(actor_preactivation_l2=0.05, **changes)


def concat(**changes):  # the `large` preset's critic shape, small enough for a fast test
    return apply_overrides(
        preset("large"), dict(actor_hidden=[32, 32], critic_hidden=[32, 32], batch_size=64, **changes)
    )


def minibatch(rng: np.random.Generator, batch: int, act: int = ACT):
    return (
        torch.from_numpy(rng.standard_normal((batch, OBS), dtype=np.float32)),
        torch.from_numpy(rng.uniform(-1, 1, (batch, act)).astype(np.float32)),
        torch.from_numpy(rng.standard_normal(batch, dtype=np.float32)),
        torch.from_numpy(rng.standard_normal((batch, OBS), dtype=np.float32)),
        torch.from_numpy((rng.uniform(size=batch) < 0.05).astype(np.float32)),
    )


def batched(b, k=None):
    """One agent's minibatch [B, ...] as the population's [1, B, ...] (rewards, terminated [1, B, 1])."""
    obs, actions, rewards, next_obs, terminated = b
    return obs[None], actions[None], rewards[None, :, None], next_obs[None], terminated[None, :, None]


def max_difference(ref: DDPG, pop: BatchedDDPG, k: int = 0) -> float:
    state = pop.state_dict(k)
    worst = 0.0
    for part in ("actor", "critic", "actor_target", "critic_target"):
        theirs = getattr(ref, part).state_dict()
        for key, value in theirs.items():
            worst = max(worst, float((value - state[part][key]).abs().max()))
    return worst


def follow(make, updates, dtype=torch.float32, update="torch") -> float:
    config = make(seed=3)
    ref, pop = make_agent(config, OBS, ACT), BatchedDDPG(OBS, ACT, [config], update=update)
    assert max_difference(ref, pop) == 0.0  # the same initial networks, from the seed
    rng = np.random.default_rng(0)
    for _ in range(updates):
        b = tuple(t.to(dtype) for t in minibatch(rng, config.batch_size))
        ref.update(*b)
        pop.update(*batched(b))
    return max_difference(ref, pop)


@pytest.mark.parametrize("update", ["torch", "numba"])
@pytest.mark.parametrize(
    "make, updates", [(matlab, 2000), (concat, 300), (matlab_z, 300)], ids=["two_path", "concat", "two_path-z"]
)
def test_population_of_one_is_todays_ddpg_in_float64(float64, make, updates, update):
    """The same maths as autograd's, for both updates: in float64 each stays within a few ulps for
    2000 updates (measured 5.6e-16), where a wrong gradient (a missing L2 term, a clip on the wrong
    segment) puts them 1e-3 apart within 100."""
    assert follow(make, updates, torch.float64, update) < 1e-12


@pytest.mark.slow
def test_population_of_one_follows_todays_ddpg_in_float32():
    """Not bit for bit in float32: autograd and the hand-written backward sum in another order
    (1 ulp, 6e-8, for the first ~1000 updates); then a ReLU or clipping boundary flips for one
    sample and training amplifies it, as it would any rounding difference: 1.4e-4 after 2000
    updates (measured). The float64 test above says the maths is the same."""
    assert follow(matlab, 2000) < 1e-3


def test_state_dict_is_todays_format_and_round_trips_exactly():
    config = matlab(seed=1)
    ref = make_agent(config, OBS, ACT)
    rng = np.random.default_rng(1)
    for _ in range(5):
        ref.update(*minibatch(rng, config.batch_size))
    pop = BatchedDDPG(OBS, ACT, [matlab(seed=9), config])
    pop.load_state_dict(1, ref.state_dict())
    theirs, ours = ref.state_dict(), pop.state_dict(1)
    for part in ("actor", "critic", "actor_target", "critic_target"):
        assert theirs[part].keys() == ours[part].keys()
        assert all(torch.equal(theirs[part][k], ours[part][k]) for k in theirs[part])
    for part in ("actor_optimizer", "critic_optimizer"):
        for field in ("exp_avg", "exp_avg_sq", "steps"):
            assert all(torch.equal(a, b) for a, b in zip(theirs[part][field], ours[part][field])), (part, field)
    fresh = DDPG(OBS, ACT, config)  # and today's DDPG reads what the population writes
    fresh.load_state_dict(ours)
    assert torch.equal(fresh.actor.net[0].weight, ref.actor.net[0].weight)


def test_an_agent_computes_the_same_bits_alone_and_among_five_others():
    """Per-agent hyperparameters included: the others differ in seed, learning rates, gamma, tau,
    L2 and clipping threshold."""
    configs = [
        matlab(seed=s, actor_lr=1e-4 * (1 + s), critic_lr=1e-3 / (1 + s), gamma=0.99 - 0.01 * s, tau=1e-3 * (1 + s),
               l2=1e-4 * s, grad_clip=0.5 + s)
        for s in range(6)
    ]  # fmt: skip
    alone, together = (
        BatchedDDPG(OBS, ACT, [configs[4]], update="torch"),
        BatchedDDPG(OBS, ACT, configs, update="torch"),
    )
    rng = np.random.default_rng(2)
    for _ in range(50):
        parts = [minibatch(rng, 128) for _ in range(6)]
        stacked = [torch.stack([p[i] for p in parts]) for i in range(5)]
        stacked[2], stacked[4] = stacked[2][..., None], stacked[4][..., None]
        together.update(*stacked)
        alone.update(*batched(parts[4]))
    for name in ("actor", "critic", "actor_target", "critic_target"):
        assert torch.equal(getattr(alone, name)[0], getattr(together, name)[4]), name
    assert torch.equal(alone.critic_optimizer.exp_avg_sq[0], together.critic_optimizer.exp_avg_sq[4])
    obs = torch.randn(6, 16, OBS)
    assert torch.equal(alone.act(obs[4:5])[0], together.act(obs)[4])
    assert torch.equal(alone.q_value(obs[4:5])[0], together.q_value(obs)[4])


@pytest.mark.parametrize("update", ["torch", "numba"])
def test_a_held_agent_comes_out_of_an_update_unchanged(update):
    pop = BatchedDDPG(OBS, ACT, [matlab(seed=0), matlab(seed=1)], update=update)
    before = pop.state_dict(1)
    rng = np.random.default_rng(3)
    parts = [minibatch(rng, 128) for _ in range(2)]
    stacked = [torch.stack([p[i] for p in parts]) for i in range(5)]
    stacked[2], stacked[4] = stacked[2][..., None], stacked[4][..., None]
    with pop.holding([1]):
        pop.update(*stacked)
    after = pop.state_dict(1)
    assert all(torch.equal(before["actor"][k], after["actor"][k]) for k in before["actor"])
    assert all(
        torch.equal(a, b) for a, b in zip(before["critic_optimizer"]["steps"], after["critic_optimizer"]["steps"])
    )
    assert not torch.equal(
        pop.state_dict(0)["actor"]["net.0.weight"],
        BatchedDDPG(OBS, ACT, [matlab(seed=0)]).state_dict(0)["actor"]["net.0.weight"],
    )


def test_hyperparameters_that_change_shapes_must_agree():
    with pytest.raises(ValueError, match="batch_size"):
        BatchedDDPG(OBS, ACT, [matlab(seed=0), matlab(seed=1, batch_size=64)])


def test_the_batched_buffer_holds_what_k_of_todays_buffers_hold():
    from agents.buffer import FIELDS, ReplayBuffer
    from agents.population.buffer import BatchedReplayBuffer

    rng = np.random.default_rng(0)
    ours, theirs = BatchedReplayBuffer(2, 7, 3, 2), [ReplayBuffer(7, 3, 2) for _ in range(2)]
    for _ in range(12):  # 3 transitions per agent per step into 7 slots: wraps around
        step = [rng.standard_normal((2, 3, w)).astype(np.float32) for w in (3, 2)]
        rewards, terminated = rng.standard_normal((2, 3)).astype(np.float32), (rng.uniform(size=(2, 3)) < 0.3) * 1.0
        next_obs = rng.standard_normal((2, 3, 3)).astype(np.float32)
        ours.add(step[0], step[1], rewards, next_obs, terminated.astype(np.float32))
        for k in range(2):
            theirs[k].add(step[0][k], step[1][k], rewards[k], next_obs[k], terminated[k])
    for k in range(2):
        a, b = theirs[k].state_dict(), ours.state_dict(k)
        assert a["position"] == b["position"] and a["size"] == b["size"]
        assert all(np.array_equal(a[name], b[name]) for name in FIELDS)
    draws = [np.random.default_rng(5), np.random.default_rng(6)]
    sampled = ours.sample(4, draws)
    expected = theirs[1].sample(4, np.random.default_rng(6))
    for got, want in zip(sampled, expected):
        assert torch.equal(got[1].reshape(want.shape), want)


def aten_ops_per_update(pop: BatchedDDPG, batch) -> int:
    """Top-level aten operations of one update (an op inside another op is not counted)."""
    from torch.profiler import ProfilerActivity, profile

    pop.update(*batch)  # first call: per-batch-size constants made outside the count
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        pop.update(*batch)
    events = [e for e in prof.events() if e.name.startswith("aten::")]
    return sum(1 for e in events if e.cpu_parent is None or not e.cpu_parent.name.startswith("aten::"))


def test_the_update_runs_the_same_operations_for_one_agent_and_for_five():
    """No work per agent in Python: five agents (sharing learning rates, as a seed sweep does)
    cost the tensor operations of one, and the optimiser, clipping and target update are a fixed
    handful of operations, not one per layer."""
    rng = np.random.default_rng(4)
    counts = []
    for k in (1, 5):
        parts = [minibatch(rng, 128) for _ in range(k)]
        stacked = [torch.stack([p[i] for p in parts]) for i in range(5)]
        stacked[2], stacked[4] = stacked[2][..., None], stacked[4][..., None]
        learner = BatchedDDPG(OBS, ACT, [matlab(seed=s) for s in range(k)], update="torch")
        counts.append(aten_ops_per_update(learner, stacked))
    assert counts[0] == counts[1], counts
    deeper = BatchedDDPG(OBS, ACT, [matlab(seed=0, actor_hidden=[50, 50, 50])], update="torch")
    one = [t[:1] for t in stacked]
    # one more actor layer costs 9: forward 2 (over online and target at once), weight gradient 2
    # (product, copy into the flat buffer), bias gradient 1, input gradient 2, the cache's online
    # half 1, the layer's transposed input 1; the optimiser, clipping and target update none
    assert aten_ops_per_update(deeper, one) - counts[0] <= 9
