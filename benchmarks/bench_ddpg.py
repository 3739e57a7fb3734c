"""DDPG training speed: our population trainer at K = 1, 4, 16, 64 against Stable-Baselines3,
and Pendulum against SB3 and the machine's matrix-multiply floor, in one run on one core.

Table 1, `fuzzynav/Avoid-v0` (simple map, paper rulebook, the `matlab` preset: actor 7-50-50-2,
critic 7-50-25 + 2-25, batch 128, OU noise 0.1, one gradient step per env step): agent-steps/s
of K agents trained as one population (one robot each; `fuzzynav train` of one agent is K = 1),
and of SB3's DDPG with the same widths (its critic is one MLP over [s, a],
50-25), batch, learning rates, gamma, tau, OU noise and env. Our start-up (env, numba caches,
networks) is timed separately with a one-step run and subtracted; SB3 is timed around `learn`.

Table 2, Pendulum-v1 (400-300 networks, batch 256, learning starts 1000, Gaussian noise 0.1,
lr 1e-3, tau 0.005, gamma 0.99): env-steps/s and the final return of the deterministic policy
(10 episodes, the same start seeds for both), plus the floor: a 256x400 @ 400x300 float32 matmul
timed in the same run (the better of torch's BLAS and numpy's) gives this core's GFLOP/s; the
layer shapes give the FLOPs of one update (every forward and backward matrix product of the
critic step, the actor step and the targets),
so floor steps/s = GFLOP/s / GFLOP per update; each agent is reported as a percentage of it. The
shaped floor times each of those products alone at its own shape (the thin ones and the transposed
reads of the weight gradients run below the square matmul's rate), summed: no implementation of
the update can run its products faster than that. The step floor adds what a training step must
also do and can be timed alone (torch's fused Adam on both networks, the soft target update, one
Pendulum step).

    taskset -c 1 python benchmarks/bench_ddpg.py --quick      # about a minute
    taskset -c 1 python benchmarks/bench_ddpg.py              # the full table (Pendulum 20 000 steps)

Table 0, one update: the `matlab` preset's minibatch draw and update of K agents (batch 128,
random transitions), CPU time of the numba update (`agents/population/update_numba.py`, the
default) and of the torch one (`learner.BatchedDDPG._torch_update`, whose aten operations
`torch.profiler` counts: top level, an op inside another op is not counted), at K = 1, 4, 16, 64.
Tables 1 and 2 train with both updates too (`--updates` picks), so the two are measured in the
same minutes on the same core.

Run it pinned to one core (`taskset`); it sets one torch thread for every peer. Times are the
process's CPU time, as the other benchmarks here, so other processes sharing the core do not
count (their cache traffic still does). SB3 is an
optional dev dependency; without it its rows are left out.
"""

from __future__ import annotations

import argparse
import functools
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import gymnasium
import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from timing import best_time  # noqa: E402  (benchmarks/, the script's own directory)

from agents.config import Config, apply_overrides, preset  # noqa: E402
from agents.population.buffer import BatchedReplayBuffer  # noqa: E402
from agents.population.learner import BatchedDDPG  # noqa: E402
from agents.population.trainer import AgentSpec, train_population  # noqa: E402

_best = functools.partial(best_time, budget=0.03, repeats=7)  # a few ms to a few tens of ms a round

EVAL_SEEDS = [10_000 + i for i in range(10)]
WARMUP = 1000  # Pendulum's random steps before the first update
PAPER = ROOT / "rulebooks" / "paper.fz"


# --- configurations -----------------------------------------------------------------------------
def avoid_config(seed: int, steps: int) -> Config:
    return apply_overrides(
        preset("matlab"),
        dict(
            env_id="sim:fuzzynav/Avoid-v0",
            env_kwargs={"map": "simple", "rulebook": str(PAPER)},
            seed=seed,
            steps=steps,
            episodes=None,
            checkpoint_every=0,
            save_buffer=False,
        ),
    )


def pendulum_config(seed: int, steps: int) -> Config:
    return apply_overrides(
        preset("large"),
        dict(
            env_id="Pendulum-v1",
            seed=seed,
            steps=steps,
            episodes=None,
            actor_hidden=[400, 300],
            critic_hidden=[400, 300],
            critic_style="concat",
            batch_size=256,
            random_steps=1000,
            learning_starts=1000,
            noise="gaussian",
            noise_sigma=0.1,
            actor_lr=1e-3,
            critic_lr=1e-3,
            tau=0.005,
            gamma=0.99,
            checkpoint_every=0,
            save_buffer=False,
        ),
    )


