"""Oracle demonstrations -> a LeRobot v3.0 dataset, in parallel, resumable after any interruption.

Each episode slot is rolled out by a worker and staged as one compressed `.npz` (written to a
temporary name, then renamed, so a staged file is always complete). Once every slot is staged,
the dataset is built in a temporary folder, finalized and renamed into place; a run killed at
any moment therefore leaves either a complete dataset or staged episodes that the next run keeps.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from lfs_lerobot.dataset_meta import read_metadata, write_metadata
from lfs_lerobot.envs.configuration_envs import LfsEnvConfig
from lfs_lerobot.envs.factory import make_env, make_env_config
from lfs_lerobot.oracles.factory import Oracle, make_oracle
from lfs_lerobot.presets import PresetError
from lfs_lerobot.workers import forkserver_context

MAX_ATTEMPTS = 10  # seeds tried per slot when only successful episodes are kept


@dataclass
class CollectionPlan:
    preset: str
    env: dict[str, Any]  # LfsEnvConfig fields, `type` included
    oracle: dict[str, Any]
    episodes: int
    seed: int = 0
    keep_only_successful: bool = False
    action_noise: float = 0.0  # DART: std of Gaussian noise on executed actions; labels stay clean
    root: Path = field(default_factory=Path)
    workers: int | None = 1  # None: `collect_workers` chooses (one per core, or in-process for small jobs)
    repo_id: str = ""  # the LeRobotDataset's id (default local/<preset>); names it, not part of the data

    def settings(self) -> dict[str, Any]:
        """What determines the data: two runs with equal settings produce identical datasets. The
        oracle's file location (`path`) is not one: its content is pinned by sha256 (and recorded)."""
        settings = {k: v for k, v in asdict(self).items() if k not in ("root", "workers", "repo_id")}
        settings["oracle"] = {k: v for k, v in settings["oracle"].items() if k != "path"}
        return settings


# ----------------------------------------------------------------------------- rollouts


def rollout(env: gym.Env, oracle: Oracle, seed: int, action_noise: float = 0.0) -> dict[str, np.ndarray]:
    """One oracle episode: frames before each action, the action, and what followed it.

    With `action_noise` > 0 (DART, Laskey et al. 2017) the env executes the oracle's action plus
    Gaussian noise (clipped to the action space) while the oracle's own action is recorded: the
    demonstrations then show how the oracle recovers from the small errors a clone makes.
    """
    sim = env.unwrapped
    noise = np.random.default_rng(seed)
    low, high = env.action_space.low, env.action_space.high
    obs, _ = env.reset(seed=seed)
    oracle.reset(sim)
    frames = {cam: [] for cam in obs["pixels"]}
    states, env_states, actions, rewards, successes = [], [], [], [], []
    done = False
    while not done:
        for cam, img in obs["pixels"].items():
            frames[cam].append(img)
        if "agent_pos" in obs:
            states.append(obs["agent_pos"])
        env_states.append(sim.state_vector())
        action = oracle.act(sim)
        executed = action
        if action_noise > 0:
            executed = np.clip(action + action_noise * noise.standard_normal(action.shape), low, high)
        obs, reward, terminated, truncated, info = env.step(executed.astype(np.float32))
        actions.append(action)
        rewards.append(reward)
        successes.append(bool(info.get("is_success", False)))
        done = terminated or truncated
    episode = {f"frames/{cam}": np.stack(f) for cam, f in frames.items()}
    if states:
        episode["state"] = np.asarray(states, np.float32)
    episode["env_state"] = np.asarray(env_states, np.float32)
    episode.update(
        action=np.asarray(actions, np.float32),
        reward=np.asarray(rewards, np.float32),
        success=np.asarray(successes, bool),
        seed=np.int64(seed),
    )
    return episode


