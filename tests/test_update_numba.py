"""The numba update (`agents/population/update_numba.py`) against the torch one it replaces: the
same mathematics on the same buffers, for every shape and option a population may have."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import torch
from paths import REPO

from agents.config import apply_overrides, preset
from agents.population.learner import BatchedDDPG

pytest.importorskip("numba")
pytest.importorskip("scipy")
pytest.importorskip("threadpoolctl")

OBS, ACT = 7, 2


pytestmark = pytest.mark.usefixtures("one_torch_thread")


SHAPES = {  # (critic style, actor hidden, critic hidden): one hidden layer, and three
    "two_path-shallow": ("two_path", [24], [24]),
    "two_path-deep": ("two_path", [32, 24, 16], [32, 24, 16]),
    "concat-shallow": ("concat", [24], [24]),
    "concat-deep": ("concat", [32, 24, 16], [32, 24, 16]),
}
CLIPPING = {"l2norm": ("per_parameter", 0.5), "global": ("global", 0.5), "off": ("per_parameter", 0.0)}


def configs(shape: str, clipping: str, l2: float, agents: int, z_l2: float = 0.0):
    """``agents`` agents of one shape; with several, learning rates, gamma, tau, L2 and threshold differ."""
    style, actor, critic = SHAPES[shape]
    method, clip = CLIPPING[clipping]
    return [
        apply_overrides(
            preset("matlab"),
            dict(seed=k, critic_style=style, actor_hidden=actor, critic_hidden=critic, batch_size=32,
                 grad_clip_method=method, grad_clip=clip * (1 + k), l2=l2 * (1 + k), actor_lr=1e-3 * (1 + k),
                 critic_lr=2e-3 / (1 + k), gamma=0.99 - 0.02 * k, tau=0.01 * (1 + k),
                 actor_preactivation_l2=z_l2 * (1 + k)),
        )
        for k in range(agents)
    ]  # fmt: skip


def minibatch(rng: np.random.Generator, agents: int, batch: int):
    """[K, B, width] views of one row array, as `BatchedReplayBuffer.sample` gives them."""
    rows = np.concatenate(
        [
            rng.standard_normal((agents, batch, OBS)),
            rng.uniform(-1, 1, (agents, batch, ACT)),
            rng.standard_normal((agents, batch, 1)),
            rng.standard_normal((agents, batch, OBS)),
            (rng.uniform(size=(agents, batch, 1)) < 0.1).astype(float),
        ],
        axis=2,
    )
    return torch.from_numpy(rows).to(torch.get_default_dtype()).split([OBS, ACT, 1, OBS, 1], dim=2)


def state(learner: BatchedDDPG) -> list[torch.Tensor]:
    """Everything an update changes: parameters (online and target), Adam's moments and steps."""
    optimizers = (learner.actor_optimizer, learner.critic_optimizer)
    return [learner.parameters] + [t for o in optimizers for t in (o.exp_avg, o.exp_avg_sq, o.step_counts)]


def largest_difference(a: BatchedDDPG, b: BatchedDDPG) -> float:
    return max(float((x - y).abs().max()) for x, y in zip(state(a), state(b)))


@pytest.mark.parametrize("agents", [1, 3])
@pytest.mark.parametrize("clipping", list(CLIPPING))
@pytest.mark.parametrize("l2, z_l2", [(0.0, 0.0), (1e-2, 0.0), (1e-2, 0.1)], ids=["no-l2", "l2", "l2-and-z"])
@pytest.mark.parametrize("shape", list(SHAPES))
def test_numba_update_is_the_torch_update_in_float64(float64, shape, l2, z_l2, clipping, agents):
    """After one update and after 50 the two agree to rounding (measured about 1e-16), where a
    wrong term moves them 1e-4 apart at the first: L2 and the thresholds are large enough here
    that L2 changes every gradient and clipping scales most segments."""
    group = configs(shape, clipping, l2, agents, z_l2)
    ours, theirs = BatchedDDPG(OBS, ACT, group, update="numba"), BatchedDDPG(OBS, ACT, group, update="torch")
    assert (ours.update_backend, theirs.update_backend) == ("numba", "torch")
    start = ours.parameters.clone()
    rng = np.random.default_rng(0)
    for count in range(1, 51):
        batch = minibatch(rng, agents, 32)
        ours.update(*batch)
        theirs.update(*batch)
        if count in (1, 50):
            assert largest_difference(ours, theirs) < 1e-12, count
    moved = (ours.parameters - start).abs().amax(dim=1)
    assert bool((moved > 1e-3).all())  # every agent's online and target rows learnt


