import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from lerobot.datasets import LeRobotDataset
from lerobot.envs.factory import make_env as lerobot_make_env
from support import reacher_plan

from lfs_lerobot.collect import _staging_dir, collect, rollout
from lfs_lerobot.dataset_meta import read_metadata
from lfs_lerobot.envs.factory import make_env, make_env_config
from lfs_lerobot.oracles.factory import make_oracle
from lfs_lerobot.presets import load_preset, preset_names


def load(root):
    return LeRobotDataset("lfs/dmc_reacher_easy", root=root, video_backend="pyav")


def test_dataset_has_the_features_metadata_and_episodes(tiny_reacher_dataset):
    ds = load(tiny_reacher_dataset)
    assert ds.meta.total_episodes == 2
    assert ds.meta.total_frames == 24
    assert ds.meta.fps == 25
    assert ds.meta.info.codebase_version == "v3.0"
    for key in ("observation.images.fixed", "action", "next.reward", "next.done", "next.success"):
        assert key in ds.meta.features
    item = ds[11]
    assert item["observation.images.fixed"].shape == (3, 32, 32)
    assert bool(item["next.done"]) and not bool(ds[10]["next.done"])
    meta = read_metadata(tiny_reacher_dataset)
    assert meta["oracle"]["kind"] == "reacher_ik"
    assert [e["seed"] for e in meta["episodes"]] == [0, 1]
    returns = [float(sum(ds[i]["next.reward"] for i in range(12 * e, 12 * e + 12))) for e in range(2)]
    np.testing.assert_allclose(returns, [e["return"] for e in meta["episodes"]], rtol=1e-5)
    assert meta["mean_return"] == pytest.approx(np.mean(returns), rel=1e-5)


def test_collection_is_deterministic():
    plan = reacher_plan(None)
    env, oracle = make_env(make_env_config(plan.env)), make_oracle(plan.oracle)
    first, second = rollout(env, oracle, seed=5), rollout(env, oracle, seed=5)
    for key in first:
        np.testing.assert_array_equal(first[key], second[key])


def test_action_noise_perturbs_the_rollout_but_records_the_oracles_own_actions():
    plan = reacher_plan(None)
    env, oracle = make_env(make_env_config(plan.env)), make_oracle(plan.oracle)
    clean, noisy = rollout(env, oracle, seed=5), rollout(env, oracle, seed=5, action_noise=0.5)
    assert not np.allclose(clean["env_state"][1:], noisy["env_state"][1:])  # executed actions differed
    np.testing.assert_array_equal(noisy["action"], rollout(env, oracle, seed=5, action_noise=0.5)["action"])
    sim = env.unwrapped
    for t in (1, 6, 11):  # each recorded action is the oracle's action for the state it was taken in
        sim.physics.set_state(noisy_state_at(env, oracle, seed=5, step=t, action_noise=0.5))
        sim.physics.forward()
        np.testing.assert_allclose(oracle.act(sim), noisy["action"][t], atol=1e-6)


def noisy_state_at(env, oracle, seed: int, step: int, action_noise: float) -> np.ndarray:
    """The full MuJoCo state before action `step` of a perturbed rollout, replayed independently."""
    noise = np.random.default_rng(seed)
    env.reset(seed=seed)
    sim = env.unwrapped
    oracle.reset(sim)
    for _ in range(step):
        action = oracle.act(sim)
        executed = np.clip(action + action_noise * noise.standard_normal(action.shape), -1, 1)
        env.step(executed.astype(np.float32))
    return sim.physics.get_state().copy()


class RandomActions:
    """Seeded random actions in [-1, 1] (an oracle-shaped stand-in where the oracle is irrelevant)."""

    def reset(self, env) -> None:
        self.rng = np.random.default_rng(0)

    def act(self, env) -> np.ndarray:
        return self.rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)


DMC_PRESETS = [n for n in preset_names("dataset") if load_preset("dataset", n)["env"]["type"] == "lfs_dmc"]


@pytest.mark.parametrize("render_quality", ["default", "fast"])
@pytest.mark.parametrize("preset", DMC_PRESETS)
def test_eval_env_renders_the_frames_the_dataset_recorded(preset, render_quality):
    """LeRobot's make_env (what lerobot-eval uses) must see exactly the collection's frames."""
    spec = load_preset("dataset", preset)
    env_cfg = make_env_config({**spec["env"], "image_size": 32, "episode_length": 4,
                               "render_quality": render_quality})
    episode = rollout(make_env(env_cfg), RandomActions(), seed=0)  # any actions will do
    camera = env_cfg.cameras[0]
    vec = lerobot_make_env(env_cfg, n_envs=1)["lfs_dmc"][0]
    obs, _ = vec.reset(seed=[0])
    for t in range(4):
        np.testing.assert_array_equal(obs["pixels"][camera][0], episode["frames/" + camera][t])
        obs, *_ = vec.step(episode["action"][t : t + 1])
    vec.close()