class _Worker:
    """Holds one env and oracle per process (built once, reused for every slot)."""

    env: gym.Env | None = None
    oracle: Oracle | None = None

    @classmethod
    def init(cls, plan: CollectionPlan) -> None:
        cls.plan = plan
        cls.env = make_env(make_env_config(plan.env))
        cls.oracle = make_oracle(plan.oracle)

    @classmethod
    def close(cls) -> None:
        if cls.env is not None:
            cls.env.close()
        cls.env = cls.oracle = None

    @classmethod
    def run_slot(cls, slot: int) -> dict[str, Any]:
        plan, start = cls.plan, time.perf_counter()
        for attempt in range(MAX_ATTEMPTS if plan.keep_only_successful else 1):
            episode = rollout(cls.env, cls.oracle, plan.seed + slot + attempt * plan.episodes,
                              plan.action_noise)
            if not plan.keep_only_successful or episode["success"].any():
                break
        else:
            raise RuntimeError(
                f"The oracle failed {MAX_ATTEMPTS} seeds in a row for episode {slot}; "
                "set keep_only_successful=false or check the oracle."
            )
        path = _staging_dir(plan.root) / f"episode_{slot:06d}.npz"
        tmp = path.with_suffix(".tmp.npz")
        np.savez_compressed(tmp, **episode)
        os.replace(tmp, path)
        return {"slot": slot, **_episode_summary(episode), "seconds": time.perf_counter() - start}


def _episode_summary(episode: dict[str, np.ndarray]) -> dict[str, Any]:
    return {"seed": int(episode["seed"]), "return": float(episode["reward"].sum()),
            "success": bool(episode["success"].any()), "length": len(episode["action"])}


# ----------------------------------------------------------------------------- staging


def _staging_dir(root: Path) -> Path:
    return root.with_name(root.name + ".staging")


def _staged_slots(root: Path) -> set[int]:
    return {int(p.stem.split("_")[1]) for p in _staging_dir(root).glob("episode_*[0-9].npz")}


def _check_staging(plan: CollectionPlan) -> None:
    """An interrupted collection staged with other settings is an error (nothing is written)."""
    staging = _staging_dir(plan.root)
    plan_file = staging / "plan.json"
    settings = json.loads(json.dumps(plan.settings()))
    if plan_file.is_file():
        previous = json.loads(plan_file.read_text())
        if previous != settings:
            keys = sorted(set(previous) | set(settings))
            differ = "; ".join(f"{k}: staged {previous.get(k)}, requested {settings.get(k)}"
                               for k in keys if previous.get(k) != settings.get(k))
            raise PresetError(
                f"An interrupted collection with other settings is staged at {staging} ({differ}). Run it "
                f"again with the staged settings to resume it, or delete {staging} to start over."
            )


def _prepare_staging(plan: CollectionPlan) -> None:
    _check_staging(plan)
    staging = _staging_dir(plan.root)
    staging.mkdir(parents=True, exist_ok=True)
    plan_file = staging / "plan.json"
    if not plan_file.is_file():
        plan_file.write_text(json.dumps(json.loads(json.dumps(plan.settings())), indent=2))
    for leftover in staging.glob("*.tmp.npz"):  # a worker killed mid-write
        leftover.unlink()


# ----------------------------------------------------------------------------- dataset


def dataset_features(env_cfg: LfsEnvConfig, action_names: list[str],
                     state_names: list[str] | None = None, env_state_size: int = 0) -> dict[str, dict]:
    image = {"dtype": "video", "shape": (env_cfg.image_size, env_cfg.image_size, 3),
             "names": ["height", "width", "channels"]}
    features = {f"observation.images.{cam}": dict(image) for cam in env_cfg.cameras}
    if state_names:  # the env's `agent_pos`, which lerobot-eval feeds the policy as observation.state
        features["observation.state"] = {"dtype": "float32", "shape": (len(state_names),),
                                         "names": state_names}
    if env_state_size:  # the simulator's true state (LeRobot's privileged-state key): analysis only,
        # e.g. the state-BC learnability check (bench/state_bc.py); the paper's policies never read it.
        features["observation.environment_state"] = {
            "dtype": "float32", "shape": (env_state_size,), "names": [f"s{i}" for i in range(env_state_size)]}
    features["action"] = {"dtype": "float32", "shape": (len(action_names),), "names": action_names}
    for key, dtype in (("next.reward", "float32"), ("next.done", "bool"), ("next.success", "bool")):
        features[key] = {"dtype": dtype, "shape": (1,), "names": None}
    return features


def _action_names(env: gym.Env) -> list[str]:
    sim = env.unwrapped
    if hasattr(sim, "physics"):
        model = sim.physics.model
        return [model.id2name(i, "actuator") for i in range(model.nu)]
    if hasattr(sim, "model"):  # gymnasium MuJoCo envs hold a raw mujoco.MjModel
        return [sim.model.actuator(i).name for i in range(sim.model.nu)]
    return [f"a{i}" for i in range(env.action_space.shape[0])]


