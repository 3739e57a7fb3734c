"""Every knob of a training run, as one flat pydantic model (cleanrl style).

A run is fully described by a `Config`: presets fill it, a YAML/JSON file and `--set key=value`
override single fields, and `config.json` in the run directory stores it back. The types and
bounds below are the whole of the checking: a wrong key or value is one `ConfigError` line.
"""

from __future__ import annotations

import difflib
import json
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError, model_validator

Positive = Annotated[int, Field(ge=1)]


class Config(BaseModel):
    # frozen: a run's config is a value (copies with changes come from apply_overrides)
    model_config = ConfigDict(extra="forbid", frozen=True)

    # --- the environment -------------------------------------------------------------------
    env_id: str = "sim:fuzzynav/Avoid-v0"
    """gymnasium id of the environment (any env with Box observation and action spaces)."""
    env_kwargs: dict[str, Any] = Field(default_factory=dict)
    """keyword arguments for `gymnasium.make` / `make_vec` (for fuzzynav: `map`, `rulebook`)."""
    num_envs: Positive = 1
    """sub-environments stepped together; 1 reproduces MATLAB and makes resume exact."""

    # --- budget and stopping -----------------------------------------------------------------
    seed: int = 0
    """the one seed every random stream of the run is derived from."""
    episodes: Positive | None = 2000
    """stop after this many finished episodes (None: no episode limit)."""
    steps: Positive | None = None
    """stop after this many environment steps, summed over sub-envs (None: no step limit)."""
    average_window: Positive = 50
    """episodes in the moving average of the episode reward (MATLAB's ScoreAveragingWindowLength)."""
    stop_average_reward: float | None = None
    """stop once the windowed average reward reaches this (MATLAB's StopTrainingValue); None: never."""

    # --- networks (see agents/networks.py) ---------------------------------------------------
    actor_hidden: list[Positive] = Field(default_factory=lambda: [256, 256])
    """hidden widths of the actor, ReLU between, tanh on the output."""
    critic_style: Literal["concat", "two_path"] = "concat"
    """'concat': one MLP over [obs, action]; 'two_path': MATLAB's state and action paths added."""
    critic_hidden: list[Positive] = Field(default_factory=lambda: [256, 256])
    """'concat': hidden widths. 'two_path': the state path (ReLU between, last layer linear)."""

    # --- optimisation -------------------------------------------------------------------------
    actor_lr: float = 3e-4
    """Adam learning rate of the actor."""
    critic_lr: float = 3e-4
    """Adam learning rate of the critic."""
    l2: float = 0.0
    """L2 regularisation factor on weights (not biases), added to the gradient as MATLAB does."""
    actor_preactivation_l2: Annotated[float, Field(ge=0.0)] = 0.0
    """lambda in the actor's loss -mean Q(s, mu(s)) + lambda * mean ||z||^2, z its output before
    tanh: holds z out of tanh's flat tails, where the policy gradient vanishes and the actor can
    freeze at a corner of the action box (docs/results.md); 0: MATLAB's loss."""
    grad_clip: float = 0.0
    """gradient threshold; 0 disables clipping."""
    grad_clip_method: Literal["per_parameter", "global"] = "per_parameter"
    """'per_parameter' (MATLAB's l2norm: each tensor's norm clipped) or 'global' (one norm)."""
    gamma: Annotated[float, Field(ge=0.0, le=1.0)] = 0.99
    """discount factor."""
    tau: Annotated[float, Field(gt=0.0, le=1.0)] = 5e-3
    """target smoothing factor: target <- tau * online + (1 - tau) * target."""
    batch_size: Positive = 256
    """minibatch size of each gradient step."""
    buffer_size: Positive = 1_000_000
    """replay buffer capacity in transitions."""
    updates_per_step: int = 1
    """gradient steps per vector-env step."""
    random_steps: int = 5000
    """warm-up: env steps with uniform random actions before the actor acts."""
    learning_starts: int = 5000
    """env steps before the first gradient step (at least one minibatch is always required)."""

    # --- exploration ----------------------------------------------------------------------------
    noise: Literal["ou", "gaussian", "none"] = "gaussian"
    """'ou' (MATLAB's Ornstein-Uhlenbeck), 'gaussian' or 'none'."""
    noise_sigma: float = 0.1
    """noise scale; for 'ou' this is MATLAB's 'Variance', which multiplies randn (a std dev)."""
    noise_sigma_decay: float = 0.0
    """per-step decay: sigma <- sigma * (1 - decay) (MATLAB's VarianceDecayRate)."""
    noise_sigma_min: float = 0.0
    """floor for the decayed sigma (MATLAB's VarianceMin)."""
    ou_mean_attraction: float = 0.15
    """OU mean attraction constant (MATLAB default 0.15)."""
    ou_sample_time: float = 0.1
    """OU sample time in seconds (the agent's sample time, 0.1 s in the example)."""

    # --- bookkeeping ---------------------------------------------------------------------------
    checkpoint_every: int = 100
    """episodes between checkpoints (0: only the final one)."""
    eval_every: Annotated[int, Field(ge=0)] = 0
    """env steps between evaluations of the deterministic actor on `eval_episodes` tasks of the
    training env; the actor with the best mean return so far is kept as the run's best.pt (SB3's
    EvalCallback with best_model_save_path). 0: never."""
    eval_episodes: Positive = 20
    """tasks per evaluation during training, the same ones each time."""
    eval_seed: int = 2024
    """seed of those tasks' starts: not `fuzzynav evaluate`'s 12345, so the tasks that pick the
    best actor are not the ones that report it."""
    save_buffer: bool = True
    """keep the replay buffer in checkpoints (needed for an exact resume; can be large)."""
    torch_threads: Positive = 1
    """intra-op torch threads, set by the process that trains (`fuzzynav train`, an experiment's
    worker), not by `train()`; 1 because two threads next to a busy process run ~50x slower."""
    preset: str = "large"
    """name of the preset this config started from (informational)."""

    @model_validator(mode="after")
    def _consistent(self) -> Config:
        if self.buffer_size < self.batch_size:
            raise ValueError("buffer_size must be >= batch_size")
        if self.critic_style == "two_path" and not self.critic_hidden:
            raise ValueError("two_path needs critic_hidden")
        return self

    def to_dict(self) -> dict[str, Any]:
        return self.model_dump()

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Config:
        """A stored config (config.json, a checkpoint's), checked like any other."""
        try:
            return cls.model_validate(data)
        except ValidationError as error:
            raise ConfigError(_message(error)) from None


