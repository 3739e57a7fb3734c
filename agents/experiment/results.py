"""The experiment's table: per (rulebook, map) the paper's three metrics as mean and Student-t
95 % confidence interval over seeds, next to the paper's numbers; and what each reward costs
per step.
"""

from __future__ import annotations

import functools
import math
import time

import numpy as np

from agents.experiment.spec import Spec

# Two-sided 95 % Student-t quantiles t_{0.975, df}, df = 1..30 (standard tables).
_T975 = (
    12.706205,
    4.302653,
    3.182446,
    2.776445,
    2.570582,
    2.446912,
    2.364624,
    2.306004,
    2.262157,
    2.228139,
    2.200985,
    2.178813,
    2.160369,
    2.144787,
    2.131450,
    2.119905,
    2.109816,
    2.100922,
    2.093024,
    2.085963,
    2.079614,
    2.073873,
    2.068658,
    2.063899,
    2.059539,
    2.055529,
    2.051831,
    2.048407,
    2.045230,
    2.042272,
)
_Z975 = 1.959963984540054

METRICS = (  # (our summary key, the paper's key, bounds of the quantity)
    ("success_rate", "success_rate", (0.0, 1.0)),
    ("average_path_length_m", "path_length_m", (0.0, math.inf)),
    ("average_execution_time_s", "execution_time_s", (0.0, math.inf)),
)