# --- ours -----------------------------------------------------------------------------------------
def population_seconds(configs: list[Config], update: str = "auto") -> float:
    directory = Path(tempfile.mkdtemp(prefix="bench-ddpg-"))
    try:
        specs = []
        for k, config in enumerate(configs):
            run = directory / f"agent{k}"
            run.mkdir()
            specs.append(AgentSpec(config, run))
        start = time.process_time()
        train_population(specs, directory, checkpoint_minutes=0, update=update)
        return time.process_time() - start
    finally:
        shutil.rmtree(directory, ignore_errors=True)


def ours_population(make, agents: int, steps: int, update: str) -> float:
    """Agent-steps/s of K agents in one population, start-up (the best of two one-step runs) subtracted."""
    startup = min(population_seconds([make(seed, 1) for seed in range(agents)], update) for _ in range(2))
    total = population_seconds([make(seed, steps) for seed in range(agents)], update)
    return agents * (steps - 1) / max(total - startup, 1e-9)


def pendulum_ours(seed: int, steps: int, update: str) -> tuple[float, float]:
    """(seconds, final return) of one Pendulum training run."""
    from agents import checkpoint
    from agents.networks import Actor

    config = pendulum_config(seed, steps)
    directory = Path(tempfile.mkdtemp(prefix="bench-ddpg-"))
    try:
        run = directory / "agent"
        run.mkdir()
        start = time.process_time()
        train_population([AgentSpec(config, run)], directory, checkpoint_minutes=0, update=update)
        wall = time.process_time() - start
        data = checkpoint.load(run)
    finally:
        shutil.rmtree(directory, ignore_errors=True)
    actor = Actor(data["obs_dim"], data["act_dim"], config.actor_hidden)
    actor.load_state_dict(data["agent"]["actor"])

    def policy(obs):
        with torch.no_grad():  # Pendulum's torque bound 2: the actor's [-1, 1] scaled as in training
            return actor(torch.as_tensor(obs, dtype=torch.float32)[None]).numpy()[0] * 2.0

    return wall, mean_return(policy)