def _state_names(env: gym.Env) -> list[str] | None:
    spaces = env.observation_space
    space = spaces.get("agent_pos") if isinstance(spaces, gym.spaces.Dict) else None
    if space is None:
        return None
    return list(getattr(env.unwrapped, "state_names", None) or [f"s{i}" for i in range(space.shape[0])])


def _build_dataset(plan: CollectionPlan, summaries: list[dict[str, Any]], oracle_info: dict) -> None:
    # deferred: the dataset writer (about a second), which the rollout workers never need
    import av
    import datasets
    from lerobot.datasets import LeRobotDataset

    datasets.disable_progress_bars()  # our own bar below counts the episodes
    av.logging.set_level(av.logging.ERROR)
    os.environ.setdefault("SVT_LOG", "1")  # the AV1 encoder's per-episode banner: errors only

    env_cfg = make_env_config(plan.env)
    probe = make_env(env_cfg)
    action_names, state_names = _action_names(probe), _state_names(probe)
    probe.reset(seed=plan.seed)
    env_state_size = len(probe.unwrapped.state_vector())
    task = probe.unwrapped.task_description
    probe.close()
    building = plan.root.with_name(plan.root.name + ".building")
    shutil.rmtree(building, ignore_errors=True)
    dataset = LeRobotDataset.create(
        repo_id=plan.repo_id or f"local/{plan.preset}", fps=env_cfg.fps,
        features=dataset_features(env_cfg, action_names, state_names, env_state_size),
        root=building, robot_type=f"{env_cfg.type}_{env_cfg.task}", use_videos=True,
        streaming_encoding=True,  # frames go straight to the encoder, with no PNG round trip
    )
    staging = _staging_dir(plan.root)
    for slot in tqdm(range(plan.episodes), desc="writing dataset", unit="episode"):
        with np.load(staging / f"episode_{slot:06d}.npz") as staged:
            episode = {key: staged[key] for key in staged.files}  # each access would decompress again
            n = len(episode["action"])
            for t in range(n):
                frame = {f"observation.images.{cam}": episode[f"frames/{cam}"][t] for cam in env_cfg.cameras}
                if state_names:
                    frame["observation.state"] = episode["state"][t]
                frame["observation.environment_state"] = episode["env_state"][t]
                frame.update({
                    "action": episode["action"][t],
                    "next.reward": episode["reward"][t : t + 1],
                    "next.done": np.array([t == n - 1]),
                    "next.success": episode["success"][t : t + 1],
                    "task": task,
                })
                dataset.add_frame(frame)
        dataset.save_episode()
    dataset.finalize()
    returns = [s["return"] for s in summaries]
    metadata = {
        "preset": plan.preset, "env": plan.env, "oracle": oracle_info, "seed": plan.seed,
        "keep_only_successful": plan.keep_only_successful, "action_noise": plan.action_noise,
        "settings": plan.settings(),
        "episodes": summaries, "mean_return": float(np.mean(returns)),
        "success_rate": float(np.mean([s["success"] for s in summaries])),
        "seconds_per_episode": float(np.mean([s.get("seconds", 0.0) for s in summaries])),
    }
    write_metadata(building, metadata)
    os.replace(building, plan.root)


def collect(plan: CollectionPlan) -> Path:
    """Collect `plan.episodes` oracle episodes into a LeRobot dataset at `plan.root`; resumable."""
    if plan.env.get("distraction", "none") != "none" or plan.env.get("background_dir") is not None:
        raise PresetError(f"distraction={plan.env.get('distraction', 'none')} in the env of dataset preset "
                          f"'{plan.preset}': test domains are for evaluation only (`lerobot eval "
                          "distraction=...`); demonstrations are collected in the clean env.")
    plan.root = Path(plan.root)
    existing = read_metadata(plan.root)
    if existing is not None:
        if existing["settings"] == json.loads(json.dumps(plan.settings())):
            print(f"Dataset already complete at {plan.root} ({plan.episodes} episodes); nothing to do.")
            return plan.root
        settings = json.loads(json.dumps(plan.settings()))
        differ = "; ".join(f"{k}: there {existing['settings'].get(k)}, requested {settings.get(k)}"
                           for k in sorted(settings) if existing["settings"].get(k) != settings.get(k))
        raise PresetError(
            f"A dataset with other settings already exists at {plan.root} ({differ}). Pass "
            f"root=<another folder> or delete {plan.root}."
        )
    if plan.root.exists():
        raise PresetError(f"{plan.root} exists but is not a dataset made by `lerobot collect`; "
                         "pass root=<another folder> or delete it.")
    _check_staging(plan)
    # Built once here before any worker starts: an oracle trained on first use (sac) trains once. And
    # before anything is written: a missing or rejected oracle file leaves no folder behind.
    oracle_info = make_oracle(plan.oracle).describe()
    _prepare_staging(plan)
    print("\n".join(collection_plan(plan)), flush=True)
    summaries = _collect_missing(plan)
    _build_dataset(plan, summaries, oracle_info)
    shutil.rmtree(_staging_dir(plan.root))
    meta = read_metadata(plan.root)
    print(f"Dataset written to {plan.root}: {plan.episodes} episodes, oracle mean return "
          f"{meta['mean_return']:.1f}, success {100 * meta['success_rate']:.0f}%")
    return plan.root


