import contextlib
import importlib
import io
import re
from pathlib import Path

import pytest

import lfs_lerobot.cli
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


def listed_subcommands() -> list[str]:
    """The subcommands `lerobot --help` lists (its `subcommands:` line)."""
    shown = io.StringIO()
    with contextlib.redirect_stdout(shown):
        assert main(["--help"]) == 0
    (line,) = [line for line in shown.getvalue().splitlines() if line.startswith("subcommands: ")]
    return line.removeprefix("subcommands: ").split(", ")


LISTED = listed_subcommands()


def test_the_listing_names_every_subcommand_module():
    """Every module of lfs_lerobot/cli that defines a COMMAND is a listed subcommand, and only those."""
    folder = Path(lfs_lerobot.cli.__file__).parent
    modules = {p.stem for p in folder.glob("*.py") if re.search(r"^COMMAND = Command\(", p.read_text(), re.M)}
    assert sorted(LISTED) == sorted(modules) and {"report", "record"} <= set(LISTED)


@pytest.mark.parametrize("sub", LISTED)
def test_every_subcommand_has_help(capsys, sub):
    code, out, _ = run(capsys, sub, "--help")
    assert code == 0 and out.startswith(f"usage: lerobot {sub} key=value") and "\nkeys:\n" in out
    keys = [line.split()[0] for line in out.split("\nkeys:\n", 1)[1].split("\n\n", 1)[0].splitlines()]
    assert keys and set(keys) == set(importlib.import_module(f"lfs_lerobot.cli.{sub}").COMMAND.keys)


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
