"""Where each value of a `lerobot train` run comes from: a dataclass default, a preset or the command line."""

import os
import re
from pathlib import Path

import pytest

import lerobot_policy_lfs  # noqa: F401  (registers our policy types)
from lfs_lerobot.cli import main
from lfs_lerobot.cli.train import RunSettings


def sources(section) -> dict[str, tuple]:
    return {key: (setting.value, setting.source) for key, setting in section.items()}


def test_each_value_records_the_layer_it_came_from():
    settings = RunSettings({"policy": "lfs_aug", "dataset": "xarm_reach", "lr": "0.01", "seed": "3"})
    policy = sources(settings.policy)
    assert policy["type"] == ("lfs_aug", "policy preset lfs_aug")
    assert policy["augmentation"] == ("shift", "LfsAugConfig default")
    assert policy["crop_fraction"] == (0.875, "LfsAugConfig default")
    assert policy["n_obs_steps"] == (1, "dataset preset xarm_reach")  # the paper's single frame on the arm
    assert policy["lr"] == (0.01, "command line")
    training = sources(settings.training)
    assert training["batch_size"] == (256, "TrainingConfig default")
    assert training["seed"] == (3, "command line")
    protocol = sources(settings.protocol)
    assert protocol["protocol"] == ("paper", "ProtocolConfig default")
    assert protocol["epochs"] == (1, "dataset preset xarm_reach")
    assert protocol["eval_episodes"] == (20, "dataset preset xarm_reach")
    assert protocol["metric"] == ("success", "dataset preset xarm_reach")


def test_pretrained_encoder_defaults_come_from_their_config():
    policy = sources(RunSettings({"policy": "pvr_ft_aug", "dataset": "adroit_pen"}).policy)
    assert policy["augmentation"] == ("shift", "PvrFtAugConfig default")
    assert policy["crop_size"] == (224, "PvrFtAugConfig default")


def test_help_with_presets_lists_every_value_and_its_source(capsys, tmp_path):
    code = main(["train", "policy=lfs_aug", "dataset=dmc_reacher_easy", f"root={tmp_path / 'none'}",
                 "--help"])
    out = capsys.readouterr().out
    assert code == 0 and "keys:" in out
    assert "LfsAugConfig default" in out and "dataset preset dmc_reacher_easy" in out
    assert "TrainingConfig default" in out and "ProtocolConfig default" in out
    assert "schedule: needs the dataset" in out  # not collected: the presets' values only


@pytest.mark.slow
def test_explain_prints_the_schedule_and_the_command_without_training(capsys, tmp_path, tiny_reacher_dataset):
    run_dir = tmp_path / "run"
    code = main(["train", "policy=lfs", "dataset=dmc_reacher_easy", f"root={tiny_reacher_dataset}",
                 "epochs=4", "batch_size=4", f"output_dir={run_dir}", "explain=true"])
    out = capsys.readouterr().out
    assert code == 0 and not run_dir.exists()
    assert re.search(r"\n  epochs +4 +command line\n", out)
    # 24 frames / batch 4: 6 steps per epoch, an evaluation every 2 epochs
    assert "evaluated at  12, 24  (2 evaluations, protocol=paper)" in out
    assert "lerobot-train --policy.type=lfs --policy.push_to_hub=false" in out


def test_long_runs_train_the_convnet_compiled_short_ones_plain(tiny_reacher_dataset):
    from lfs_lerobot.cli.train import COMPILE_MIN_STEPS, TrainPlan

    base = {"policy": "lfs_aug", "dataset": "dmc_reacher_easy", "root": str(tiny_reacher_dataset)}
    long_run = TrainPlan({**base, "steps": str(COMPILE_MIN_STEPS)})
    assert sources(long_run.settings.policy)["compile_encoder"][0] is True
    assert "--policy.compile_encoder=true" in long_run.lerobot_train_args()
    short_run = TrainPlan({**base, "steps": str(COMPILE_MIN_STEPS - 1)})
    assert sources(short_run.settings.policy)["compile_encoder"] == (False, "LfsAugConfig default")
    assert not any("compile_encoder" in a for a in short_run.lerobot_train_args())
    # The pre-trained-encoder policies have no such field: nothing is added.
    assert "compile_encoder" not in TrainPlan({**base, "policy": "r3m", "steps": "5000"}).settings.policy


def _cpuinfo_has_bf16() -> bool:
    """Read independently of torch: the kernel's CPU flags."""
    flags = set(Path("/proc/cpuinfo").read_text().split())
    return bool(flags & {"avx512_bf16", "amx_bf16"})


@pytest.mark.skipif(not os.path.exists("/proc/cpuinfo"), reason="reads the CPU flags from /proc/cpuinfo")
def test_bf16_on_a_cpu_without_bf16_instructions_is_flagged_in_the_plan(tiny_reacher_dataset):
    from lfs_lerobot.cli.train import TrainPlan

    base = {"policy": "lfs_aug", "dataset": "dmc_reacher_easy", "root": str(tiny_reacher_dataset),
            "device": "cpu", "steps": "10"}
    lines = TrainPlan({**base, "precision": "bf16"}).plan_lines()
    warned = [line for line in lines if "precision=bf16" in line]
    assert len(warned) == (0 if _cpuinfo_has_bf16() else 1), lines
    assert not any("precision=bf16" in line for line in TrainPlan({**base, "precision": "fp32"}).plan_lines())