class ConfigError(ValueError):
    """A bad preset name, key or value; the CLI prints it as one line."""


def _message(error: ValidationError) -> str:
    """pydantic's errors as one line: the key, what is wrong, what was given; unknown keys with
    the nearest known one."""
    parts = []
    for item in error.errors():
        key = ".".join(str(p) for p in item["loc"])
        if item["type"] == "extra_forbidden":
            close = difflib.get_close_matches(key, Config.model_fields, n=1)
            parts.append(f"unknown config key {key!r}" + (f", did you mean {close[0]!r}" if close else ""))
        elif not key:  # a check across fields
            parts.append(item["msg"].removeprefix("Value error, "))
        else:
            parts.append(f"{key}: {item['msg'][:1].lower()}{item['msg'][1:]} (got {item['input']!r})")
    return "; ".join(parts)


PRESETS: dict[str, dict[str, Any]] = {
    # The MathWorks example's agent, SPEC section 3.
    "matlab": dict(
        actor_hidden=[50, 50],
        critic_style="two_path",
        critic_hidden=[50, 25],
        actor_lr=1e-4,
        critic_lr=1e-3,
        l2=1e-4,
        grad_clip=1.0,
        grad_clip_method="per_parameter",
        gamma=0.995,
        tau=1e-3,
        batch_size=128,
        buffer_size=1_000_000,
        random_steps=0,
        learning_starts=128,
        noise="ou",
        noise_sigma=0.1,
        noise_sigma_decay=1e-5,
        episodes=10000,
    ),
    # Larger networks and the modern DDPG/TD3 defaults (the field defaults above). On fuzzynav
    # it learned less than "matlab" in the same steps (README, Results), so it is not the
    # default there; on Pendulum it is the benchmark's configuration.
    "large": dict(),
}


