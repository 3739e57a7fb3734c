"""The experiment file: YAML -> a validated, frozen `Spec` with a profile merged in.

Paths (rulebooks, map files) are relative to the YAML file. Every mistake is one `SpecError`
line naming `file:line`, where the YAML says where the bad value sits.
"""

from __future__ import annotations

import copy
import warnings
from pathlib import Path
from typing import Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from agents.config import DEFAULT_PRESET, ConfigError, apply_overrides, preset

BUILTIN_MAPS = ("simple", "complex", "office")


class SpecError(ValueError):
    """A bad experiment file; one line for the CLI."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class PaperValues(_Strict):
    """The paper's single numbers for this reward (SPEC section 4), shown beside ours."""

    success_rate: float | None = None
    path_length_m: float | None = None
    execution_time_s: float | None = None


class RulebookEntry(_Strict):
    path: Path
    paper: PaperValues = PaperValues()
    task: Literal["avoid", "goal"] | None = None
    """the task this reward trains and is evaluated on; default training.task."""


class Training(_Strict):
    map: str = "simple"
    task: Literal["avoid", "goal"] = "avoid"
    preset: str = DEFAULT_PRESET
    episodes: int | None = Field(None, ge=1)
    steps: int | None = Field(None, ge=1)
    checkpoint_every: int = Field(25, ge=0)
    population_size: int | None = Field(None, ge=1)
    """agents per population (one process trains them in one batched update); default: the
    trainings spread over one population per worker (agents.experiment.packing)."""
    config: dict = {}
    """overrides of agents.config.Config fields (same keys as `fuzzynav train --set`)."""


class MapEntry(_Strict):
    map: str
    """a built-in name (simple, complex, office, random:SEED) or a ROS map YAML path."""
    optional: bool = False
    """a missing file is skipped with a warning instead of an error."""


class Evaluation(_Strict):
    tasks: int = Field(6000, ge=1)
    seed: int = 12345
    num_envs: int = Field(64, ge=1)
    trajectories: int = Field(20, ge=0)
    maps: dict[str, MapEntry | str]
    drivers: list[str] = ["reflex"]
    """scripted reference drivers (agents.drivers) run on the same tasks: rows to beat."""
    checkpoint: Literal["last", "best"] = "last"
    """which actor of each training is evaluated: its last, or its best.pt (the best mean return
    of the evaluations during training: needs `eval_every` in training.config)."""

    @field_validator("maps")
    @classmethod
    def _some_maps(cls, maps):
        if not maps:
            raise ValueError("needs at least one map")
        return maps

    @field_validator("drivers")
    @classmethod
    def _known_drivers(cls, drivers):
        from agents.drivers import resolve

        return [resolve(d) for d in drivers]  # ValueError: pydantic's, with the file and line


class Spec(_Strict):
    name: str
    description: str = ""
    rulebooks: dict[str, RulebookEntry]
    seeds: list[int] = Field(min_length=1)
    training: Training
    evaluation: Evaluation
    trajectories_map: str = "office"
    """the map whose sample trajectories the experiment's pictures show."""
    profiles: dict[str, dict] = {}
    default_profile: str | None = None
    """the profile run when none is asked for (None: the file's settings as they stand)."""
    profile: str = "default"
    source: Path = Path(".")

    @field_validator("seeds")
    @classmethod
    def _distinct(cls, seeds):
        if len(set(seeds)) != len(seeds):
            raise ValueError("seeds must be distinct")
        return seeds

    def task_of(self, rulebook: str) -> str:
        """The task a rulebook of this experiment trains and is evaluated on."""
        return self.rulebooks[rulebook].task or self.training.task

    def maps(self) -> dict[str, str]:
        """name -> map argument for the env, optional missing files left out."""
        return {name: (e.map if isinstance(e, MapEntry) else e) for name, e in self.evaluation.maps.items()}


