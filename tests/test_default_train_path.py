"""The training path `lerobot train` runs by default: 2 DataLoader workers, forked, reading LeRobot's
dataset through the decoded-frame cache (LFS_FRAME_CACHE=1, lfs_lerobot/frame_cache.py); against the
in-process loader reading through LeRobot's own video decoder. tests/test_frame_cache.py compares
the items themselves; here: whole runs, a changed video, the timestamp error, turning it off."""

from __future__ import annotations

import os
import re
import shlex
import shutil
from itertools import islice
from pathlib import Path

import pytest
import torch
from lerobot.datasets import LeRobotDataset, dataset_reader
from lerobot.datasets.dataset_reader import DatasetReader
from lerobot.datasets.video_utils import FrameTimestampError, decode_video_frames, encode_video_frames
from PIL import Image

from lfs_lerobot import frame_cache
from lfs_lerobot.cli import main
from lfs_lerobot.hashing import sha256_file

CAMERA = "observation.images.fixed"
FPS = 25
# LeRobot's log line of a training step (log_freq=1: every step), e.g.
# "step:3 smpl:12 ep:1 epch:0.50 loss:0.412 grdn:2.113 lr:1.0e-04 updt_s:0.105 data_s:0.012"
STEP_LOG = re.compile(r"step:(\S+) .*?loss:(\S+) grdn:(\S+) lr:(\S+)")


@pytest.fixture
def cache_home(tmp_path, monkeypatch):
    """A fresh $HF_LEROBOT_HOME (so the frame cache's files are this test's) and LeRobot's reads
    restored after the test (frame_cache.enable() patches them)."""
    home = tmp_path / "home"
    monkeypatch.setenv("HF_LEROBOT_HOME", str(home))
    monkeypatch.setattr(frame_cache, "_opened", {})
    monkeypatch.setattr(dataset_reader, "decode_video_frames", dataset_reader.decode_video_frames)
    monkeypatch.setattr(DatasetReader, "get_item", DatasetReader.get_item)
    return home


def cache_files(home: Path) -> list[Path]:
    return sorted((home / "lfs" / "frame_cache").glob("*.npy"))


def copy_dataset(source: Path, target: Path) -> tuple[Path, Path]:
    """A copy of the session's dataset whose video may be changed; its (root, one video file)."""
    shutil.copytree(source, target)
    (video,) = sorted((target / "videos").rglob("*.mp4"))
    return target, video


def video_frames(video: Path) -> torch.Tensor:
    """Every frame of `video` as LeRobot's own decoder returns it: (N, C, H, W) uint8."""
    from torchcodec.decoders import VideoDecoder

    count = VideoDecoder(str(video)).metadata.num_frames
    return decode_video_frames(video, [i / FPS for i in range(count)], 1e-4, return_uint8=True)


def replace_video(video: Path, frames: torch.Tensor, scratch: Path) -> None:
    """Encode `frames` ((N, C, H, W) uint8) with LeRobot's encoder (its default codec, the dataset's fps)
    and put the new file in the old one's place."""
    pngs = scratch / "frames"
    pngs.mkdir(parents=True)
    for i, frame in enumerate(frames.permute(0, 2, 3, 1).numpy()):
        Image.fromarray(frame).save(pngs / f"frame-{i:06d}.png")
    encoded = scratch / "video.mp4"
    encode_video_frames(pngs, encoded, FPS)
    os.replace(encoded, video)


def train_log(capfd) -> tuple[str, list[tuple[str, ...]]]:
    """What `lerobot train` and its lerobot-train printed; LeRobot's per-step (step, loss, grad norm, lr)."""
    out, err = capfd.readouterr()
    printed = out + err
    return printed, [m.groups() for m in STEP_LOG.finditer(printed)]


def lerobot_train_line(printed: str) -> list[str]:
    """The printed `lerobot-train` command, split as a shell would (with any variable before it)."""
    starts = ("lerobot-train ", "LFS_FRAME_CACHE=")
    line = next(x for x in printed.splitlines() if x.strip().startswith(starts))
    return shlex.split(line)


def weights(run_dir: Path) -> dict[str, torch.Tensor]:
    from safetensors.torch import load_file

    return load_file(run_dir / "checkpoints" / "last" / "pretrained_model" / "model.safetensors")