def test_dataset_video_frames_are_close_to_the_rendered_frames(tiny_reacher_dataset):
    plan = reacher_plan(None)
    episode = rollout(make_env(make_env_config(plan.env)), make_oracle(plan.oracle), seed=0)
    decoded = torch.stack([load(tiny_reacher_dataset)[t]["observation.images.fixed"] for t in range(12)])
    rendered = torch.from_numpy(episode["frames/fixed"]).permute(0, 3, 1, 2).float() / 255
    mse = float(((decoded - rendered) ** 2).mean())
    assert 10 * np.log10(1 / mse) > 25  # PSNR in dB: lossy video, same images


@pytest.mark.slow
def test_kill_minus_nine_then_resume_gives_exactly_n_episodes(tmp_path, tiny_reacher_dataset):
    root = tmp_path / "killed"
    staging = _staging_dir(root)
    # Killed while writing episode 2's staged file, half of it on disk.
    proc = _collect_in_a_subprocess(tmp_path, root, 6, 1, 40, STOP_MID_WRITE)
    _kill_group(_stopped(proc, tmp_path, staging, staged=2))
    assert sorted(p.name for p in staging.glob("episode_*")) == [
        "episode_000000.npz", "episode_000001.npz", "episode_000002.tmp.npz"]
    assert not root.exists()

    collect(reacher_plan(root, episodes=6, episode_length=40))
    ds = load(root)
    assert ds.meta.total_episodes == 6
    assert ds.meta.total_frames == 6 * 40
    assert [e["seed"] for e in read_metadata(root)["episodes"]] == list(range(6))
    assert not staging.exists()
    # The resumed dataset equals an uninterrupted collection's actions, episode by episode.
    plan = reacher_plan(None, episode_length=40)
    env, oracle = make_env(make_env_config(plan.env)), make_oracle(plan.oracle)
    actions = torch.stack([ds[i]["action"] for i in range(len(ds))]).numpy()
    expected = np.concatenate([rollout(env, oracle, seed=s)["action"] for s in range(6)])
    np.testing.assert_allclose(actions, expected, atol=1e-6)


def test_existing_dataset_with_other_settings_is_an_error(tiny_reacher_dataset):
    plan = reacher_plan(tiny_reacher_dataset, episodes=3)
    with pytest.raises(ValueError, match="other settings"):
        collect(plan)
    assert load(tiny_reacher_dataset).meta.total_episodes == 2  # untouched


def tree_state(folder: Path) -> dict[str, tuple]:
    """Every file and folder under `folder`: a file's sha256, size and mtime; a folder's mtime."""
    state = {".": ("folder", folder.stat().st_mtime_ns)}
    for path in sorted(folder.rglob("*")):
        stat = path.stat()
        key = path.relative_to(folder).as_posix()
        state[key] = (hashlib.sha256(path.read_bytes()).hexdigest(), stat.st_size, stat.st_mtime_ns) \
            if path.is_file() else ("folder", stat.st_mtime_ns)
    return state


def test_same_settings_is_a_no_op(tiny_reacher_dataset):
    root = tiny_reacher_dataset
    before, beside = tree_state(root), sorted(p.name for p in root.parent.iterdir())
    assert "meta/lfs_lerobot.json" in before and any(k.endswith(".mp4") for k in before)
    assert collect(reacher_plan(root)) == root
    assert tree_state(root) == before  # every file's bytes and mtime, every folder's mtime
    assert sorted(p.name for p in root.parent.iterdir()) == beside and not _staging_dir(root).exists()


