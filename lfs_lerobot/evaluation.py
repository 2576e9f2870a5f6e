"""LeRobot's evaluation loop (`lerobot.scripts.lerobot_eval.eval_policy`, what `lerobot-eval`
runs for each task) in one long-lived process: the vectorised envs are made once, across the cores,
and every checkpoint of a run is evaluated on them on the same fixed seeds.

`lerobot-eval` pays 15-20 s of imports and env start-up per call; the protocol evaluates tens of
checkpoints. Each evaluation here does what `lerobot_eval.eval_main` does for one checkpoint (policy
and processors from the checkpoint, the env's processors, `eval_policy` with the same seeds) and
writes its per-episode results and the `overall` block of `lerobot-eval`'s `eval_info.json`, without
videos.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import draccus
import torch
from lerobot.configs.policies import PreTrainedConfig
from lerobot.envs.configs import EnvConfig
from lerobot.envs.factory import make_env, make_env_pre_post_processors
from lerobot.envs.utils import close_envs
from lerobot.policies.factory import make_policy, make_pre_post_processors
from lerobot.scripts.lerobot_eval import eval_policy

from lfs_lerobot.workers import forkserver_context


def parallel_envs(episodes: int, env: dict[str, Any] | None = None, evaluations: int = 1) -> int:
    """Envs stepped in parallel worker processes: one per core, at most one per episode; given the env's
    settings, 1 when the episodes of `evaluations` evaluations render in less time than starting the
    workers saves (lfs_lerobot/estimate.py)."""
    if env is None or not {"episode_length", "task", "image_size"} <= env.keys():
        return max(1, min(episodes, os.cpu_count() or 1))
    from lfs_lerobot import estimate

    return estimate.eval_envs(os.cpu_count() or 1, episodes, int(env["episode_length"]),
                              max(1, len(env.get("cameras") or ())), str(env["task"]),
                              int(env["image_size"]), str(env.get("render_quality", "default")), evaluations)


def policy_threads(envs: int) -> int:
    """torch's intra-op threads for the policy while `envs` envs step: the cores they leave free, at
    least one. The envs' rendering (and its llvmpipe threads, with software GL) occupies the other
    cores; more torch threads only spin against it (docs/results/speed.md, evaluation)."""
    return max(1, (os.cpu_count() or 1) - envs)


def policy_cameras(model_dir: Path) -> list[str]:
    """The cameras (`observation.images.<name>` -> name) the saved policy reads: its config's
    `read_keys` for ours (also for checkpoints that listed every camera of their dataset), else every
    image input of its config."""
    config = PreTrainedConfig.from_pretrained(model_dir)
    inputs = config.input_features
    read = config.read_keys(inputs) if callable(getattr(config, "read_keys", None)) else inputs
    prefix = "observation.images."
    return [key[len(prefix):] for key in inputs if key in read and key.startswith(prefix)]


def trained_env(model_dir: Path) -> dict[str, Any] | None:
    """The env settings the dataset of the checkpoint in `model_dir` recorded (its train_config.json), or
    None when it names none (a dataset recorded on the real arm has no simulator)."""
    train_config = Path(model_dir) / "train_config.json"
    env = json.loads(train_config.read_text()).get("env") if train_config.is_file() else None
    return draccus.decode(EnvConfig, env).recorded_settings() if env else None


def env_for_policy(env: dict[str, Any], model_dir: Path) -> dict[str, Any]:
    """`env` (a dataset's recorded settings) rendering only the cameras the policy in `model_dir` reads."""
    if "cameras" not in env:
        return env
    read = policy_cameras(model_dir)
    return {**env, "cameras": [c for c in env["cameras"] if c in read]}


class Evaluator:
    """Evaluates saved policies on `episodes` episodes seeded `seed`, `seed + 1`, ...

    `env`: the env settings a dataset recorded (`type` included); `batch_size`: envs stepped in
    parallel (asynchronous worker processes when > 1), default `parallel_envs(episodes, env,
    evaluations)`, where `evaluations` is how many policies it will evaluate;
    `torch_threads`: the policy's intra-op threads during an evaluation, default
    `policy_threads(batch_size)`.
    """

    def __init__(self, env: dict[str, Any], episodes: int, seed: int, batch_size: int | None = None,
                 device: str | None = None, torch_threads: int | None = None, evaluations: int = 1):
        self.env_cfg = draccus.decode(EnvConfig, dict(env))
        self.episodes, self.seed, self.device = episodes, seed, device
        self.batch_size = batch_size or parallel_envs(episodes, env, evaluations)
        self.torch_threads = torch_threads or policy_threads(self.batch_size)
        if self.batch_size > 1:
            forkserver_context()  # LeRobot's AsyncVectorEnv forks its envs from this server
        self.envs = make_env(self.env_cfg, n_envs=self.batch_size, use_async_envs=self.batch_size > 1)
        (tasks,) = self.envs.values()  # our envs are one suite of one task
        (self.vec_env,) = tasks.values()

    def evaluate(self, model_dir: Path, output_dir: Path | None = None) -> dict[str, Any]:
        """{"per_episode": [...], "overall": {...}} for the policy in `model_dir` (keys as in
        `lerobot-eval`'s eval_info.json); also written to `output_dir/eval_info.json` when given."""
        policy_cfg = PreTrainedConfig.from_pretrained(model_dir)
        policy_cfg.pretrained_path = model_dir
        if self.device:
            policy_cfg.device = self.device
        policy = make_policy(cfg=policy_cfg, env_cfg=self.env_cfg)
        policy.eval()
        preprocessor, postprocessor = make_pre_post_processors(
            policy_cfg=policy_cfg, pretrained_path=str(model_dir),
            preprocessor_overrides={"device_processor": {"device": str(policy.config.device)}})
        env_preprocessor, env_postprocessor = make_env_pre_post_processors(env_cfg=self.env_cfg,
                                                                           policy_cfg=policy_cfg)
        threads = torch.get_num_threads()
        torch.set_num_threads(self.torch_threads)
        try:
            with torch.no_grad():
                result = eval_policy(self.vec_env, policy, env_preprocessor, env_postprocessor, preprocessor,
                                     postprocessor, n_episodes=self.episodes, start_seed=self.seed)
        finally:
            torch.set_num_threads(threads)
        info = {"per_episode": result["per_episode"],
                "overall": {**result["aggregated"], "n_episodes": len(result["per_episode"])}}
        if output_dir is not None:
            output_dir.mkdir(parents=True, exist_ok=True)
            (output_dir / "eval_info.json").write_text(json.dumps(info, indent=2))
        return info

    def close(self) -> None:
        close_envs(self.envs)

    def __enter__(self) -> Evaluator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