@pytest.mark.slow
def test_default_workers_and_frame_cache_train_exactly_as_the_in_process_decoder(
    tmp_path, tiny_reacher_dataset, monkeypatch, capfd
):
    """`lerobot train` as it runs by default (num_workers=2 forked, the frame cache) and with
    num_workers=0 and frame_cache=false: the same loss, gradient norm and learning rate at every step
    (log_freq=1), and bit-equal weights after the last, so the same batches in the same order.

    9 steps of batch 4 over 24 frames: into a second epoch. Policy `lfs`: its training step draws no
    random numbers. With lfs_aug the runs part from the second epoch on, by PyTorch's construction, not
    the data: each epoch's in-process loader iterator draws a base seed from the global RNG, the
    persistent workers' loader (LeRobot's default) only its first, so the random shifts differ after
    that; the batches themselves are compared across epochs in the next test."""
    common = ["train", "policy=lfs", "dataset=dmc_reacher_easy", f"root={tiny_reacher_dataset}",
              "steps=9", "batch_size=4", "eval_episodes=1", "device=cpu", "protocol=final", "seed=3",
              "--log_freq=1"]
    runs = {}
    settings = (("default", [], None), ("plain", ["num_workers=0", "frame_cache=false"], "1"))
    for name, keys, shell_cache in settings:
        home = tmp_path / f"home-{name}"
        monkeypatch.setenv("HF_LEROBOT_HOME", str(home))
        if shell_cache:  # exported for plain lerobot-train: frame_cache=false must still turn it off
            monkeypatch.setenv("LFS_FRAME_CACHE", shell_cache)
        capfd.readouterr()
        assert main([*common, *keys, f"output_dir={tmp_path / name}"]) == 0
        printed, steps = train_log(capfd)
        runs[name] = (lerobot_train_line(printed), steps, cache_files(home), weights(tmp_path / name))

    command, steps, files, trained = runs["default"]
    assert command[0] == "LFS_FRAME_CACHE=1" and command[1].startswith("LFS_TRAIN_LOSS=")
    assert command[2:4] == ["MALLOC_MMAP_MAX_=0", f"MALLOC_TRIM_THRESHOLD_={1 << 40}"]  # heap kept
    assert command[4] == "lerobot-train"
    assert "--num_workers=2" in command and "--dataloader_multiprocessing_context=fork" in command
    assert len(files) == 1  # the run read its frames from the cache, built for the one video file
    plain_command, plain_steps, plain_files, plain_trained = runs["plain"]
    assert plain_command[0] == "LFS_FRAME_CACHE=0" and plain_command[4] == "lerobot-train"
    assert "--num_workers=0" in plain_command
    assert not any(a.startswith("--dataloader_multiprocessing_context") for a in plain_command)
    assert plain_files == []  # LeRobot's own decoder: no cache built

    assert [s[0] for s in steps] == [str(i) for i in range(1, 10)]  # every step logged, in each run
    assert steps == plain_steps
    assert len({s[1] for s in steps}) > 1  # the losses differ from step to step: a real comparison
    assert trained.keys() == plain_trained.keys()
    for key, value in trained.items():
        assert torch.equal(value, plain_trained[key]), key