def collection_plan(plan: CollectionPlan) -> list[str]:
    """What is left to collect and about how long it takes on this project's CPU (lfs_lerobot/estimate.py)."""
    from lfs_lerobot import estimate

    env = plan.env
    left = plan.episodes - len(_staged_slots(plan.root))
    workers = _workers(plan, left)
    length, cameras, side = int(env["episode_length"]), len(env["cameras"]), int(env["image_size"])
    quality = str(env.get("render_quality", "default"))
    chosen = ""
    if plan.workers is None and min(left, os.cpu_count() or 1) > 1:  # a choice was made: say which
        chosen = " (one per core)" if workers > 1 else \
            " (in this process: the rollouts are shorter than starting workers would save)"
    lines = [f"plan: {left} of {plan.episodes} episodes to collect x {length} steps, {cameras} camera(s) at "
             f"{side} px ({quality} rendering), {workers} worker(s){chosen}"]
    run = estimate.collect_estimate(left, length, cameras, str(env["task"]), side, quality, workers)
    if plan.keep_only_successful:
        run.notes.append("plus the seeds tried again where the oracle fails (keep_only_successful)")
    return lines + run.lines("estimate on this project's 2-core CPU, rates in lfs_lerobot/estimate.py")


def _collect_missing(plan: CollectionPlan) -> list[dict[str, Any]]:
    staging = _staging_dir(plan.root)
    summaries_file = staging / "summaries.jsonl"
    done = _staged_slots(plan.root)
    known = {}
    if summaries_file.is_file():
        for line in summaries_file.read_text().splitlines():
            if line.strip():
                entry = json.loads(line)
                known[entry["slot"]] = entry
    for slot in done - known.keys():  # staged but killed before its summary line was written
        with np.load(staging / f"episode_{slot:06d}.npz") as ep:
            known[slot] = {"slot": slot, **_episode_summary(dict(ep))}
    missing = [s for s in range(plan.episodes) if s not in done]
    bar = tqdm(total=plan.episodes, initial=len(done), desc=f"collecting {plan.preset}", unit="episode")
    with open(summaries_file, "a") as log:
        for result in _run_slots(plan, missing):
            known[result["slot"]] = result
            log.write(json.dumps(result) + "\n")
            log.flush()
            results = [known[s] for s in known]
            bar.set_postfix(mean_return=f"{np.mean([r['return'] for r in results]):.1f}",
                            success=f"{100 * np.mean([r['success'] for r in results]):.0f}%")
            bar.update(1)
    bar.close()
    return [known[s] for s in range(plan.episodes)]


def _workers(plan: CollectionPlan, left: int) -> int:
    """The worker processes for `left` episodes: the plan's, at most one per episode; with none given,
    one per core unless the rollouts take less time than the workers' start-up saves."""
    if plan.workers is not None:
        return max(1, min(plan.workers, left))
    from lfs_lerobot import estimate

    env = plan.env
    return estimate.collect_workers(os.cpu_count() or 1, left, int(env["episode_length"]),
                                    len(env["cameras"]), str(env["task"]), int(env["image_size"]),
                                    str(env.get("render_quality", "default")))


def _run_slots(plan: CollectionPlan, slots: list[int]):
    if not slots:
        return
    workers = _workers(plan, len(slots))
    if workers == 1:
        _Worker.init(plan)
        try:
            for slot in slots:
                yield _Worker.run_slot(slot)
        finally:  # in this process: the simulator goes now, not when the process ends
            _Worker.close()
        return
    context = forkserver_context()  # each worker builds its own simulator and EGL context
    with context.Pool(workers, initializer=_Worker.init, initargs=(plan,)) as pool:
        yield from pool.imap_unordered(_Worker.run_slot, slots)
