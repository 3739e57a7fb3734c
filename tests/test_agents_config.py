"""`Config` as a pydantic model: typos and type errors are one line each; config.json files
written before the change still load."""

import json

import pytest

from agents.cli import main
from agents.config import Config, ConfigError, apply_overrides, parse_value, preset

# config.json of a run trained with the dataclass Config (the last version before pydantic), verbatim
CONFIG_JSON_2026_12 = """\
{
 "actor_hidden": [
  50,
  50
 ],
 "actor_lr": 0.0001,
 "average_window": 50,
 "batch_size": 128,
 "buffer_size": 1000000,
 "checkpoint_every": 100,
 "critic_hidden": [
  50,
  25
 ],
 "critic_lr": 0.001,
 "critic_style": "two_path",
 "env_id": "sim:fuzzynav/Avoid-v0",
 "env_kwargs": {
  "map": "simple",
  "rulebook": "runs/x/rulebook.fz"
 },
 "episodes": 300,
 "gamma": 0.995,
 "grad_clip": 1.0,
 "grad_clip_method": "per_parameter",
 "l2": 0.0001,
 "learning_starts": 128,
 "noise": "ou",
 "noise_sigma": 0.1,
 "noise_sigma_decay": 1e-05,
 "noise_sigma_min": 0.0,
 "num_envs": 1,
 "ou_mean_attraction": 0.15,
 "ou_sample_time": 0.1,
 "preset": "matlab",
 "random_steps": 0,
 "save_buffer": true,
 "seed": 0,
 "steps": null,
 "stop_average_reward": null,
 "tau": 0.001,
 "torch_threads": 1,
 "updates_per_step": 1
}
"""


def test_a_config_json_written_by_the_dataclass_version_loads_unchanged():
    stored = json.loads(CONFIG_JSON_2026_12)
    config = Config.from_dict(stored)
    loaded = config.to_dict()
    assert {k: v for k, v in loaded.items() if k in stored} == stored
    # fields added since take their defaults, which keep the old behaviour
    assert {k: loaded[k] for k in loaded.keys() - stored.keys()} == {
        "actor_preactivation_l2": 0.0,
        "eval_every": 0,  # no evaluations during training
        "eval_episodes": 20,
        "eval_seed": 2024,
    }
    assert (config.preset, config.critic_style, config.env_kwargs["map"], config.steps) == (
        "matlab",
        "two_path",
        "simple",
        None,
    )


def test_old_preset_name_and_the_presets_still_build():
    assert preset("default").preset == "large" and preset("default").actor_hidden == [256, 256]
    assert preset("matlab").actor_hidden == [50, 50]


@pytest.mark.parametrize(
    "setting, words",
    [
        ("batch_sise=3", ["unknown config key 'batch_sise', did you mean 'batch_size'"]),
        ("batch_size=many", ["batch_size", "valid integer", "'many'"]),
        ("noise=pink", ["noise", "'ou', 'gaussian' or 'none'", "'pink'"]),
        ("tau=0", ["tau", "greater than 0"]),
        ("actor_hidden=[64,-1]", ["actor_hidden", "greater than or equal to 1"]),
        ("buffer_size=3", ["buffer_size must be >= batch_size"]),
    ],
)
def test_bad_settings_are_one_line(setting, words, tmp_path, capsys):
    code = main(["train", "--env", "Pendulum-v1", "--out", str(tmp_path / "run"), "--set", setting, "--no-progress"])
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 1 and len(lines) == 1 and lines[0].startswith("fuzzynav: error:"), err
    for word in words:
        assert word in lines[0], lines[0]
    assert not (tmp_path / "run").exists()  # refused before the run directory is made


def test_values_are_typed_by_the_model():
    config = preset("matlab")
    assert parse_value(config, "actor_lr", "1e-3") == 1e-3  # YAML reads 1e-3 as a string
    assert parse_value(config, "episodes", "2.0") == 2 and parse_value(config, "steps", "null") is None
    with pytest.raises(ConfigError, match="save_buffer: input should be a valid boolean"):
        parse_value(config, "save_buffer", "maybe")
    with pytest.raises(ConfigError, match="unknown config key 'gama', did you mean 'gamma'"):
        apply_overrides(config, {"gama": 0.9})
    with pytest.raises(ConfigError, match="unknown config key 'gama'"):
        Config.from_dict({**config.to_dict(), "gama": 0.9})
    with pytest.raises(Exception, match="frozen"):
        config.gamma = 0.5