# A killed collection is stopped at a chosen point, not after a sleep: a hook of its script blocks
# there and writes a marker file, and the test kills it once the marker is there. The script is a file:
# the forkserver of workers=2 imports it as __mp_main__ before it forks the workers, hooks included (not
# its main block).
COLLECT_THEN_STOP = """
import os, pathlib, sys, threading
sys.path.insert(0, {tests_dir!r})
MARKERS = pathlib.Path(sys.argv[1])


def stop_here():
    (MARKERS / f"stopped-{{os.getpid()}}").touch()
    threading.Event().wait()  # until killed
{hook}

if __name__ == "__main__":
    from support import reacher_plan
    from lfs_lerobot.collect import collect
    root, episodes, workers, length = pathlib.Path(sys.argv[2]), *map(int, sys.argv[3:6])
    collect(reacher_plan(root, episodes=episodes, workers=workers, episode_length=length))
"""
STOP_MID_WRITE = """
import io
import numpy
_save = numpy.savez_compressed
def savez_compressed(file, **arrays):  # episode 2's staged file: half written, then stopped
    if "episode_000002" not in str(file):
        return _save(file, **arrays)
    buffer = io.BytesIO()
    _save(buffer, **arrays)
    pathlib.Path(file).write_bytes(buffer.getvalue()[: len(buffer.getvalue()) // 2])
    stop_here()
numpy.savez_compressed = savez_compressed
"""
STOP_AT_SLOT_2 = """
from lfs_lerobot.collect import _Worker
_run_slot = _Worker.run_slot.__func__
def run_slot(cls, slot):  # a worker given slot 2 or later stops before its rollout
    if slot >= 2:
        stop_here()
    return _run_slot(cls, slot)
_Worker.run_slot = classmethod(run_slot)
"""
STOP_MID_BUILD = """
from lerobot.datasets import LeRobotDataset
_add_frame, _frames = LeRobotDataset.add_frame, [0]
def add_frame(self, frame):  # the dataset build, half-way through its second episode's frames
    _frames[0] += 1
    if _frames[0] == {frame}:
        stop_here()
    return _add_frame(self, frame)
LeRobotDataset.add_frame = add_frame
"""


def _collect_in_a_subprocess(tmp_path: Path, root: Path, episodes: int, workers: int, episode_length: int,
                             hook: str) -> subprocess.Popen:
    script = tmp_path / "collect_then_stop.py"
    script.write_text(COLLECT_THEN_STOP.format(tests_dir=str(Path(__file__).parent), hook=hook))
    markers = tmp_path / "stopped"
    markers.mkdir()
    # Its own process group: kill -9 reaches the pool's worker processes too, as a terminal's would.
    return subprocess.Popen([sys.executable, str(script), str(markers), str(root), str(episodes),
                             str(workers), str(episode_length)], start_new_session=True)


def _stopped(proc: subprocess.Popen, tmp_path: Path, staging: Path, staged: int) -> subprocess.Popen:
    """`proc`, once a hook stopped it and `staged` episodes are staged (with 2 workers, the other may
    still be finishing its episode). The deadline only bounds a hang: the child stops itself."""
    deadline = time.monotonic() + 1200
    while not (any((tmp_path / "stopped").iterdir())
               and len(list(staging.glob("episode_*[0-9].npz"))) >= staged):
        assert proc.poll() is None, "the collection ended before its stopping point"
        assert time.monotonic() < deadline, "the collection did not reach its stopping point in 20 min"
        time.sleep(0.05)
    return proc


def _kill_group(proc: subprocess.Popen) -> None:
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


def _decoded_frames(root: Path) -> np.ndarray:
    ds = load(root)
    return torch.stack([ds[i]["observation.images.fixed"] for i in range(len(ds))]).numpy()


KILLED_EPISODES, KILLED_LENGTH = 5, 30


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> Path:
    """What the killed collections must end up equal to: the same plan, collected in one go."""
    root = tmp_path_factory.mktemp("reference") / "reacher"
    return collect(reacher_plan(root, episodes=KILLED_EPISODES, episode_length=KILLED_LENGTH))


def _assert_exactly_the_uninterrupted_dataset(root: Path, reference: Path) -> None:
    ds, expected = load(root), load(reference)
    assert ds.meta.total_episodes == KILLED_EPISODES
    assert ds.meta.total_frames == KILLED_EPISODES * KILLED_LENGTH
    assert [e["seed"] for e in read_metadata(root)["episodes"]] == list(range(KILLED_EPISODES))
    for i in range(len(ds)):  # no episode lost, duplicated or mixed up
        np.testing.assert_array_equal(ds[i]["action"].numpy(), expected[i]["action"].numpy())
    np.testing.assert_array_equal(_decoded_frames(root), _decoded_frames(reference))  # frames intact


def test_a_small_collection_by_default_runs_in_this_process(tmp_path, monkeypatch, capsys):
    import multiprocessing

    from lfs_lerobot.cli import main

    def no_pool(method=None):
        raise AssertionError(f"a worker pool ({method}) was started for 2 episodes of 12 steps")

    monkeypatch.setattr(multiprocessing, "get_context", no_pool)
    root = tmp_path / "reacher"
    assert main(["collect", "dataset=dmc_reacher_easy", "episodes=2", "image_size=32", "episode_length=12",
                 "render_quality=fast", f"root={root}"]) == 0
    assert "2 of 2 episodes to collect x 12 steps, 1 camera(s) at 32 px (fast rendering), 1 worker(s) (in " \
           "this process" in capsys.readouterr().out
    assert [e["seed"] for e in read_metadata(root)["episodes"]] == [0, 1]


