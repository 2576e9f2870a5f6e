import pytest

from lfs_lerobot.oracles.factory import ORACLE_KINDS, make_oracle
from lfs_lerobot.presets import PresetError, load_preset, preset_dir, preset_names


@pytest.mark.parametrize("kind", ["dataset", "policy"])
def test_presets_are_found(kind):
    assert len(preset_names(kind)) >= 9, f"{kind} presets missing from {preset_dir(kind)}"


@pytest.mark.parametrize("name", preset_names("dataset"))
def test_every_dataset_preset_configures_its_env_and_names_an_oracle_or_a_recording(name):
    """The env fields are accepted by the EnvConfig they name (an unknown or misspelled field fails
    here), and the oracle kind by make_oracle's table."""
    from lfs_lerobot.envs.factory import make_env_config
    from lfs_lerobot.plugin import register_all

    register_all()  # the lfs_xarm_sim env type
    preset = load_preset("dataset", name)
    config = make_env_config(preset["env"])
    for key, value in preset["env"].items():
        assert getattr(config, key) == (value if key != "cameras" else list(value)), key
    if "oracle" in preset:
        assert preset["oracle"]["kind"] in ORACLE_KINDS
        assert preset["oracle"].get("task", preset["env"]["task"]) == preset["env"]["task"]
    else:
        assert set(preset["record"]) <= {"robot", "teleop", "episodes"}


@pytest.mark.parametrize("kind", ["mppi", "distilled"])
def test_the_removed_oracle_kinds_are_refused(kind):
    assert kind not in ORACLE_KINDS
    with pytest.raises(ValueError, match=f"Unknown oracle kind '{kind}'. Valid kinds: reacher_ik, dapg, sac"):
        make_oracle({"kind": kind, "task": "walker_stand"})


@pytest.mark.parametrize("name", preset_names("policy"))
def test_every_policy_preset_configures_its_policy_type(name):
    from lerobot.policies.factory import make_policy_config

    import lerobot_policy_lfs  # noqa: F401

    fields = load_preset("policy", name)["policy"]
    config = make_policy_config(fields.pop("type"), **fields)  # an unknown field raises here
    for key, value in fields.items():
        assert getattr(config, key) == value, key


def test_unknown_preset_lists_the_valid_ones():
    with pytest.raises(PresetError) as error:
        load_preset("dataset", "no_such_task")
    assert "no_such_task" in str(error.value)
    assert "dmc_reacher_easy" in str(error.value)


def test_load_preset_returns_a_copy():
    first = load_preset("dataset", "dmc_reacher_easy")
    first["env"]["image_size"] = 1
    assert load_preset("dataset", "dmc_reacher_easy")["env"]["image_size"] == 256


def test_policy_presets_name_a_registered_type():
    from lerobot.configs.policies import PreTrainedConfig

    import lerobot_policy_lfs  # noqa: F401

    for name in preset_names("policy"):
        assert load_preset("policy", name)["policy"]["type"] in PreTrainedConfig.get_known_choices()


def test_presets_hold_only_what_differs_from_the_defaults():
    """The config dataclasses are the one home of each default: a preset that repeats one is stale."""
    from lerobot.configs.policies import PreTrainedConfig

    import lerobot_policy_lfs  # noqa: F401
    from lfs_lerobot.cli.train import EVAL_SECTION, TrainingConfig, defaults
    from lfs_lerobot.protocol import ProtocolConfig

    run_defaults = defaults(TrainingConfig) | defaults(ProtocolConfig)
    for kind in ("policy", "dataset"):
        for name in preset_names(kind):
            preset = load_preset(kind, name)
            policy = {k: v for k, v in preset.get("policy", {}).items() if k != "type"}
            if "type" in preset.get("policy", {}):
                policy_defaults = defaults(PreTrainedConfig.get_choice_class(preset["policy"]["type"]))
                repeated = {k for k, v in policy.items() if policy_defaults.get(k) == v}
                assert not repeated, f"{kind} preset {name} repeats the defaults of {sorted(repeated)}"
            evaluation = {EVAL_SECTION[k]: v for k, v in preset.get("eval", {}).items()}
            sections = {**preset.get("train", {}), **evaluation}
            repeated = {k for k, v in sections.items() if k in run_defaults and run_defaults[k] == v}
            assert not repeated, f"{kind} preset {name} repeats the defaults of {sorted(repeated)}"