def t_quantile_975(df: int) -> float:
    """t_{0.975, df}; past the table, the Cornish-Fisher expansion (error < 1e-6 for df > 30)."""
    if df < 1:
        raise ValueError("a confidence interval needs at least two values (df >= 1)")
    if df <= len(_T975):
        return _T975[df - 1]
    z = _Z975
    g1 = (z**3 + z) / 4
    g2 = (5 * z**5 + 16 * z**3 + 3 * z) / 96
    g3 = (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / 384
    return z + g1 / df + g2 / df**2 + g3 / df**3


def mean_ci95(values: list[float | None], bounds: tuple[float, float] | None = None) -> dict:
    """Mean and t-interval over the seeds that have a value (a seed without a successful task
    has no path length); one value gives no interval. `bounds` clips the interval to what the
    quantity can be (a rate lies in [0, 1]; with few seeds the t-interval easily leaves it)."""
    xs = [float(v) for v in values if v is not None and math.isfinite(v)]
    n = len(xs)
    if n == 0:
        return {"mean": None, "ci95": None, "n": 0, "values": xs}
    mean = float(np.mean(xs))
    if n == 1:
        return {"mean": mean, "ci95": None, "n": 1, "values": xs}
    half = t_quantile_975(n - 1) * float(np.std(xs, ddof=1)) / math.sqrt(n)
    low, high = mean - half, mean + half
    if bounds is not None:
        low, high = max(low, bounds[0]), min(high, bounds[1])
    return {"mean": mean, "ci95": [low, high], "n": n, "values": xs}


def aggregate(spec: Spec, evaluations: list[dict]) -> list[dict]:
    """One cell per (rulebook, map), in the spec's order, from the evaluations' markers."""
    cells = []
    for rulebook, entry in spec.rulebooks.items():
        for map_name in spec.evaluation.maps:
            runs = sorted(
                (e for e in evaluations if e["rulebook"] == rulebook and e["map"] == map_name), key=lambda e: e["seed"]
            )
            cell = {"rulebook": rulebook, "map": map_name, "seeds": [e["seed"] for e in runs]}
            cell["tasks_per_seed"] = runs[0]["summary"]["tasks"] if runs else 0
            for ours, paper, bounds in METRICS:
                cell[ours] = mean_ci95([e["summary"].get(ours) for e in runs], bounds)
                cell[ours]["paper"] = getattr(entry.paper, paper)
            cell["collision_rate"] = mean_ci95([e["summary"].get("collision_rate") for e in runs], (0.0, 1.0))
            cells.append(cell)
    return cells


def driver_cells(spec: Spec, driven: list[dict]) -> list[dict]:
    """One cell per (scripted driver, map), after the agents' cells: one run, no seeds, so a
    mean without an interval. Labelled `NAME driver`, with the task when the experiment has two."""
    tasks = {spec.task_of(name) for name in spec.rulebooks}
    order = {name: i for i, name in enumerate(spec.evaluation.maps)}
    cells = []
    for run in sorted(driven, key=lambda r: (r["task"], order.get(r["map"], 0))):
        for name, summary in run["drivers"].items():
            label = f"{name} driver" + (f" ({run['task']})" if len(tasks) > 1 else "")
            cell = {"rulebook": label, "driver": name, "task": run["task"], "map": run["map"], "seeds": []}
            cell["tasks_per_seed"] = summary["tasks"]
            for ours, _, bounds in METRICS:
                cell[ours] = {**mean_ci95([summary.get(ours)], bounds), "paper": None}
            cell["collision_rate"] = mean_ci95([summary.get("collision_rate")], (0.0, 1.0))
            cell["average_return"] = summary.get("average_reward")
            cell["return_rulebook"] = run["rulebook"]
            cells.append(cell)
    cells.sort(key=lambda c: (c["task"], list(spec.evaluation.drivers).index(c["driver"]), order.get(c["map"], 0)))
    return cells


# --- reward cost ----------------------------------------------------------------------------------
def reward_cost(spec: Spec, seed: int = 0, batch: int = 4096, repeats: int = 200, steps: int = 300) -> dict:
    """Per rulebook: its compiled kernel on one row (what one env step asks for) and per row of a
    batch of signals drawn over the inputs' ranges, next to a whole env step with that rulebook."""
    import fuzzyc
    from agents.envs import TASK_ENV_IDS, make_envs

    rng = np.random.default_rng(seed)
    out = {}
    for name, entry in spec.rulebooks.items():
        kernel = fuzzyc.compile(fuzzyc.load(entry.path))
        lo = np.array([i.range[0] for i in kernel.inputs])
        hi = np.array([i.range[1] for i in kernel.inputs])
        rows = lo + (hi - lo) * rng.random((batch, len(kernel.inputs)))
        first = [float(v) for v in rows[0]]
        one = _best_of(functools.partial(kernel.row, *first), repeats)  # the path one robot's step takes
        many = _best_of(functools.partial(kernel, rows), max(repeats // 20, 3))

        envs = make_envs(TASK_ENV_IDS[spec.training.task], 1, {"map": spec.training.map, "rulebook": str(entry.path)})
        envs.reset(seed=[seed])
        actions = rng.uniform(-1, 1, size=(steps, 1, 2)).astype(np.float32)
        start = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = envs.step(a)
            if terminated[0] or truncated[0]:
                envs.reset(seed=[seed + 1])
        step = (time.perf_counter() - start) / steps
        envs.close()
        out[name] = {
            "kernel_us_per_call": 1e6 * one,
            "kernel_ns_per_row_batched": 1e9 * many / batch,
            "env_step_us": 1e6 * step,
            "reward_share_of_step": one / step if step > 0 else None,
        }
    return out


def _best_of(fn, repeats: int) -> float:
    fn()  # warm caches
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


# --- writing ----------------------------------------------------------------------------------------
def _num(value, pattern: str) -> str:
    return "-" if value is None else pattern.format(value)


def _stat(stat: dict, pattern: str) -> str:
    if stat["mean"] is None:
        return "-"
    text = pattern.format(stat["mean"])
    if stat["ci95"] is not None:
        low, high = stat["ci95"]
        text += f" [{pattern.format(low)}, {pattern.format(high)}]"
    return text


def work_seconds(trainings: list[dict], evaluations: list[dict], driven: list[dict]) -> dict:
    """The seconds the experiment's work took as its runs recorded them, so a resumed experiment
    still reports all of it: each population's training once (its members share one wall time,
    which adds up over resumes), and every evaluation and reference-driver run, reused or not."""
    populations = {}
    for t in trainings:
        key = (t.get("population") or {}).get("dir") or f"{t['rulebook']}-{t['seed']}"
        populations[key] = max(populations.get(key, 0.0), float(t.get("wall_time_s") or 0.0))
    return {
        "training_s": sum(populations.values()),
        "evaluations_s": sum(float(e.get("wall_time_s") or 0.0) for e in evaluations),
        "drivers_s": sum(float(d.get("wall_time_s") or 0.0) for d in driven),
    }


def markdown(
    spec: Spec, cells: list[dict], trainings: list[dict], cost: dict | None, wall_s: float, work: dict | None = None
) -> str:
    lines = [
        f"# {spec.name} (profile {spec.profile})",
        "",
        f"{len(spec.seeds)} seeds ({', '.join(map(str, spec.seeds))}), {spec.evaluation.tasks} tasks per map and seed; "
        "mean over seeds with a Student-t 95 % confidence interval; path length and execution time "
        "(simulated) over the successful tasks. The paper reports one number per reward.",
        "",
        "| rulebook | map | success rate | paper | avg path length (m) | paper | avg execution time (s) | paper |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for c in cells:
        sr, pl, et = c["success_rate"], c["average_path_length_m"], c["average_execution_time_s"]
        lines.append(
            f"| {c['rulebook']} | {c['map']} | {_stat(sr, '{:.3f}')} | {_num(sr['paper'], '{:.2f}')} | "
            f"{_stat(pl, '{:.1f}')} | {_num(pl['paper'], '{:.0f}')} | {_stat(et, '{:.1f}')} | "
            f"{_num(et['paper'], '{:.0f}')} |"
        )
    drivers = [c for c in cells if "driver" in c]
    if drivers:
        lines += [
            "",
            f"The `driver` rows are scripted reference drivers ({', '.join(spec.evaluation.drivers)}; "
            "agents/drivers.py) on the same tasks: one run each, no training, so no interval. "
            "`fuzzynav probe RULEBOOK --map MAP` ranks them by a reward.",
        ]
    if cost:
        lines += [
            "",
            "Reward cost per step (the paper blames the fuzzy reward for its longer execution time):",
            "",
            "| rulebook | kernel, one call (us) | kernel, batched (ns/row) | env step (us) | reward share of a step |",
            "|---|---:|---:|---:|---:|",
        ]
        for name, c in cost.items():
            share = c["reward_share_of_step"]
            lines.append(
                f"| {name} | {c['kernel_us_per_call']:.1f} | {c['kernel_ns_per_row_batched']:.1f} | "
                f"{c['env_step_us']:.1f} | {_num(None if share is None else 100 * share, '{:.1f}')} % |"
            )
    lines += ["", "| training | episodes | steps | final average reward | wall time (s) |", "|---|---:|---:|---:|---:|"]
    for t in trainings:
        lines.append(
            f"| {t['rulebook']} seed {t['seed']} | {t['episodes']} | {t['steps']} | "
            f"{_num(t['average_reward'], '{:.2f}')} | {_num(t.get('wall_time_s'), '{:.0f}')} |"
        )
    wall = f"Experiment wall time: {wall_s:.0f} s."
    if work:
        total = sum(work.values())
        wall = (
            f"Experiment wall time: {wall_s:.0f} s in this process. Its work, as each run recorded it (over "
            f"every resume, on however many workers): {work['training_s']:.0f} s of training, "
            f"{work['evaluations_s']:.0f} s of evaluations and {work['drivers_s']:.0f} s of reference drivers, "
            f"{total:.0f} s in all ({total / 3600:.1f} h)."
        )
    lines += ["", wall]
    return "\n".join(lines) + "\n"
