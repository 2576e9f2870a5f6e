"""Training loss in the run's records: every step's loss as lerobot-train computes it, and in
protocol.json each checkpoint's mean over the steps since the previous one."""

from __future__ import annotations

import json
import re

import pytest

from lfs_lerobot import train_loss
from lfs_lerobot.cli import main

pytestmark = pytest.mark.slow


def test_protocol_records_the_mean_of_lerobot_trains_logged_losses(tmp_path, tiny_reacher_dataset, capfd):
    run = tmp_path / "run"
    # 24 frames / batch 12: 2 steps an epoch, a checkpoint every epoch; LeRobot logs every 2 steps
    assert main(["train", "policy=lfs_aug", "dataset=dmc_reacher_easy", f"root={tiny_reacher_dataset}",
                 "steps=4", "batch_size=12", "num_workers=0", "eval_every_epochs=1", "eval_episodes=1",
                 f"output_dir={run}", "device=cpu", "--log_freq=2"]) == 0
    out = capfd.readouterr()
    # LeRobot's own log lines: the loss averaged over the 2 steps since the last log, 3 decimals
    logged = [float(x) for x in re.findall(r"step:\d+ .*?loss:([0-9.]+)", out.out + out.err)]
    assert len(logged) == 2, out.err[-2000:]
    losses = train_loss.read(run)
    assert sorted(losses) == [1, 2, 3, 4]
    protocol = json.loads((run / "protocol.json").read_text())
    assert [e["step"] for e in protocol["evaluations"]] == [2, 4]
    for evaluation, lerobots in zip(protocol["evaluations"], logged, strict=True):
        assert evaluation["train_loss"] == pytest.approx(lerobots, abs=5e-4)
    assert protocol["evaluations"][1]["train_loss"] == pytest.approx((losses[3] + losses[4]) / 2)


def test_the_record_reads_back_across_a_resume_and_a_cut_line(tmp_path):
    (tmp_path / train_loss.FILE_NAME).write_text(
        '{"step": 1, "loss": 4.0}\n{"step": 2, "loss": 2.0}\n{"step": 2, "loss": 3.0}\n{"step": 3, "lo')
    losses = train_loss.read(tmp_path)  # step 2 again after a resume: the later value counts
    assert losses == {1: 4.0, 2: 3.0}
    assert train_loss.mean_between(losses, 0, 2) == 3.5 and train_loss.mean_between(losses, 2, 4) is None
    assert train_loss.read(tmp_path / "no run") == {}
