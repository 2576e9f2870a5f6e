"""The Hub round trip with LeRobot's own mechanisms, offline (HF_HUB_OFFLINE=1; docs/hub.md).

A dataset and a policy laid into the caches exactly where a download puts them load by repo id: the
dataset in LeRobot's revision-safe cache `$HF_LEROBOT_HOME/hub` (tag v3.0, which LeRobot's push sets and
its download reads), the policy in huggingface_hub's `$HF_HUB_CACHE` (revision main, which
PreTrainedPolicy.from_pretrained reads). The push flags reach LeRobot's commands; pushing itself needs
the Hub, which this offline machine cannot reach, so the push calls are recorded, not made.
"""

from __future__ import annotations

import json
import shlex
import shutil
from pathlib import Path

import pytest
from hub_cache import put_in_hub_cache
from support import fails, read_rrd

from lfs_lerobot import hub
from lfs_lerobot.cli import main
from lfs_lerobot.cli.record import RecordPlan
from lfs_lerobot.cli.resolve import dataset_repo_id, resolve_dataset
from lfs_lerobot.cli.train import lerobot_train_args

TINY = ["image_size=32", "episode_length=12", "render_quality=fast"]


@pytest.fixture
def caches(tmp_path, monkeypatch):
    """Fresh Hugging Face homes for this test: LeRobot's ($HF_LEROBOT_HOME), huggingface_hub's
    ($HF_HOME, $HF_HUB_CACHE); offline; no $HF_USER."""
    homes = {"HF_LEROBOT_HOME": tmp_path / "lerobot", "HF_HOME": tmp_path / "hf",
             "HF_HUB_CACHE": tmp_path / "hf" / "hub"}
    for name, path in homes.items():
        path.mkdir(parents=True, exist_ok=True)
        monkeypatch.setenv(name, str(path))
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    monkeypatch.delenv("HF_USER", raising=False)
    return homes


def cached_dataset(folder: Path, caches: dict[str, Path], repo_id: str) -> Path:
    """`folder` as LeRobotDataset(repo_id) downloads it: a snapshot in $HF_LEROBOT_HOME/hub at tag v3.0."""
    return put_in_hub_cache(folder, caches["HF_LEROBOT_HOME"] / "hub", repo_id, "dataset", ("v3.0",))


def printed_command(out: str, script: str) -> list[str]:
    line = next(x for x in out.splitlines() if x.strip().startswith(f"{script} ") or f" {script} " in x)
    words = shlex.split(line)
    return words[words.index(script) + 1:]


# ----------------------------------------------------------------------------- repo ids, push flags


def test_default_repo_ids_are_in_the_users_namespace_else_local(caches, monkeypatch, capsys):
    assert dataset_repo_id("dmc_reacher_easy", {}) == "local/dmc_reacher_easy"
    monkeypatch.setenv("HF_USER", "alice")
    assert dataset_repo_id("dmc_reacher_easy", {}) == "alice/dmc_reacher_easy"
    # the repo is named like the dataset's folder, overrides included; repo_id= wins
    assert dataset_repo_id("dmc_reacher_easy", {"image_size": "64"}) == "alice/dmc_reacher_easy-image_size64"
    assert dataset_repo_id("dmc_reacher_easy", {"repo_id": "bob/x"}, push=True) == "bob/x"
    plan = RecordPlan({"task": "reach", "root": str(caches["HF_LEROBOT_HOME"] / "d"), "push": "true"})
    assert plan.repo_id == "alice/xarm_reach"
    monkeypatch.delenv("HF_USER")
    # a push needs a namespace: one line, before anything runs
    line = fails(capsys, "collect", "dataset=dmc_reacher_easy", "push=true")
    assert "push=true needs a Hub namespace" in line and "repo_id=" in line and "HF_USER" in line
    line = fails(capsys, "record", "task=reach", "push=true", f"root={caches['HF_LEROBOT_HOME'] / 'd'}")
    assert "push=true needs a Hub namespace" in line
    assert not (caches["HF_LEROBOT_HOME"] / "d").exists()


