"""LeRobot's multi-process path: `accelerate launch ... lerobot-train` with two processes on the CPU.

`accelerate launch --cpu --num_processes 2` starts a single process (accelerate's simple launcher
spawns one unless mpirun is configured), so the two processes come from `--multi_gpu`, which runs
torchrun; `--policy.device=cpu` then makes LeRobot's Accelerator use the CPU (gloo) on any machine.
`--log_freq` is chosen so that the last step is not a log step: LeRobot's metric all-reduce on the last
step, right before the checkpoint's and the end's barriers, can deadlock a rank on the CPU (gloo) as
it exits: its main thread, holding the GIL, frees DDP's Reducer, whose ProcessGroupGloo joins its
worker thread, which is freeing the barrier's chain of finished work (the metric tensors) and waits
for the GIL (pytorch/pytorch#56297, still open in torch 2.11; 1 run in 13 hung here with `--log_freq=1`).
Each rank logs its optimizer steps and a checksum of the parameters after each step through
torch's global optimizer-step hook, and the dataset indices (and a hash of the frames) of each batch
its policy's forward gets through torch's global module forward hook, installed by a `sitecustomize`
on PYTHONPATH (nothing in LeRobot or the package is replaced).
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import psutil
import pytest
import torch

pytestmark = pytest.mark.slow

STEPS = 4
LOG_FREQ = 3  # one metric all-reduce across the ranks, not on the last step (the module's doc says why)
STACKS_AFTER_S = 120  # a normal run takes well under a minute here
TIMEOUT_S = 300

RANK_LOGGER = '''
import os
if os.environ.get("LFS_TEST_RANK_LOG") and os.environ.get("RANK") is not None:
    import faulthandler
    import json
    import torch
    from torch.optim.optimizer import register_optimizer_step_post_hook

    _dir, _rank = os.environ["LFS_TEST_RANK_LOG"], os.environ["RANK"]
    _log = os.path.join(_dir, "rank%s.jsonl" % _rank)
    # A rank still running after this long is stuck: its threads' stacks say where.
    _stacks = open(os.path.join(_dir, "stacks-rank%s.txt" % _rank), "w")
    faulthandler.dump_traceback_later(float(os.environ["LFS_TEST_STACKS_AFTER"]), file=_stacks)

    def _after_step(optimizer, args, kwargs):
        params = [p for group in optimizer.param_groups for p in group["params"]]
        with torch.no_grad():
            total = float(sum(p.detach().double().sum() for p in params))
            squares = float(sum((p.detach().double() ** 2).sum() for p in params))
        with open(_log, "a") as f:
            f.write(json.dumps({"world_size": int(os.environ["WORLD_SIZE"]), "sum": total,
                                "squares": squares}) + "\\n")

    register_optimizer_step_post_hook(_after_step)

    import hashlib
    from torch.nn.modules.module import register_module_forward_pre_hook

    def _batch_seen(module, args):
        # the policy's forward gets the training batch (a dict with the frames' dataset indices)
        batch = args[0] if args else None
        if isinstance(batch, dict) and isinstance(batch.get("index"), torch.Tensor):
            images = [k for k in sorted(batch) if k.startswith("observation.images.")]
            digest = hashlib.sha256(batch[images[0]].detach().cpu().contiguous().numpy().tobytes())
            with open(os.path.join(_dir, "batches-rank%s.jsonl" % _rank), "a") as f:
                f.write(json.dumps({"module": type(module).__name__, "index": batch["index"].tolist(),
                                    "images_sha256": digest.hexdigest()}) + "\\n")

    register_module_forward_pre_hook(_batch_seen)
'''


def free_loopback_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run_launcher(command: list[str], env: dict[str, str], ranks: Path) -> tuple[int, str]:
    """Run the launcher; past TIMEOUT_S kill it and its ranks and fail with the ranks' stacks (a plain
    `subprocess.run` timeout kills the launcher only: torchrun starts each rank in a session of its own)."""
    process = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        logs, _ = process.communicate(timeout=TIMEOUT_S)
        return process.returncode, logs
    except subprocess.TimeoutExpired:
        launcher = psutil.Process(process.pid)
        for p in [*launcher.children(recursive=True), launcher]:
            p.kill()
        logs, _ = process.communicate()
    stacks = "\n".join(f"--- {p.name}\n{p.read_text()}" for p in sorted(ranks.glob("stacks-*.txt")))
    pytest.fail(f"still running after {TIMEOUT_S} s; the ranks' stacks at {STACKS_AFTER_S} s:\n{stacks}\n"
                f"--- output\n{logs[-6000:]}")


def checksum(params) -> tuple[float, float]:
    params = list(params)
    return (float(sum(p.detach().double().sum() for p in params)),
            float(sum((p.detach().double() ** 2).sum() for p in params)))


def test_accelerate_launch_trains_lfs_aug_on_two_processes_and_the_checkpoint_reloads(
    tmp_path, tiny_reacher_dataset
):
    hook, ranks, out = tmp_path / "hook", tmp_path / "ranks", tmp_path / "run"
    hook.mkdir()
    ranks.mkdir()
    (hook / "sitecustomize.py").write_text(RANK_LOGGER)
    bin_dir = Path(sys.executable).parent
    command = [
        str(bin_dir / "accelerate"), "launch", "--multi_gpu", "--num_processes", "2", "--num_machines", "1",
        "--mixed_precision", "no", "--dynamo_backend", "no", "--main_process_port", str(free_loopback_port()),
        str(bin_dir / "lerobot-train"), "--policy.type=lfs_aug", "--policy.push_to_hub=false",
        "--policy.device=cpu", "--dataset.repo_id=lfs/dmc_reacher_easy",
        f"--dataset.root={tiny_reacher_dataset}",
        f"--steps={STEPS}", "--batch_size=4", "--num_workers=0", f"--save_freq={STEPS}",
        f"--log_freq={LOG_FREQ}",
        f"--output_dir={out}", "--wandb.enable=false", "--seed=3",
    ]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(hook), os.environ.get("PYTHONPATH", "")]),
           "LFS_TEST_RANK_LOG": str(ranks), "LFS_TEST_STACKS_AFTER": str(STACKS_AFTER_S),
           "MASTER_ADDR": "127.0.0.1", "OMP_NUM_THREADS": "1"}
    returncode, logs = run_launcher(command, env, ranks)
    assert returncode == 0, logs[-8000:]
    assert "Effective batch size: 4 x 2 = 8" in logs  # LeRobot's own account of the two processes

    steps = {p.stem: [json.loads(line) for line in p.read_text().splitlines()]
             for p in ranks.glob("rank*.jsonl")}
    assert sorted(steps) == ["rank0", "rank1"]  # both processes ran optimizer steps ...
    assert all(len(s) == STEPS and all(e["world_size"] == 2 for e in s) for s in steps.values())
    for a, b in zip(steps["rank0"], steps["rank1"], strict=True):  # ... on one model, kept in sync by DDP
        assert a["sum"] == pytest.approx(b["sum"], rel=1e-9) and a["squares"] == pytest.approx(b["squares"])
    assert steps["rank0"][0]["squares"] != pytest.approx(steps["rank0"][-1]["squares"], rel=1e-9)  # it moved

    # ... on different data: each rank's batches are its own shard of the dataset (not the same batch twice)
    batches = {p.stem.removeprefix("batches-"): [json.loads(line) for line in p.read_text().splitlines()]
               for p in ranks.glob("batches-*.jsonl")}
    assert sorted(batches) == ["rank0", "rank1"]
    assert all(len(b) == STEPS and all(len(e["index"]) == 4 for e in b) for b in batches.values()), batches
    first = [set(batches[r][0]["index"]) for r in ("rank0", "rank1")]
    assert first[0].isdisjoint(first[1]), first  # one global batch of 8 frames, split between the ranks
    assert batches["rank0"][0]["images_sha256"] != batches["rank1"][0]["images_sha256"]
    for a, b in zip(batches["rank0"], batches["rank1"], strict=True):
        assert a["index"] != b["index"]
    frames = json.loads((tiny_reacher_dataset / "meta" / "info.json").read_text())["total_frames"]
    assert frames % 8 == 0 and frames // 8 < STEPS  # whole global batches of 2 x 4 make one epoch
    epoch = sorted(i for rank in batches.values() for batch in rank[: frames // 8] for i in batch["index"])
    assert epoch == list(range(frames))  # the first epoch: every frame once, on one rank or the other

    # One checkpoint (written by the main process only), and it reloads as the trained model.
    assert sorted(p.name for p in (out / "checkpoints").iterdir()) == [f"{STEPS:06d}", "last"]
    model_dir = out / "checkpoints" / "last" / "pretrained_model"
    from lerobot.policies.factory import get_policy_class

    import lerobot_policy_lfs  # noqa: F401  (registers the types)

    policy = get_policy_class("lfs_aug").from_pretrained(model_dir)
    trainable = [p for p in policy.parameters() if p.requires_grad]
    final = steps["rank0"][-1]
    assert checksum(trainable) == pytest.approx((final["sum"], final["squares"]), rel=1e-6)
    policy.eval()
    frame = {"observation.images.fixed": torch.rand(1, 3, 32, 32)}
    from lerobot.policies.factory import make_pre_post_processors

    pre, post = make_pre_post_processors(policy.config, pretrained_path=str(model_dir))
    action = post(policy.select_action(pre(frame)))
    assert action.shape == (1, 2) and torch.isfinite(action).all()