def test_an_agent_computes_the_same_bits_alone_and_among_five_others():
    """In float32 too: the compiled loop runs each agent's rows with the same code and products
    whatever K is (the torch update's batched products do not quite, tests/test_population_update.py)."""
    group = configs("two_path-deep", "l2norm", 1e-3, 6)
    alone, together = BatchedDDPG(OBS, ACT, [group[4]], update="numba"), BatchedDDPG(OBS, ACT, group, update="numba")
    rng = np.random.default_rng(1)
    for _ in range(50):
        batch = minibatch(rng, 6, 32)
        together.update(*batch)
        alone.update(*(t[4:5] for t in batch))
    for mine, theirs in zip(state(alone), state(together)):
        assert torch.equal(mine[0], theirs[4])
    assert torch.equal(alone.parameters[1], together.parameters[10])  # the target rows too
    obs = torch.randn(6, 16, OBS)  # and the acting forwards
    assert torch.equal(alone.act(obs[4:5])[0], together.act(obs)[4])
    assert torch.equal(alone.q_value(obs[4:5])[0], together.q_value(obs)[4])


def test_numba_update_follows_the_torch_update_in_float32():
    """float32, the matlab preset: the same to a few ulps after one update (the sums' order differs)."""
    group = [apply_overrides(preset("matlab"), dict(seed=2))]
    ours, theirs = BatchedDDPG(OBS, ACT, group, update="numba"), BatchedDDPG(OBS, ACT, group, update="torch")
    assert ours.parameters.dtype == torch.float32
    batch = minibatch(np.random.default_rng(2), 1, 128)
    ours.update(*batch)
    theirs.update(*batch)
    assert largest_difference(ours, theirs) < 1e-6


def test_the_default_is_the_numba_update_and_an_unknown_one_is_refused():
    assert BatchedDDPG(OBS, ACT, configs("concat-shallow", "off", 0.0, 1)).update_backend == "numba"
    with pytest.raises(ValueError, match="auto, numba, torch"):
        BatchedDDPG(OBS, ACT, configs("concat-shallow", "off", 0.0, 1), update="jax")


FALLBACK = """
import sys, warnings
sys.modules["numba"] = None  # 'import numba' now raises ImportError, as without the package
warnings.simplefilter("always")
from agents.config import preset
from agents.population.learner import BatchedDDPG
with warnings.catch_warnings(record=True) as caught:
    learners = [BatchedDDPG(7, 2, [preset("matlab")]) for _ in range(2)]
print(learners[0].update_backend, len(caught), caught[0].message)
try:
    BatchedDDPG(7, 2, [preset("matlab")], update="numba")
except ImportError as error:
    print("refused:", error)
"""


def test_without_numba_the_torch_update_runs_and_says_so_once():
    done = subprocess.run([sys.executable, "-c", FALLBACK], capture_output=True, text=True, cwd=REPO, timeout=300)
    assert done.returncode == 0, done.stderr
    first, refused = done.stdout.splitlines()
    assert (
        first.startswith("torch 1 the compiled DDPG update is unavailable (ModuleNotFoundError") and "slower" in first
    )
    assert refused.startswith("refused: the numba update needs numba, scipy and threadpoolctl")


@pytest.mark.parametrize("shape", ["two_path-deep", "concat-shallow"])
def test_acting_forwards_are_the_torch_ones_in_float64(float64, shape):
    """`act` and `q_value` (the trainer's per-step and per-episode forwards) on the compiled code."""
    group = configs(shape, "off", 0.0, 3)
    ours, theirs = BatchedDDPG(OBS, ACT, group, update="numba"), BatchedDDPG(OBS, ACT, group, update="torch")
    obs = torch.randn(3, 16, OBS)
    assert ours.act(obs).shape == (3, 16, ACT) and ours.q_value(obs).shape == (3, 16)
    assert float((ours.act(obs) - theirs.act(obs)).abs().max()) < 1e-14
    assert float((ours.q_value(obs) - theirs.q_value(obs)).abs().max()) < 1e-14


def test_an_agent_trains_to_the_same_bits_alone_and_among_five_others(tmp_path):
    """The trainer end to end (update, acting and Q0 all compiled): the same episodes and the same
    checkpoint, bit for bit, where the torch update's batched products only come within 1e-5
    (tests/test_population_train.py)."""
    from test_population_train import CONSTANT, PAPER, assert_same_tensors, population, without_wall_time

    from agents import checkpoint

    steps = 500
    alone = population(tmp_path / "alone", [(PAPER, 0)], steps)[0]
    six = [(CONSTANT, 1), (PAPER, 2), (PAPER, 0), (CONSTANT, 0), (PAPER, 1), (CONSTANT, 2)]
    together = population(tmp_path / "six", six, steps)
    assert len(alone.records) >= 5 and without_wall_time(alone.records) == without_wall_time(together[2].records)
    a, b = checkpoint.load(tmp_path / "alone" / "paper-seed0"), checkpoint.load(tmp_path / "six" / "paper-seed0")
    assert a["counters"] == b["counters"] and a["counters"]["updates"] > 300
    for key in ("agent", "buffer", "noise"):
        assert_same_tensors(a[key], b[key], key)
    assert not torch.equal(
        a["agent"]["actor"]["net.0.weight"],
        checkpoint.load(tmp_path / "six" / "paper-seed1")["agent"]["actor"]["net.0.weight"],
    )
