"""Training augmentations: exact shift, one draw per sample shared by its stack, none in eval."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from lfs_policy_helpers import POLICY_TYPES, build_policy, random_batch
from PIL import Image

from lfs_lerobot.policies.augment import (
    SKIMAGE_OVERLAYS,
    center_crop,
    color_jitter,
    overlay_images,
    random_overlay,
    random_shift,
)

JITTER = {"brightness": 0.4, "contrast": 0.4, "saturation": 0.4, "hue": 0.5}


def manual_shift(image: torch.Tensor, pad: int, row: int, col: int) -> torch.Tensor:
    """(C, H, W): slice of the replicate-padded image at offset (row, col)."""
    h, w = image.shape[-2:]
    padded = F.pad(image[None], (pad, pad, pad, pad), mode="replicate")[0]
    return padded[:, row : row + h, col : col + w]


def test_shift_is_exact_integer_translation():
    stack = torch.rand(3, 2, 3, 8, 10)
    pad = 2
    shifts = torch.tensor([[0, 4], [2, 2], [4, 1]])
    out = random_shift(stack, pad, shifts=shifts)
    for i, (r, c) in enumerate(shifts.tolist()):
        for t in range(2):
            assert torch.equal(out[i, t], manual_shift(stack[i, t], pad, r, c))
    assert torch.equal(out[1], stack[1])  # offset (pad, pad) = no translation
    # Away from the border: offset (0, 4) = content moved 2 px down and 2 px left.
    assert torch.equal(out[0, :, :, 2:, :-2], stack[0, :, :, :-2, 2:])


def test_random_shift_is_shared_across_the_stack():
    stack = torch.rand(5, 3, 3, 12, 12)
    pad = 3
    out = random_shift(stack, pad, generator=torch.Generator().manual_seed(7))
    shifts = torch.randint(0, 2 * pad + 1, (5, 2), generator=torch.Generator().manual_seed(7))
    for i, (r, c) in enumerate(shifts.tolist()):
        for t in range(3):  # every frame of sample i moved by the same (r, c)
            assert torch.equal(out[i, t], manual_shift(stack[i, t], pad, r, c))
    assert len({tuple(s) for s in shifts.tolist()}) > 1  # and samples get different shifts


def test_shift_zero_pad_is_identity_and_center_crop():
    stack = torch.rand(2, 3, 3, 8, 8)
    assert random_shift(stack, 0) is stack
    assert torch.equal(center_crop(stack, 4), stack[..., 2:6, 2:6])


def same_image_batch(b: int = 4, t: int = 3, size: int = 8) -> torch.Tensor:
    """One random image repeated over samples and frames."""
    return torch.rand(3, size, size, generator=torch.Generator().manual_seed(0)).expand(b, t, 3, size, size)


def assert_shared_and_distinct(out: torch.Tensor) -> None:
    for t in range(1, out.shape[1]):
        assert torch.equal(out[:, t], out[:, 0]), "one draw per sample, for all of its frames"
    for i in range(out.shape[0]):
        for j in range(i + 1, out.shape[0]):
            assert not torch.allclose(out[i], out[j]), "samples get independent draws"


def test_color_jitter_shared_across_stack_and_differs_between_samples():
    out = color_jitter(same_image_batch(), **JITTER, generator=torch.Generator().manual_seed(1))
    assert out.shape == (4, 3, 3, 8, 8)
    assert out.min() >= 0 and out.max() <= 1
    assert_shared_and_distinct(out)


def test_color_jitter_zero_strength_is_identity_and_hue_keeps_gray():
    x = torch.rand(2, 3, 3, 8, 8)
    assert torch.allclose(color_jitter(x, 0, 0, 0, 0), x, atol=1e-5)
    gray = torch.rand(2, 3, 1, 8, 8).expand(2, 3, 3, 8, 8)
    assert torch.allclose(color_jitter(gray, 0, 0, 0, 0.5), gray, atol=1e-5)
    # A pure hue turn of a saturated color changes it.
    red = torch.zeros(1, 1, 3, 2, 2)
    red[:, :, 0] = 0.8
    assert not torch.allclose(color_jitter(red.expand(4, 1, 3, 2, 2), 0, 0, 0, 0.5), red, atol=1e-2)


def test_random_overlay_blends_one_image_per_sample():
    bank = (torch.arange(1, 6, dtype=torch.uint8) * 40).view(5, 1, 1, 1).expand(5, 3, 8, 8).contiguous()
    stack = torch.full((6, 3, 3, 8, 8), 0.2)
    g = torch.Generator().manual_seed(3)
    out = random_overlay(stack, bank, alpha=0.5, generator=g)
    idx = torch.randint(0, 5, (6,), generator=torch.Generator().manual_seed(3))
    expected = 0.5 * 0.2 + 0.5 * bank[idx].float()[:, None] / 255
    assert torch.allclose(out, expected.expand_as(out))
    assert_shared_and_distinct(random_overlay(same_image_batch(), overlay_images(None, 8, 8), 0.5,
                                              generator=torch.Generator().manual_seed(0)))


def test_overlay_images_default_bank_is_skimage_and_cached():
    bank = overlay_images(None, 16, 20)
    assert bank.shape == (len(SKIMAGE_OVERLAYS), 3, 16, 20) and bank.dtype == torch.uint8
    assert overlay_images(None, 16, 20) is bank  # loaded once
    assert bank.float().std() > 10  # real pictures, not blank


def test_overlay_images_from_a_folder(tmp_path):
    (tmp_path / "sub").mkdir()
    Image.fromarray(np.full((30, 40, 3), 200, np.uint8)).save(tmp_path / "a.png")
    Image.fromarray(np.full((10, 10), 50, np.uint8)).save(tmp_path / "sub" / "b.jpg")  # grayscale
    Image.fromarray(np.full((12, 12, 4), 90, np.uint8)).save(tmp_path / "c.png")  # RGBA
    (tmp_path / "notes.txt").write_text("not an image")
    bank = overlay_images(str(tmp_path), 6, 6, 10)
    assert bank.shape == (3, 3, 6, 6)
    assert sorted(bank[:, 0, 0, 0].tolist()) == [50, 90, 200]
    assert overlay_images(str(tmp_path), 6, 6, 2).shape[0] == 2
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="holds no images"):
        overlay_images(str(tmp_path / "empty"), 6, 6, 10)


@pytest.mark.parametrize("policy_type", POLICY_TYPES)
def test_augmentation_only_in_training(policy_type):
    policy = build_policy(policy_type)
    batch = random_batch()
    policy.eval()
    with torch.no_grad():
        first, second = policy.predict(batch), policy.predict(batch)
    assert torch.equal(first, second)
    policy.train()
    with torch.no_grad():  # same input, batch statistics identical: only the augmentation can differ
        first, second = policy.predict(batch), policy.predict(batch)
    assert torch.equal(first, second) == (policy_type == "lfs")


def test_overlay_policy_reads_overlay_dir(tmp_path):
    for k in range(2):
        Image.fromarray(np.full((20, 20, 3), 100 * k, np.uint8)).save(tmp_path / f"{k}.png")
    policy = build_policy("lfs_overlay", overlay_dir=str(tmp_path))
    loss, _ = policy.train()(random_batch())
    assert torch.isfinite(loss)
    assert policy.overlay_bank(torch.device("cpu")).shape == (2, 3, policy.crop_size, policy.crop_size)


@pytest.mark.parametrize(("side", "pad", "size"), [(16, 2, 12), (16, 3, 12), (84, 4, 74), (16, 4, 14)])
def test_shift_and_crop_equals_shift_then_center_crop_exactly(side, pad, size):
    """One copy into channels-last frames, the same pixels; (16, 4, 14): the margin (1) is under the
    pad, so the window reaches the replicated border and the two-step path runs."""
    from lfs_lerobot.policies.augment import shift_and_crop

    stack = torch.rand(5, 3, 3, side, side, generator=torch.Generator().manual_seed(0))
    shifts = torch.randint(0, 2 * pad + 1, (5, 2), generator=torch.Generator().manual_seed(1))
    fast = shift_and_crop(stack, pad, size, shifts=shifts)
    assert torch.equal(fast, center_crop(random_shift(stack, pad, shifts=shifts), size))
    assert fast.flatten(0, 1).is_contiguous(memory_format=torch.channels_last)