def test_push_flags_reach_lerobot_train(tiny_reacher_dataset, tmp_path, caches, monkeypatch, capsys):
    values = {"policy": "lfs_aug", "dataset": "dmc_reacher_easy", "root": str(tiny_reacher_dataset),
              "steps": "2", "output_dir": str(tmp_path / "run")}
    plain = lerobot_train_args(values)
    assert "--policy.push_to_hub=false" in plain and not any(a.startswith("--policy.repo_id") for a in plain)
    assert "--dataset.repo_id=local/dmc_reacher_easy" in plain  # not lfs/
    pushed = lerobot_train_args({**values, "push": "true", "repo_id": "alice/reacher_policy"})
    assert "--policy.push_to_hub=true" in pushed and "--policy.repo_id=alice/reacher_policy" in pushed
    assert "--policy.push_to_hub=false" not in pushed
    monkeypatch.setenv("HF_USER", "carol")  # the default: the run folder's name in $HF_USER's namespace
    assert "--policy.repo_id=carol/run" in lerobot_train_args({**values, "push": "true"})

    # The printed LeRobot command carries them (explain=true prints it without running anything).
    args = [f"{k}={v}" for k, v in values.items()]
    assert main(["train", *args, "push=true", "repo_id=alice/reacher_policy", "explain=true"]) == 0
    command = printed_command(capsys.readouterr().out, "lerobot-train")
    assert "--policy.push_to_hub=true" in command and "--policy.repo_id=alice/reacher_policy" in command

    # Offline, a push is refused before training starts; repo_id= alone means nothing to train.
    line = fails(capsys, "train", *args, "push=true", "repo_id=alice/reacher_policy")
    assert "HF_HUB_OFFLINE" in line and not (tmp_path / "run").exists()
    assert "add push=true" in fails(capsys, "train", *args, "repo_id=alice/reacher_policy")


def test_collect_pushes_with_lerobots_push_to_hub(tiny_reacher_dataset, tmp_path, caches, monkeypatch,
                                                  capsys):
    """`push=true` on collect calls LeRobot's LeRobotDataset.push_to_hub on the finished folder, our
    meta/lfs_lerobot.json in it (recorded here: the Hub is not reachable)."""
    from lerobot.datasets import LeRobotDataset

    pushes = []

    def push_to_hub(self, *args, **kwargs):
        pushes.append({"repo_id": self.repo_id, "root": Path(self.root),
                       "ours": (Path(self.root) / "meta" / "lfs_lerobot.json").is_file()})

    monkeypatch.setattr(LeRobotDataset, "push_to_hub", push_to_hub)
    root = tmp_path / "reacher"
    shutil.copytree(tiny_reacher_dataset, root)
    args = ["collect", "dataset=dmc_reacher_easy", f"root={root}", *TINY, "episodes=2", "action_noise=0",
            "workers=1", "push=true", "repo_id=alice/tiny_reacher"]
    assert "HF_HUB_OFFLINE" in fails(capsys, *args) and not pushes  # refused offline, before collecting
    monkeypatch.setattr(hub, "offline", lambda: False)  # as online; the push itself is the recorder above
    assert main(args) == 0  # the dataset is complete already: nothing to collect, then the push
    assert pushes == [{"repo_id": "alice/tiny_reacher", "root": root, "ours": True}]
    assert "huggingface.co/datasets/alice/tiny_reacher" in capsys.readouterr().out


def test_record_pushes_after_writing_its_metadata(tmp_path, caches, monkeypatch):
    """lerobot-record would push before meta/lfs_lerobot.json exists: it gets --dataset.push_to_hub=false
    and the dataset id, and `lerobot record` pushes afterwards with the same LeRobot call
    (tests/robot/test_record_hub.py runs that)."""
    monkeypatch.setenv("HF_USER", "alice")
    plan = RecordPlan({"task": "pick", "root": str(tmp_path / "d"), "push": "true"})
    args = plan.lerobot_record_args()
    assert "--dataset.repo_id=alice/xarm_pick" in args and "--dataset.push_to_hub=false" in args
    assert plan.push


# ----------------------------------------------------------------------------- datasets by repo id


