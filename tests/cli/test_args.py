import pytest

from lfs_lerobot.cli import main
from lfs_lerobot.cli.args import flag_value
from lfs_lerobot.presets import PresetError


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_help_lists_keys_and_presets(capsys):
    code, out, _ = run(capsys, "train", "--help")
    assert code == 0
    for text in ("policy", "dataset", "steps", "lfs_aug", "dmc_reacher_easy", "lerobot-train"):
        assert text in out


@pytest.mark.parametrize("sub", ["collect", "train", "eval", "viz", "study"])
def test_every_subcommand_has_help(capsys, sub):
    code, out, _ = run(capsys, sub, "--help")
    assert code == 0 and "keys:" in out


def test_unknown_key_lists_the_valid_keys(capsys):
    code, _, err = run(capsys, "train", "policy=lfs_aug", "dataset=dmc_reacher_easy", "stepz=3")
    assert code == 2
    assert "Unknown key 'stepz'" in err and "steps" in err


def test_unknown_preset_lists_the_valid_presets(capsys):
    code, _, err = run(capsys, "train", "policy=lfs_nope", "dataset=dmc_reacher_easy")
    assert code == 2
    assert "lfs_nope" in err and "lfs_aug" in err


def test_unknown_subcommand(capsys):
    code, _, err = run(capsys, "fly")
    assert code == 2 and "collect, train, eval, viz, study" in err


def test_missing_dataset_names_the_collect_command(capsys, tmp_path):
    code, _, err = run(capsys, "train", "policy=lfs_aug", "dataset=dmc_reacher_easy", f"root={tmp_path}/x",
                       "image_size=64")
    assert code == 2
    assert f"lerobot collect dataset=dmc_reacher_easy image_size=64 root={tmp_path}/x" in err


def test_missing_required_key(capsys):
    code, _, err = run(capsys, "train", "policy=lfs_aug")
    assert code == 2 and "dataset=..." in err


def test_flag_values_are_draccus_syntax():
    assert flag_value(["fixed", "vil_camera"]) == "[fixed,vil_camera]"
    assert flag_value(False) == "false"
    assert flag_value(0.5) == "0.5"


def test_render_quality_selects_its_own_dataset_folder_and_is_validated():
    from lfs_lerobot.cli.resolve import default_root, env_settings

    assert default_root("dmc_reacher_easy", {"render_quality": "fast", "image_size": "84"}).name == \
        "dmc_reacher_easy-image_size84-fast"
    assert default_root("dmc_reacher_easy", {"render_quality": "default"}).name == "dmc_reacher_easy"
    assert env_settings("dmc_reacher_easy", {"render_quality": "fast"})["render_quality"] == "fast"
    with pytest.raises(PresetError, match="render_quality=ultra: valid settings are default, fast"):
        env_settings("dmc_reacher_easy", {"render_quality": "ultra"})
