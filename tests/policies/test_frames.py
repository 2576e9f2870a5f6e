"""Frames of any size and aspect ratio: the square rule (policies/frame_stack/frames.py), and plain
`lerobot-train` of LfS and a pre-trained-encoder policy on a dataset written with LeRobot's own API alone (two
cameras, one 480x640, 15 fps, no lfs_lerobot metadata), evaluated from the saved checkpoint."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
import torchvision.transforms.functional as TF
from lerobot.datasets import LeRobotDataset
from lerobot.datasets.factory import resolve_delta_timestamps
from lerobot.policies.factory import get_policy_class, make_pre_post_processors

import lerobot_policy_lfs  # noqa: F401  (registers the types)
from lfs_lerobot.policies.frame_stack.frames import DEFAULT_MAX_SIDE, frame_side, square_frames

REPO, FPS, EPISODES, FRAMES = "someone/arm", 15, 2, 8
TOP, WRIST = "observation.images.top", "observation.images.wrist"


def test_the_rule_keeps_the_central_square_and_resizes_it():
    images = torch.rand(2, 3, 3, 6, 8)  # (B, T, C, H, W), wider than tall
    np.testing.assert_array_equal(square_frames(images, 6).numpy(), images[..., 1:7].numpy())
    tall = torch.rand(3, 10, 4)
    np.testing.assert_array_equal(square_frames(tall, 4).numpy(), tall[:, 3:7].numpy())
    big = torch.rand(3, 48, 64)
    expected = TF.resize(big[:, :, 8:56], [16, 16], antialias=True)  # torchvision's own resize
    np.testing.assert_allclose(square_frames(big, 16).numpy(), expected.clamp(0, 1).numpy(), atol=1e-5)
    same = torch.rand(1, 3, 32, 32)
    assert square_frames(same, 32) is same  # square at the policy's side: untouched


def test_the_side_is_the_shorter_side_at_most_256_or_the_policys_image_size():
    assert frame_side((3, 480, 640)) == DEFAULT_MAX_SIDE == 256
    assert frame_side((3, 84, 84)) == 84 and frame_side((3, 120, 90)) == 90
    assert frame_side((3, 480, 640), image_size=32) == 32


def _frame(rng: np.random.Generator, h: int, w: int, t: int) -> np.ndarray:
    """Smooth content that moves with t (cheap to encode), plus some noise."""
    y, x = np.mgrid[0:h, 0:w]
    base = np.stack([x / w, y / h, 0.5 + 0.5 * np.sin((x + 3 * t) / 9.0)], axis=-1) * 200
    return np.clip(base + rng.normal(0, 8, (h, w, 3)), 0, 255).astype(np.uint8)


@pytest.fixture(scope="module")
def foreign_dataset(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("foreign") / "arm"
    image = {"dtype": "video", "names": ["height", "width", "channels"]}
    features = {
        TOP: {**image, "shape": (480, 640, 3)},
        WRIST: {**image, "shape": (60, 80, 3)},
        "observation.state": {"dtype": "float32", "shape": (6,), "names": [f"j{i}" for i in range(6)]},
        "action": {"dtype": "float32", "shape": (6,), "names": [f"j{i}" for i in range(6)]},
    }
    dataset = LeRobotDataset.create(repo_id=REPO, fps=FPS, features=features, root=root, use_videos=True)
    rng = np.random.default_rng(0)
    for _ in range(EPISODES):
        for t in range(FRAMES):
            dataset.add_frame({TOP: _frame(rng, 480, 640, t), WRIST: _frame(rng, 60, 80, t),
                               "observation.state": rng.standard_normal(6).astype(np.float32),
                               "action": rng.uniform(-1, 1, 6).astype(np.float32), "task": "pick it up"})
        dataset.save_episode()
    dataset.finalize()
    return root


def lerobot_train(root: Path, out: Path, *flags: str) -> Path:
    command = [str(Path(sys.executable).with_name("lerobot-train")), "--policy.push_to_hub=false",
               "--policy.device=cpu", f"--dataset.repo_id={REPO}", f"--dataset.root={root}", "--steps=2",
               "--batch_size=4", "--num_workers=0", "--save_freq=2", f"--output_dir={out}",
               "--wandb.enable=false", *flags]
    done = subprocess.run(command, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-4000:]
    return out / "checkpoints" / "last" / "pretrained_model"


def load(model_dir: Path):
    from lerobot.configs.policies import PreTrainedConfig

    config = PreTrainedConfig.from_pretrained(model_dir)
    policy = get_policy_class(config.type).from_pretrained(model_dir, config=config).eval()
    pre, post = make_pre_post_processors(config, pretrained_path=str(model_dir))
    return policy, pre, post


def evaluate_like_lerobot_eval(policy, pre, post, frames: list[dict]) -> torch.Tensor:
    """One frame at a time from the episode start, as lerobot-eval feeds a policy."""
    policy.reset()
    for frame in frames:
        with torch.no_grad():
            action = post(policy.select_action(pre(frame)))
    return action


@pytest.mark.slow
def test_lfs_aug_trains_on_a_480x640_camera_of_a_two_camera_15fps_dataset_and_evaluates(
    foreign_dataset, tmp_path
):
    model_dir = lerobot_train(foreign_dataset, tmp_path / "run", "--policy.type=lfs_aug",
                              "--policy.image_key=top", "--policy.image_size=32")
    policy, pre, post = load(model_dir)
    assert policy.side == 32 and policy.crop_size == 28  # 480x640 -> 480x480 -> 32, crop 0.875
    names = {type(step).__name__ for step in pre.steps}
    assert "SquareFramesProcessorStep" in names

    # Training and evaluation see the same frames: the training path (stacked frames from LeRobot's
    # loader through the saved preprocessor) equals the evaluation path fed frame by frame.
    stacked = LeRobotDataset(REPO, root=foreign_dataset, delta_timestamps=resolve_delta_timestamps(
        policy.config, LeRobotDataset(REPO, root=foreign_dataset).meta))
    single = LeRobotDataset(REPO, root=foreign_dataset)
    t = 4  # frames 2, 3, 4 of episode 0
    with torch.no_grad():
        trained_path = post(policy.predict(pre({k: v[None] for k, v in stacked[t].items()
                                                if isinstance(v, torch.Tensor)})))
    frames = [{TOP: single[i][TOP][None], WRIST: single[i][WRIST][None]} for i in range(t + 1)]
    evaluated = evaluate_like_lerobot_eval(policy, pre, post, frames)
    assert evaluated.shape == (1, 6) and torch.isfinite(evaluated).all()
    torch.testing.assert_close(evaluated, trained_path, atol=1e-5, rtol=1e-4)

    # Only the central 480x480 counts: changing the side bands leaves the action, the centre does not.
    sides = [{**f, TOP: f[TOP].clone()} for f in frames]
    for f in sides:
        f[TOP][..., :80], f[TOP][..., -80:] = 0.0, 1.0
    torch.testing.assert_close(evaluate_like_lerobot_eval(policy, pre, post, sides), evaluated)
    centre = [{**f, TOP: f[TOP].clone()} for f in frames]
    centre[-1][TOP][..., 200:280, 280:360] = 1.0
    assert not torch.allclose(evaluate_like_lerobot_eval(policy, pre, post, centre), evaluated)


@pytest.mark.slow
def test_a_frozen_pretrained_encoder_trains_on_the_other_camera_with_its_feature_cache(
    foreign_dataset, tmp_path
):
    cache = tmp_path / "cache"
    model_dir = lerobot_train(foreign_dataset, tmp_path / "run", "--policy.type=r3m",
                              "--policy.image_key=wrist", "--policy.random_weights=true",
                              "--policy.resize_size=32", "--policy.crop_size=28",
                              f"--policy.feature_cache_dir={cache}")
    policy, pre, post = load(model_dir)
    assert policy.camera_key == WRIST and policy.side == 60  # 60x80 -> the central 60x60
    # the cached features, not the content-hash memo (.fingerprints) beside them
    stored = next(p for p in cache.iterdir() if p.is_dir() and not p.name.startswith("."))
    from safetensors.torch import load_file

    features = load_file(stored / "features.safetensors")["features"]
    single = LeRobotDataset(REPO, root=foreign_dataset)
    with torch.no_grad():  # the cache embedded each frame through the same square rule as evaluation
        for i in (0, 9):
            frame = single[i][WRIST][None]
            live = policy.encoder(pre({WRIST: frame, TOP: single[i][TOP][None]})[WRIST])
            torch.testing.assert_close(features[i][None], live, atol=1e-4, rtol=1e-4)
    frames = [{TOP: single[i][TOP][None], WRIST: single[i][WRIST][None]} for i in range(3)]
    action = evaluate_like_lerobot_eval(policy, pre, post, frames)
    assert action.shape == (1, 6) and torch.isfinite(action).all()