DEFAULT_PRESET = "matlab"
"""What `fuzzynav train` and experiments start from: the MathWorks agent learned more on fuzzynav
(0.55 vs 0.42 success on the simple map, fuzzy reward, 3 seeds of 40 000 steps each)."""


def preset(name: str) -> Config:
    if name == "default":  # run directories and experiment files written before the rename
        name = "large"
    if name not in PRESETS:
        raise ConfigError(f"unknown preset {name!r}; choose from {', '.join(PRESETS)}")
    return Config(**PRESETS[name], preset=name)


def _known(key: str) -> None:
    if key not in Config.model_fields:
        close = difflib.get_close_matches(key, Config.model_fields, n=1)
        raise ConfigError(f"unknown config key {key!r}" + (f", did you mean {close[0]!r}" if close else ""))


def split_setting(item: str, option: str) -> tuple[str, str]:
    """`KEY=VALUE` of a command-line option (`--set`, `--env-arg`) as (key, value text); a key's
    hyphens read as underscores. ConfigError naming the option for an item without one."""
    key, sep, value = item.partition("=")
    if not sep or not key.strip():
        raise ConfigError(f"{option} needs KEY=VALUE, got {item!r}")
    return key.strip().replace("-", "_"), value


def yaml_value(text: str) -> Any:
    """A command-line value read by YAML's rules (1e-3, null, [1,2], log); text YAML cannot read
    stays text."""
    import yaml

    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def parse_value(config: Config, key: str, text: str) -> Any:
    """The text of `--set key=value` as the field's type (YAML rules: 1e-3, null, [1,2]); the
    checks across fields wait for `apply_overrides`, as a later `--set` may fix them."""
    _known(key)
    value = yaml_value(text)
    field = Config.model_fields[key]
    kind = Annotated[(field.annotation, *field.metadata)] if field.metadata else field.annotation
    try:
        return TypeAdapter(kind).validate_python(value)
    except ValidationError as error:
        first = error.errors()[0]
        raise ConfigError(f"{key}: {first['msg'][:1].lower()}{first['msg'][1:]} (got {value!r})") from None


def apply_overrides(config: Config, overrides: dict[str, Any]) -> Config:
    """A copy with the overrides, every field checked (types, bounds, the checks across fields)."""
    for key in overrides:
        _known(key)
    return Config.from_dict({**config.to_dict(), **overrides})


def extended_budget(counters: dict, episodes: int | None, steps: int | None) -> dict[str, Any]:
    """The overrides of a resume asked for `episodes` / `steps` more than a run's `counters` show
    (none when neither is given: the run keeps its own budget)."""
    if episodes is None and steps is None:
        return {}
    return {
        "episodes": None if episodes is None else counters["episodes"] + episodes,
        "steps": None if steps is None else counters["global_step"] + steps,
    }


def load_file(path: str | Path) -> dict[str, Any]:
    """Read a YAML or JSON config file into a mapping of overrides."""
    import yaml

    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise ConfigError(f"cannot read config file {path}: {error.strerror}") from None
    try:
        data = json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)
    except json.JSONDecodeError as error:
        raise ConfigError(f"config file {path} is not valid JSON: {error.msg} at line {error.lineno}") from None
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(error, "problem", None) or "syntax error"
        raise ConfigError(f"config file {path} is not valid YAML: {problem}{where}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"config file {path} must hold a mapping of keys to values")
    return data