def load(path: str | Path, profile: str | None = None, overrides: dict | None = None) -> Spec:
    """Read, merge the profile (and `overrides`, for tests) over the base, validate, resolve paths."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise SpecError(f"cannot read experiment file {path}: {error.strerror}") from None
    try:
        node = yaml.compose(text)
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f"{path}:{mark.line + 1}" if mark is not None else str(path)
        raise SpecError(f"{where}: not valid YAML: {getattr(error, 'problem', None) or error}") from None
    if not isinstance(data, dict):
        raise SpecError(f"{path}:1: an experiment file is a mapping (name, rulebooks, seeds, training, evaluation)")
    where = _Locator(path, node)

    profiles = data.get("profiles") or {}
    if profile in (None, "default"):
        profile = data.get("default_profile") or profile
        if profile not in (None, "default") and (not isinstance(profiles, dict) or profile not in profiles):
            raise SpecError(f"{where.at(('default_profile',))}: default_profile {profile!r} is not among the profiles")
    if profile not in (None, "default"):
        if not isinstance(profiles, dict) or profile not in profiles:
            names = ", ".join(["default", *profiles]) if isinstance(profiles, dict) else "default"
            raise SpecError(f"{path}: no profile {profile!r}; profiles: {names}")
        merged = _merge(data, profiles[profile] or {})
        prefix = ("profiles", profile)
    else:
        merged, prefix = data, None
    if overrides:
        merged = _merge(merged, overrides)
    merged = {**merged, "profile": profile or "default", "source": str(path.resolve())}

    try:
        spec = Spec.model_validate(merged)
    except ValidationError as error:
        first = error.errors()[0]
        loc = tuple(str(p) for p in first["loc"])
        field = ".".join(loc) or "(top)"
        raise SpecError(f"{where.at(loc, prefix)}: {field}: {first['msg']}") from None
    _check_training(spec, where, prefix)
    return _resolve(spec, path.resolve().parent, where, prefix)


def _merge(base: dict, top: dict) -> dict:
    """Deep merge: mappings merge key by key, anything else in `top` replaces."""
    out = copy.deepcopy(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict) and key != "maps":
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _check_training(spec: Spec, where: _Locator, prefix) -> None:
    t = spec.training
    if t.episodes is None and t.steps is None:
        raise SpecError(f"{where.at(('training',), prefix)}: training needs a budget: episodes or steps")
    try:
        config = apply_overrides(preset(t.preset), t.config)
    except ConfigError as error:
        key = "preset" if "preset" in str(error) else "config"
        raise SpecError(f"{where.at(('training', key), prefix)}: training.{key}: {error}") from None
    if spec.evaluation.checkpoint == "best" and not config.eval_every:
        raise SpecError(
            f"{where.at(('evaluation', 'checkpoint'), prefix)}: evaluation.checkpoint: best needs evaluations "
            "during training: set training.config.eval_every (env steps between them, e.g. 10000)"
        )


def _resolve(spec: Spec, base: Path, where: _Locator, prefix) -> Spec:
    rulebooks = {}
    for name, entry in spec.rulebooks.items():
        file = (base / entry.path).resolve()
        if not file.is_file():
            raise SpecError(f"{where.at(('rulebooks', name), prefix)}: rulebook {name}: no file {file}")
        rulebooks[name] = entry.model_copy(update={"path": file})
    maps = {}
    for name, entry in spec.evaluation.maps.items():
        entry = entry if isinstance(entry, MapEntry) else MapEntry(map=entry)
        if _is_path(entry.map):
            file = (base / entry.map).resolve()
            if not file.is_file():
                if entry.optional:
                    warnings.warn(f"map {name}: no file {file}; skipped (optional)", stacklevel=2)
                    continue
                raise SpecError(f"{where.at(('evaluation', 'maps', name), prefix)}: map {name}: no file {file}")
            entry = entry.model_copy(update={"map": str(file)})
        maps[name] = entry
    if not maps:
        raise SpecError(f"{where.at(('evaluation', 'maps'), prefix)}: no test map left to evaluate on")
    training_map = spec.training.map
    if _is_path(training_map):
        file = (base / training_map).resolve()
        if not file.is_file():
            raise SpecError(f"{where.at(('training', 'map'), prefix)}: training map: no file {file}")
        training_map = str(file)
    return spec.model_copy(
        update={
            "rulebooks": rulebooks,
            "evaluation": spec.evaluation.model_copy(update={"maps": maps}),
            "training": spec.training.model_copy(update={"map": training_map}),
        }
    )


def _is_path(map_arg: str) -> bool:
    return map_arg not in BUILTIN_MAPS and not map_arg.startswith("random:")


class _Locator:
    """file:line of a key path in the composed YAML (pyyaml marks are 0-based)."""

    def __init__(self, path: Path, node):
        self.path = path
        self.node = node

    def at(self, loc: tuple, prefix: tuple | None = None) -> str:
        if prefix:  # the value came from the profile when the profile names it
            line, depth = self._line(prefix + loc)
            if depth > len(prefix):
                return f"{self.path}:{line}"
        line, _ = self._line(loc)
        return f"{self.path}:{line}" if line is not None else str(self.path)

    def _line(self, loc) -> tuple[int | None, int]:
        node, found, depth = self.node, None, 0
        for key in loc:
            if isinstance(node, yaml.MappingNode):
                match = [(k, v) for k, v in node.value if k.value == str(key)]
                if not match:
                    continue  # pydantic's union labels (e.g. 'MapEntry') are not in the file
                found = match[0][0].start_mark.line + 1
                node = match[0][1]
            elif isinstance(node, yaml.SequenceNode) and str(key).isdigit() and int(key) < len(node.value):
                node = node.value[int(key)]
                found = node.start_mark.line + 1
            else:
                break
            depth += 1
        return found, depth