def lerobot_train_loader(values: dict[str, str]):
    """The DataLoader `lerobot-train` builds for the `lerobot train` run of `values`: its config parsed
    from the run's flags, LeRobot's make_dataset, EpisodeAwareSampler and worker options."""
    import draccus
    from lerobot.configs.train import TrainPipelineConfig
    from lerobot.datasets import EpisodeAwareSampler
    from lerobot.datasets.factory import make_dataset
    from lerobot.scripts.lerobot_train import _dataloader_worker_kwargs

    from lfs_lerobot.cli.train import TrainPlan

    cfg = draccus.parse(config_class=TrainPipelineConfig, args=TrainPlan(values).lerobot_train_args())
    cfg.validate()
    dataset = make_dataset(cfg)
    sampler = EpisodeAwareSampler(
        dataset.meta.episodes["dataset_from_index"], dataset.meta.episodes["dataset_to_index"],
        episode_indices_to_use=dataset.episodes,
        drop_n_last_frames=getattr(cfg.policy, "drop_n_last_frames", 0), shuffle=True, seed=cfg.seed,
        absolute_to_relative_idx=dataset.absolute_to_relative_idx)
    return torch.utils.data.DataLoader(dataset, num_workers=cfg.num_workers, batch_size=cfg.batch_size,
                                       shuffle=False, sampler=sampler, drop_last=False,
                                       **_dataloader_worker_kwargs(cfg))


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:This process .* is multi-threaded:DeprecationWarning")  # as lerobot-train
def test_default_loader_yields_the_in_process_decoders_batches_epoch_after_epoch(
    tmp_path, tiny_reacher_dataset, cache_home
):
    """The loader of the default run (2 persistent forked workers, prefetching, the frame cache) and of
    num_workers=0 frame_cache=false, built as lerobot-train builds them, on the same seed: the same
    batches, key by key, over 3 epochs (18 batches of 4 from 24 frames), the default one holding only
    the keys the policy reads."""
    from lerobot.utils.utils import cycle

    values = {"policy": "lfs_aug", "dataset": "dmc_reacher_easy", "root": str(tiny_reacher_dataset),
              "steps": "18", "batch_size": "4", "protocol": "final", "seed": "3", "device": "cpu",
              "output_dir": str(tmp_path / "run")}
    frame_cache.enable()
    default = lerobot_train_loader(values)
    assert default.num_workers == 2 and default.persistent_workers
    assert default.multiprocessing_context.get_start_method() == "fork"
    cached = list(islice(cycle(default), 18))
    assert len(cache_files(cache_home)) == 1
    frame_cache.disable()
    plain = lerobot_train_loader({**values, "num_workers": "0", "frame_cache": "false"})
    assert plain.num_workers == 0
    decoded = list(islice(cycle(plain), 18))

    orders = [batch["index"].tolist() for batch in decoded]
    assert sorted(sum(orders[:6], [])) == list(range(24)) and orders[:6] != orders[6:12]  # reshuffled
    # the default loader reads only what lfs_aug reads: its camera, the action and the bookkeeping
    read = {CAMERA, f"{CAMERA}_is_pad"}
    for step, (got, expected) in enumerate(zip(cached, decoded, strict=True)):
        unread = {k for k in expected if k.startswith(("observation.", "next.")) and k not in read}
        assert "observation.environment_state" in unread and got.keys() == expected.keys() - unread
        for key, value in got.items():
            value = expected[key]
            if isinstance(value, torch.Tensor):
                assert got[key].dtype == value.dtype and torch.equal(got[key], value), (step, key)
            else:
                assert got[key] == value, (step, key)


def test_a_changed_video_is_decoded_again(tmp_path, tiny_reacher_dataset, cache_home):
    """The cache file is named by the video's sha256: a video re-encoded in place gets a new cache file
    (also within one process), whose frames are those LeRobot's decoder reads from the new video."""
    root, video = copy_dataset(tiny_reacher_dataset, tmp_path / "data")
    timestamps = [i / FPS for i in range(24)]
    before = frame_cache.cached_decode_video_frames(video, timestamps, 1e-4, return_uint8=True)
    (first,) = cache_files(cache_home)

    replace_video(video, 255 - before, tmp_path / "scratch")  # the same length and fps, colours inverted
    after = frame_cache.cached_decode_video_frames(video, timestamps, 1e-4, return_uint8=True)
    files = cache_files(cache_home)
    assert len(files) == 2 and first in files  # a new file beside the old video's
    new = next(f for f in files if f != first)
    assert new.stem == sha256_file(video)
    expected = video_frames(video)  # LeRobot's decode_video_frames, first opened on the new video here
    assert torch.equal(after, expected)
    def distance(a, b):
        return (a.float() - b.float()).abs().mean()

    assert distance(after, 255 - before) < 10 < 50 < distance(after, before)  # the new video's frames
    # Through LeRobot's dataset, in a new reader too: the new frames.
    frame_cache.enable()
    ds = LeRobotDataset("lfs/dmc_reacher_easy", root=root)
    assert torch.equal(ds[5][CAMERA], expected[5] / 255.0)