@pytest.mark.slow
def test_kill_minus_nine_during_the_dataset_build_then_resume_gives_exactly_n_intact_episodes(
    tmp_path, uninterrupted
):
    root = tmp_path / "killed"
    building = root.with_name(root.name + ".building")
    stop = STOP_MID_BUILD.format(frame=KILLED_LENGTH + KILLED_LENGTH // 2)  # frames are being encoded
    proc = _collect_in_a_subprocess(tmp_path, root, KILLED_EPISODES, 1, KILLED_LENGTH, stop)
    _kill_group(_stopped(proc, tmp_path, _staging_dir(root), staged=KILLED_EPISODES))
    assert (building / "meta").is_dir()
    assert building.exists() and not root.exists(), "the kill should land during the build"
    assert len(list(_staging_dir(root).glob("episode_*[0-9].npz"))) == KILLED_EPISODES  # all staged

    collect(reacher_plan(root, episodes=KILLED_EPISODES, episode_length=KILLED_LENGTH))  # the same again
    assert not building.exists() and not _staging_dir(root).exists()
    _assert_exactly_the_uninterrupted_dataset(root, uninterrupted)


@pytest.mark.slow
def test_kill_minus_nine_with_two_workers_then_resume_gives_exactly_n_episodes(tmp_path, uninterrupted):
    root = tmp_path / "killed"
    staging = _staging_dir(root)
    # Killed once slots 0 and 1 are staged and a worker took slot 2: episodes of the pool in flight.
    proc = _collect_in_a_subprocess(tmp_path, root, KILLED_EPISODES, 2, KILLED_LENGTH, STOP_AT_SLOT_2)
    _kill_group(_stopped(proc, tmp_path, staging, staged=2))
    assert sorted(p.name for p in staging.glob("episode_*")) == ["episode_000000.npz", "episode_000001.npz"]
    assert not root.exists()

    # resumed as `lerobot collect` does by default for these 3 small episodes: in this process
    collect(reacher_plan(root, episodes=KILLED_EPISODES, workers=None, episode_length=KILLED_LENGTH))
    _assert_exactly_the_uninterrupted_dataset(root, uninterrupted)


def _collect_in_a_process(root: Path, hash_seed: str) -> subprocess.Popen:
    code = ("import sys; from pathlib import Path; sys.path.insert(0, sys.argv[2]); "
            "from support import reacher_plan; from lfs_lerobot.collect import collect; "
            "collect(reacher_plan(Path(sys.argv[1])))")
    return subprocess.Popen([sys.executable, "-c", code, str(root), str(Path(__file__).parent)],
                            env={**os.environ, "PYTHONHASHSEED": hash_seed})


def test_the_same_data_collected_twice_has_one_fingerprint(tmp_path):
    """Two processes (other hash seeds, other timings) collect the same episodes: the data and videos
    are the same bytes, stats.json the same content in another key order, lfs_lerobot.json other
    times; the fingerprint is the same, and follows a change of what was collected."""
    import json

    from support import expected_fingerprint

    from lfs_lerobot.fingerprint import dataset_fingerprint

    first, second = tmp_path / "first", tmp_path / "second"
    processes = [_collect_in_a_process(first, "1"), _collect_in_a_process(second, "2")]  # at once
    assert [p.wait(timeout=300) for p in processes] == [0, 0]
    files = sorted(p.relative_to(first) for p in first.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(second) for p in second.rglob("*") if p.is_file())
    for rel in files:
        if rel.parts[0] in ("data", "videos"):
            assert (first / rel).read_bytes() == (second / rel).read_bytes(), rel
    stats = [json.loads((root / "meta" / "stats.json").read_text()) for root in (first, second)]
    assert stats[0] == stats[1] and list(stats[0]) != list(stats[1])
    sidecar = [read_metadata(root) for root in (first, second)]
    assert sidecar[0]["seconds_per_episode"] != sidecar[1]["seconds_per_episode"]

    memo = tmp_path / "memo"
    fingerprint = dataset_fingerprint(first, memo)
    assert fingerprint == dataset_fingerprint(second, memo) == expected_fingerprint(first)

    path = second / "meta" / "lfs_lerobot.json"
    edited = read_metadata(second)
    edited["episodes"][0]["seconds"] += 1.0
    path.write_text(json.dumps(edited))
    assert dataset_fingerprint(second, memo) == fingerprint  # a time is not content
    edited["episodes"][0]["return"] += 1.0
    path.write_text(json.dumps(edited))
    assert dataset_fingerprint(second, memo) not in (fingerprint, expected_fingerprint(first))