def update_cost(agents: int, update: str, repeats: int = 200) -> tuple[float, float]:
    """(aten ops, CPU us) of one minibatch draw and update of K matlab-preset agents (Avoid's
    7 observations, 2 actions) on a buffer of random transitions."""
    from torch.profiler import ProfilerActivity, profile

    obs, act, batch = 7, 2, 128
    repeats = max(20, repeats // agents)
    learner = BatchedDDPG(obs, act, [avoid_config(seed, 1) for seed in range(agents)], update=update)
    buffer = BatchedReplayBuffer(agents, 10_000, obs, act)
    rng = np.random.default_rng(0)
    for _ in range(50):
        shape = (agents, 100)
        buffer.add(
            rng.standard_normal((*shape, obs), dtype=np.float32),
            rng.uniform(-1, 1, (*shape, act)).astype(np.float32),
            rng.standard_normal(shape, dtype=np.float32),
            rng.standard_normal((*shape, obs), dtype=np.float32),
            (rng.uniform(size=shape) < 0.05).astype(np.float32),
        )
    draws = [np.random.default_rng(seed) for seed in range(agents)]

    def step():
        learner.update(*buffer.sample(batch, draws))

    for _ in range(repeats // 2):
        step()
    best = float("inf")
    for _ in range(5):
        start = time.process_time()
        for _ in range(repeats):
            step()
        best = min(best, (time.process_time() - start) / repeats)
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        for _ in range(10):
            step()
    top = [e for e in prof.events() if e.name.startswith("aten::") and not _inside_aten(e)]
    return len(top) / 10, best * 1e6


def _inside_aten(event) -> bool:
    parent = event.cpu_parent
    return parent is not None and parent.name.startswith("aten::")


# --- Stable-Baselines3 ----------------------------------------------------------------------------
def sb3_available() -> str | None:
    try:
        import stable_baselines3
    except ImportError:
        print("stable-baselines3 not installed (pip install 'fuzzyc[dev]'): its rows are left out", file=sys.stderr)
        return None
    return stable_baselines3.__version__


def sb3_avoid(steps: int) -> float:
    from stable_baselines3 import DDPG
    from stable_baselines3.common.noise import OrnsteinUhlenbeckActionNoise

    import sim  # noqa: F401  (registers fuzzynav/Avoid-v0)

    m = preset("matlab")
    env = gymnasium.make("fuzzynav/Avoid-v0", map="simple", rulebook=str(PAPER))
    model = DDPG(
        "MlpPolicy",
        env,
        learning_rate=m.critic_lr,  # SB3 has one rate; the actor's 1e-4 is set below
        buffer_size=m.buffer_size,
        learning_starts=m.learning_starts,
        batch_size=m.batch_size,
        tau=m.tau,
        gamma=m.gamma,
        train_freq=1,
        gradient_steps=1,
        action_noise=OrnsteinUhlenbeckActionNoise(
            np.zeros(2), m.noise_sigma * np.ones(2), theta=m.ou_mean_attraction, dt=m.ou_sample_time
        ),
        policy_kwargs=dict(net_arch=dict(pi=list(m.actor_hidden), qf=list(m.critic_hidden))),
        seed=0,
        device="cpu",
    )
    for group in model.actor.optimizer.param_groups:
        group["lr"] = m.actor_lr
    start = time.process_time()
    model.learn(steps)
    return steps / (time.process_time() - start)


def pendulum_sb3(seed: int, steps: int) -> tuple[float, float]:
    """(seconds, final return) of one Pendulum training run."""
    from stable_baselines3 import DDPG
    from stable_baselines3.common.noise import NormalActionNoise

    env = gymnasium.make("Pendulum-v1")
    start = time.process_time()
    model = DDPG(
        "MlpPolicy",
        env,
        learning_rate=1e-3,
        buffer_size=1_000_000,
        learning_starts=1000,
        batch_size=256,
        tau=0.005,
        gamma=0.99,
        train_freq=1,
        gradient_steps=1,
        action_noise=NormalActionNoise(np.zeros(1), 0.1 * np.ones(1)),  # on the [-1, 1]-scaled action, as ours
        policy_kwargs=dict(net_arch=[400, 300]),
        seed=seed,
        device="cpu",
    )
    model.learn(steps)
    wall = time.process_time() - start
    return wall, mean_return(lambda obs: model.predict(obs, deterministic=True)[0])


def mean_return(policy) -> float:
    env = gymnasium.make("Pendulum-v1")
    returns = []
    for seed in EVAL_SEEDS:
        obs, _ = env.reset(seed=seed)
        done, total = False, 0.0
        while not done:
            obs, reward, terminated, truncated, _ = env.step(policy(obs))
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    env.close()
    return float(np.mean(returns))


# --- the floor -------------------------------------------------------------------------------------
def matmul_gflops() -> float:
    """This core's float32 GFLOP/s on a 256x400 @ 400x300 product: the better of torch's BLAS and numpy's."""
    return 2 * 256 * 400 * 300 / _product_seconds(256, 400, 300, False) / 1e9


def _product_seconds(m: int, k: int, n: int, transposed: bool) -> float:
    """CPU seconds of one float32 ``[m, k] @ [k, n]`` (the left factor a transposed view if asked),
    the best of torch's BLAS (MKL in its wheels) and numpy's (OpenBLAS, which the numba update
    calls): a floor holds only if no library on the machine beats it."""
    a = torch.randn(k, m).t() if transposed else torch.randn(m, k)
    b = torch.randn(k, n)
    out = torch.empty(m, n)
    a_np, b_np, out_np = a.numpy(), b.numpy(), out.numpy()
    return min(_best(lambda: torch.mm(a, b, out=out)), _best(lambda: np.dot(a_np, b_np, out_np)))


def update_gflop(obs: int, act: int, hidden: list[int], batch: int) -> float:
    """FLOPs of one DDPG update with a concat critic and an actor of the same hidden widths: the
    products of ``update_products``."""
    return sum(2 * m * k * n for m, k, n, _ in update_products(obs, act, hidden, batch)) / 1e9


def update_products(obs: int, act: int, hidden: list[int], batch: int) -> list[tuple[int, int, int, bool]]:
    """Every matrix product of one update, each as (m, k, n, transposed): ``[m, k] @ [k, n]``, the left
    factor a transposed view where a weight gradient (``X^T @ dY``) reads it so. The forward passes
    (target actor and critic, critic, actor, critic at mu) and the backward passes (critic: weight
    and input gradients; critic at mu: input gradients down to the action's columns; actor: weight
    and input gradients); no input gradient below a first layer but the action's."""
    actor = list(zip([obs, *hidden], [*hidden, act]))
    critic = list(zip([obs + act, *hidden], [*hidden, 1]))
    forward = lambda layers: [(batch, i, o, False) for i, o in layers]  # noqa: E731
    weights = lambda layers: [(i, batch, o, True) for i, o in layers]  # noqa: E731
    inputs = lambda layers: [(batch, o, i, False) for i, o in layers]  # noqa: E731
    products = 2 * forward(actor) + 3 * forward(critic)
    to_action = [(batch, hidden[0], act, False)]  # the critic's first layer: only the action's columns
    products += weights(critic) + inputs(critic[1:]) + inputs(critic[1:]) + to_action
    return products + weights(actor) + inputs(actor[1:])


def products_seconds(products: list[tuple[int, int, int, bool]]) -> float:
    """CPU seconds of those products alone, each timed at its own shape (``_product_seconds``): the
    floor that counts what a FLOP count does not, the thin products (k or n of 1 to 4) and the
    transposed reads, but no elementwise op, no optimiser step and no call overhead."""
    return sum(_product_seconds(*product) for product in products)


def rest_seconds(obs: int, act: int, hidden: list[int]) -> float:
    """CPU seconds of the work one training step needs besides the products: torch's fused Adam
    on the actor's and the critic's parameters, the soft update of both targets (one lerp per
    tensor) and one Pendulum step. The elementwise ops and the minibatch draw are left out, so
    this stays a lower bound."""
    shapes = [(o, i) for i, o in zip([obs, *hidden], [*hidden, act])]
    shapes += [(o, i) for i, o in zip([obs + act, *hidden], [*hidden, 1])]
    params = [p for o, i in shapes for p in (torch.zeros(o, i, requires_grad=True), torch.zeros(o, requires_grad=True))]
    for p in params:
        p.grad = torch.randn_like(p)
    adam = torch.optim.Adam(params, lr=1e-3, fused=True)
    targets = [p.detach().clone() for p in params]
    online = [p.detach() for p in params]
    env = gymnasium.make("Pendulum-v1")
    env.reset(seed=0)
    action = np.zeros(1, dtype=np.float32)
    return (
        _best(adam.step) + _best(lambda: torch._foreach_lerp_(targets, online, 0.005)) + _best(lambda: env.step(action))
    )


# --- the tables ------------------------------------------------------------------------------------
def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="short runs (about a minute): a smoke test of the table")
    parser.add_argument("--avoid-steps", type=int, help="env steps per agent on Avoid (default 3000; quick 600)")
    parser.add_argument("--populations", default="1,4,16,64", help="population sizes K on Avoid")
    parser.add_argument("--pendulum-steps", type=int, help="Pendulum steps (default 20000; quick 1500)")
    parser.add_argument("--seeds", default=None, help="Pendulum seeds (default 0,1,2; quick 0)")
    parser.add_argument("--skip-sb3", action="store_true")
    parser.add_argument("--updates", default="numba,torch", help="our updates to train with (numba, torch)")
    args = parser.parse_args()
    updates = args.updates.split(",")
    avoid_steps = args.avoid_steps or (600 if args.quick else 3000)
    pendulum_steps = args.pendulum_steps or (1500 if args.quick else 20_000)
    seeds = [int(s) for s in (args.seeds or ("0" if args.quick else "0,1,2")).split(",")]
    populations = [int(k) for k in args.populations.split(",")]
    torch.set_num_threads(1)  # every peer on one thread of one core
    sb3 = None if args.skip_sb3 else sb3_available()

    print("\none update, matlab preset, batch 128, 1 thread (minibatch draw included)")
    print("| agents K | CPU us per update, numba | torch | torch / numba | aten ops, torch |")
    print("|---:|---:|---:|---:|---:|")
    for k in (1, 4, 16, 64):
        (_, compiled), (ops, micros) = update_cost(k, "numba"), update_cost(k, "torch")
        print(f"| {k} | {compiled:,.0f} | {micros:,.0f} | {micros / compiled:.2f}x | {ops:.0f} |", flush=True)

    for update in updates:  # imports, numba caches, the rulebook's compile: not timed
        population_seconds([avoid_config(0, 1)], update)
    rows = []
    for k in populations:
        for update in updates:
            rows.append(
                (f"fuzzyc population, K = {k}, {update} update", ours_population(avoid_config, k, avoid_steps, update))
            )
            print(f"avoid K={k} {update}: {rows[-1][1]:.0f} agent-steps/s", file=sys.stderr)
    base = sb3_avoid(avoid_steps) if sb3 else None
    if base:
        rows.append((f"Stable-Baselines3 {sb3} DDPG", base))
    print(f"\nfuzzynav/Avoid-v0 simple, paper rulebook, matlab preset, {avoid_steps} steps per agent, 1 thread")
    print("| trainer | agent-steps/s | vs SB3 |")
    print("|---|---:|---:|")
    for name, speed in rows:
        print(f"| {name} | {speed:,.0f} | {f'{speed / base:.1f}x' if base else '-'} |")

    gflops = matmul_gflops()
    gflop = update_gflop(3, 1, [400, 300], 256)
    floor = gflops / gflop
    products = update_products(3, 1, [400, 300], 256)
    shaped = products_seconds(products)
    shaped_floor, step_floor = 1 / shaped, 1 / (shaped + rest_seconds(3, 1, [400, 300]))
    peers = {
        f"fuzzyc population trainer, K = 1, {update} update": functools.partial(pendulum_ours, update=update)
        for update in updates
    }
    if sb3:
        peers[f"Stable-Baselines3 {sb3}"] = pendulum_sb3
    warm = {name: run(seeds[0], WARMUP)[0] for name, run in peers.items()}  # the 1000 steps without updates
    runs: dict[str, list[tuple[float, float]]] = {name: [] for name in peers}
    for seed in seeds:  # interleaved, so a change of machine load hits both alike
        for name, run in peers.items():
            runs[name].append(run(seed, pendulum_steps))
            print(f"pendulum {name} seed {seed}: {pendulum_steps / runs[name][-1][0]:.1f} steps/s", file=sys.stderr)
    print(
        f"\nPendulum-v1, {pendulum_steps} steps, 400-300, batch 256, seeds {','.join(map(str, seeds))}; "
        f"torch {torch.__version__}, 1 thread"
    )
    print(
        f"floor: 256x400 @ 400x300 at {gflops:.1f} GFLOP/s measured now; one update is {gflop * 1e3:.0f} MFLOP, "
        f"so at most {floor:.0f} updates/s; its {len(products)} products, each timed at its real shape, "
        f"take {1e3 / shaped_floor:.1f} ms, so at most {shaped_floor:.0f} updates/s (the shaped floor); with "
        f"fused Adam, the soft update and one env step, {1e3 / step_floor:.1f} ms: at most {step_floor:.0f} "
        f"training steps/s (the step floor)"
    )
    if "numba" in updates:
        from agents.population.gemm_numba import SOURCE

        print(f"the numba update's products: {SOURCE}")
    learning = {  # steps/s once updates run: the warm-up's seconds taken off
        name: [(pendulum_steps - WARMUP) / max(wall - warm[name], 1e-9) for wall, _ in results]
        for name, results in runs.items()
    }
    sb3_name = f"Stable-Baselines3 {sb3}" if sb3 else None
    sb3_speed = statistics.mean(pendulum_steps / w for w, _ in runs[sb3_name]) if sb3 else None
    print(
        "| agent | env-steps/s, whole run (mean, min-max) | vs SB3 | steps/s with updates | % of floor "
        "| % of shaped floor | % of step floor | final return (10 episodes), mean +- sd |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, results in runs.items():
        speeds, returns = [pendulum_steps / w for w, _ in results], [r for _, r in results]
        mean = statistics.mean(speeds)
        ratio = f"{mean / sb3_speed:.2f}x" if sb3_speed else "-"
        sd = statistics.stdev(returns) if len(returns) > 1 else 0.0
        updating = statistics.mean(learning[name])
        print(
            f"| {name} | {mean:.1f} ({min(speeds):.1f}-{max(speeds):.1f}) | {ratio} | {updating:.1f} | "
            f"{100 * updating / floor:.0f} % | {100 * updating / shaped_floor:.0f} % | "
            f"{100 * updating / step_floor:.0f} % | "
            f"{statistics.mean(returns):.0f} +- {sd:.0f} |"
        )


if __name__ == "__main__":
    main()