def test_a_timestamp_without_a_frame_raises_lerobots_frame_timestamp_error(tmp_path, tiny_reacher_dataset,
                                                                           cache_home):
    video = next((tiny_reacher_dataset / "videos").rglob("*.mp4"))
    between = 3.5 / FPS  # half-way between two frames
    with pytest.raises(FrameTimestampError, match=r"No frame within 0\.001 s of timestamps \[0\.14\] in "):
        frame_cache.cached_decode_video_frames(video, [0.0, between], 1e-3)
    with pytest.raises(FrameTimestampError):  # LeRobot's own decoder refuses it too
        decode_video_frames(video, [0.0, between], 1e-3)
    for outside in (-1 / FPS, 24 / FPS, 100.0):  # before the first frame, past the last
        with pytest.raises(FrameTimestampError, match=re.escape(f"timestamps [{outside}] in {video}")):
            frame_cache.cached_decode_video_frames(video, [0.0, outside], 1e-3)
    # Within the tolerance, the nearest frame.
    near, on = (frame_cache.cached_decode_video_frames(video, [ts], 1e-3, return_uint8=True)
                for ts in (3 / FPS + 1e-4, 3 / FPS))
    assert torch.equal(near, on)


@pytest.mark.filterwarnings("ignore:This process .* is multi-threaded:DeprecationWarning")  # as lerobot-train
def test_a_video_shorter_than_its_timestamps_fails_in_the_loaders_workers_with_the_message(
    tmp_path, tiny_reacher_dataset, cache_home
):
    """As `lerobot train` loads by default (2 forked workers, the cache): an episode whose frames the
    video lacks raises FrameTimestampError in the training process, naming the timestamps and video."""
    root, video = copy_dataset(tiny_reacher_dataset, tmp_path / "data")
    replace_video(video, video_frames(video)[:12], tmp_path / "scratch")  # episode 0's frames only
    frame_cache.enable()
    ds = LeRobotDataset("lfs/dmc_reacher_easy", root=root)
    assert ds[11][CAMERA].shape == (3, 32, 32)  # episode 0 still reads
    loader = torch.utils.data.DataLoader(ds, batch_size=4, num_workers=2, multiprocessing_context="fork")
    message = rf"No frame within .* of timestamps \[0\.48\] in {re.escape(str(video))}"
    with pytest.raises(FrameTimestampError, match=message):
        for _ in loader:
            pass


def test_frame_cache_false_runs_lerobot_train_on_lerobots_decoder(tiny_reacher_dataset, tmp_path,
                                                                    monkeypatch):
    """The lerobot-train command each setting runs: frame_cache=false gives neither LFS_FRAME_CACHE=1 nor
    the fork context (LeRobot's decoder is not fork-safe), and LFS_FRAME_CACHE=0 where the shell
    exported LFS_FRAME_CACHE=1, which lerobot-train would otherwise inherit."""
    from lfs_lerobot.cli import train

    calls = []
    monkeypatch.setattr(train, "run_script", lambda name, args, env=None: calls.append((args, env)) or 1)
    base = ["train", "policy=lfs_aug", "dataset=dmc_reacher_easy", f"root={tiny_reacher_dataset}", "steps=2"]
    monkeypatch.delenv("LFS_FRAME_CACHE", raising=False)
    for n, keys in enumerate(([], ["frame_cache=false"])):
        assert main([*base, *keys, f"output_dir={tmp_path / str(n)}"]) == 1  # lerobot-train's exit code
    monkeypatch.setenv("LFS_FRAME_CACHE", "1")
    assert main([*base, "frame_cache=false", f"output_dir={tmp_path / 'shell'}"]) == 1
    (on, on_env), (off, off_env), (shell, shell_env) = calls
    always = {"LFS_TRAIN_LOSS", "MALLOC_MMAP_MAX_", "MALLOC_TRIM_THRESHOLD_"}  # loss record, allocator
    cache = {k: v for k, v in on_env.items() if k not in always}
    assert cache == {"LFS_FRAME_CACHE": "1"} and "--dataloader_multiprocessing_context=fork" in on
    assert "--num_workers=2" in on and "--num_workers=2" in off
    assert off_env.keys() == always
    assert not any(a.startswith("--dataloader_multiprocessing_context") for a in off)
    assert shell_env["LFS_FRAME_CACHE"] == "0"
    assert [a for a in shell if "--output_dir" not in a] == [a for a in off if "--output_dir" not in a]