def test_datasets_resolve_by_repo_id_where_lerobot_keeps_them(tiny_reacher_dataset, tmp_path, caches,
                                                              capsys):
    snapshot = cached_dataset(tiny_reacher_dataset, caches, "alice/reacher")
    ref = resolve_dataset({"dataset": "alice/reacher"})
    assert ref.root == snapshot and ref.repo_id == "alice/reacher" and ref.name == "dmc_reacher_easy"
    assert ref.metadata["env"]["image_size"] == 32
    # LeRobot looks at $HF_LEROBOT_HOME/<repo_id> first: a local copy there wins over the cache
    local = caches["HF_LEROBOT_HOME"] / "alice" / "reacher"
    shutil.copytree(tiny_reacher_dataset, local)
    assert resolve_dataset({"dataset": "alice/reacher"}).root == local

    line = fails(capsys, "viz", "dataset=alice/missing", f"save={tmp_path / 'x.rrd'}")
    assert "not in the Hub cache" in line and "HF_HUB_OFFLINE" in line
    meta_only = tmp_path / "meta_only"  # what LeRobotDatasetMetadata alone downloads
    shutil.copytree(tiny_reacher_dataset / "meta", meta_only / "meta")
    cached_dataset(meta_only, caches, "alice/meta_only")
    line = fails(capsys, "viz", "dataset=alice/meta_only", f"save={tmp_path / 'x.rrd'}")
    assert "lacks data/chunk-000/file-000.parquet" in line
    assert "leave image_size= out" in fails(capsys, "viz", "dataset=alice/reacher", "image_size=64",
                                            f"save={tmp_path / 'x.rrd'}")
    assert "nor a Hub dataset id" in fails(capsys, "viz", "dataset=a--b/c", f"save={tmp_path / 'x.rrd'}")


def test_viz_shows_a_cached_hub_dataset_by_repo_id(tiny_reacher_dataset, tmp_path, caches, capsys):
    cached_dataset(tiny_reacher_dataset, caches, "alice/reacher")
    path = tmp_path / "ep1.rrd"
    assert main(["viz", "dataset=alice/reacher", "episode=1", f"save={path}"]) == 0
    rows = read_rrd(path, timeline="frame_index")
    assert len(rows["/camera/fixed"]) == 12 and "/action/shoulder" in rows
    assert "seed: 1" in rows["/summary"][0]["TextDocument:text"][0]  # our collector's record of it

    # Any LeRobot dataset shows (training needs ours: its meta/lfs_lerobot.json names the env).
    plain = tmp_path / "plain"
    shutil.copytree(tiny_reacher_dataset, plain, ignore=shutil.ignore_patterns("lfs_lerobot.json"))
    cached_dataset(plain, caches, "bob/plain")
    assert main(["viz", "dataset=bob/plain", f"save={tmp_path / 'plain.rrd'}"]) == 0
    assert len(read_rrd(tmp_path / "plain.rrd")["/camera/fixed"]) == 12
    line = fails(capsys, "train", "policy=lfs_aug", "dataset=bob/plain")
    assert "not a dataset made by `lerobot collect`" in line


# ----------------------------------------------------------------------------- the round trip


@pytest.mark.slow
def test_train_on_a_hub_dataset_then_eval_the_policy_by_repo_id(tiny_reacher_dataset, tmp_path, caches,
                                                                 monkeypatch, capsys):
    """`lerobot train dataset=<repo id>` from LeRobot's cache, then its policy laid into huggingface_hub's
    cache as a download puts it and `lerobot eval policy=<repo id>` on it: a local checkpoint's run."""
    monkeypatch.chdir(tmp_path)  # default run folders go under runs/ here
    snapshot = cached_dataset(tiny_reacher_dataset, caches, "alice/reacher")
    assert main(["train", "policy=lfs_aug", "dataset=alice/reacher", "steps=2", "batch_size=4",
                 "num_workers=0", "protocol=final", "eval_episodes=1", "device=cpu"]) == 0
    command = printed_command(capsys.readouterr().out, "lerobot-train")
    assert "--dataset.repo_id=alice/reacher" in command and f"--dataset.root={snapshot}" in command
    model = tmp_path / "runs" / "lfs_aug-reacher-seed1000" / "checkpoints" / "last" / "pretrained_model"
    train_config = json.loads((model / "train_config.json").read_text())
    assert train_config["dataset"]["repo_id"] == "alice/reacher"
    assert train_config["policy"]["push_to_hub"] is False

    cached = put_in_hub_cache(model, caches["HF_HUB_CACHE"], "alice/reacher_policy")
    assert main(["eval", "policy=alice/reacher_policy", "episodes=1", "device=cpu"]) == 0
    out = capsys.readouterr().out
    assert f"--policy.path={cached}" in printed_command(out, "lerobot-eval")
    output = tmp_path / "runs" / "alice--reacher_policy" / "eval_1ep"  # beside the others, not in the cache
    assert json.loads((output / "eval_info.json").read_text())["overall"]["n_episodes"] == 1
    assert json.loads((output / "provenance.json").read_text())["checkpoint"] == str(cached)
    assert not any(p.name.startswith("eval_") for p in cached.parents[2].rglob("*"))

    line = fails(capsys, "eval", "policy=alice/missing", "episodes=1")
    assert "not in the Hub cache" in line and "HF_HUB_OFFLINE" in line
