"""The four LfS policy types through LeRobot's factory: training step, eval history, BatchNorm,
save/load, and registry resolution."""

from __future__ import annotations

import subprocess
import sys

import pytest
import torch
from lerobot.configs import PreTrainedConfig
from lerobot.configs.types import FeatureType, PolicyFeature
from lerobot.policies.factory import get_policy_class, make_policy_config, make_pre_post_processors
from lerobot.utils.constants import ACTION
from lfs_policy_helpers import ACTION_DIM, CAMERA, POLICY_TYPES, SIZE, build_policy, random_batch
from torch import nn

import lerobot_policy_lfs  # noqa: F401  (import = registration)
from lfs_lerobot.policies.lfs.configuration_lfs import AUGMENTATIONS, LfsConfig
from lfs_lerobot.policies.lfs.modeling_lfs import LfsPolicy

AUGMENTATION_OF = {"lfs": "none", "lfs_aug": "shift", "lfs_jitter": "jitter", "lfs_overlay": "overlay"}


def warm_up(policy: LfsPolicy, steps: int = 2) -> None:
    """A few training forwards so the BatchNorm running stats move away from their init."""
    policy.train()
    with torch.no_grad():
        for seed in range(steps):
            policy(random_batch(seed=100 + seed))


@pytest.mark.parametrize("policy_type", POLICY_TYPES)
def test_forward_backward(policy_type):
    policy = build_policy(policy_type)
    assert policy.config.augmentation == AUGMENTATION_OF[policy_type]
    policy.train()
    loss, info = policy(random_batch())
    assert loss.dim() == 0 and torch.isfinite(loss)
    assert isinstance(info["mse"], float)
    loss.backward()
    grads = [p.grad for p in policy.parameters()]
    assert all(g is not None and torch.isfinite(g).all() for g in grads)
    per_sample, _ = policy(random_batch(), reduction="none")
    assert per_sample.shape == (4,)


@pytest.mark.parametrize("policy_type", POLICY_TYPES)
def test_select_action_matches_stacked_forward_and_reset(policy_type):
    policy = build_policy(policy_type)
    warm_up(policy)
    policy.eval()
    frames = torch.rand(5, 2, 3, SIZE, SIZE, generator=torch.Generator().manual_seed(1))  # (time, B, ...)
    policy.reset()
    for t in range(5):
        action = policy.select_action({CAMERA: frames[t]})
        assert action.shape == (2, ACTION_DIM)
        history = frames[[max(i, 0) for i in range(t - 2, t + 1)]].transpose(0, 1)  # first frame repeated
        with torch.no_grad():
            expected = policy.predict({CAMERA: history})
        assert torch.allclose(action, expected, atol=1e-6)
    # Without reset the history carries over; after reset it restarts from the new first frame.
    new = torch.rand(2, 3, SIZE, SIZE, generator=torch.Generator().manual_seed(2))
    with torch.no_grad():
        fresh = policy.predict({CAMERA: new})  # a single frame is repeated over the stack
        continued = policy.predict({CAMERA: torch.stack([frames[3], frames[4], new], dim=1)})
    assert (continued - fresh).abs().max() > 1e-5  # an untrained net's actions differ little
    assert torch.allclose(policy.select_action({CAMERA: new}), continued, atol=1e-6)
    policy.reset()
    assert len(policy._history) == 0
    assert torch.allclose(policy.select_action({CAMERA: new}), fresh, atol=1e-6)


def test_batchnorm_uses_running_stats_in_eval():
    policy = build_policy("lfs")
    warm_up(policy)
    bns = [m for m in policy.modules() if isinstance(m, nn.BatchNorm2d)]
    assert bns and all(not torch.allclose(bn.running_mean, torch.zeros_like(bn.running_mean)) for bn in bns)
    before = [bn.running_mean.clone() for bn in bns]
    batch = random_batch()
    one = {CAMERA: batch[CAMERA][:1]}
    policy.eval()
    with torch.no_grad():
        # Running stats: a sample's action does not depend on the rest of the batch.
        assert torch.allclose(policy.predict(batch)[:1], policy.predict(one), atol=1e-6)
    assert all(torch.equal(b, bn.running_mean) for b, bn in zip(before, bns, strict=True))
    policy.train()
    with torch.no_grad():  # batch statistics: it does
        assert not torch.allclose(policy.predict(batch)[:1], policy.predict(one), atol=1e-4)


@pytest.mark.parametrize("policy_type", POLICY_TYPES)
def test_save_load_round_trip(policy_type, tmp_path):
    policy = build_policy(policy_type, jitter_hue=0.25, overlay_alpha=0.4)
    warm_up(policy)
    policy.eval()
    batch = random_batch(seed=5)
    with torch.no_grad():
        expected = policy.predict(batch)
    policy.save_pretrained(tmp_path)
    loaded = get_policy_class(policy_type).from_pretrained(tmp_path)
    assert type(loaded) is type(policy) and not loaded.training
    assert loaded.config.type == policy_type
    assert (loaded.config.jitter_hue, loaded.config.overlay_alpha) == (0.25, 0.4)
    assert loaded.config.augmentation == AUGMENTATION_OF[policy_type]
    with torch.no_grad():
        assert torch.equal(loaded.predict(batch), expected)
    config = PreTrainedConfig.from_pretrained(tmp_path)
    assert type(config) is type(policy.config)


def test_fresh_interpreter_knows_types_after_plugin_import():
    code = ("import lerobot_policy_lfs; from lerobot.configs import PreTrainedConfig; "
            "print(' '.join(sorted(PreTrainedConfig.get_known_choices())))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert set(POLICY_TYPES) <= set(out.split())


def test_registry_knows_all_types():
    known = PreTrainedConfig.get_known_choices()
    for policy_type in POLICY_TYPES:
        assert policy_type in known
        config_cls = PreTrainedConfig.get_choice_class(policy_type)
        assert issubclass(config_cls, LfsConfig) and config_cls.__name__.endswith("Config")
        policy_cls = get_policy_class(policy_type)
        assert issubclass(policy_cls, LfsPolicy)
        assert policy_cls.name == policy_type and policy_cls.config_class is config_cls


@pytest.mark.parametrize("policy_type", POLICY_TYPES)
def test_processors_resolve(policy_type):
    policy = build_policy(policy_type)
    pre, post = make_pre_post_processors(policy.config)
    pre_steps = {type(s).__name__ for s in pre.steps}
    assert {"DeviceProcessorStep", "NormalizerProcessorStep"} <= pre_steps
    assert "UnnormalizerProcessorStep" in {type(s).__name__ for s in post.steps}
    frame = torch.rand(3, SIZE, SIZE)
    out = pre({CAMERA: frame})
    assert torch.equal(out[CAMERA], frame[None])  # batched, pixels untouched (VISUAL: IDENTITY)


def test_config_validation():
    assert set(AUGMENTATION_OF.values()) == set(AUGMENTATIONS)
    with pytest.raises(ValueError, match="Unknown augmentation"):
        make_policy_config("lfs", augmentation="rotate")
    with pytest.raises(ValueError, match="jitter_hue"):
        make_policy_config("lfs_jitter", jitter_hue=0.7)
    with pytest.raises(ValueError, match="overlay_alpha"):
        make_policy_config("lfs_overlay", overlay_alpha=1.5)
    with pytest.raises(ValueError, match="jitter_contrast"):
        make_policy_config("lfs_jitter", jitter_contrast=-0.1)


def test_paper_sizes_at_256():
    """256 px frames -> 224 crop -> 1568 features per frame -> head on 3 * 1568."""
    policy = build_policy_at(256)
    assert policy.crop_size == 224 and policy.shift_pad == 12
    assert policy.encoder.out_dim == 1568
    assert policy.head[0].in_features == 3 * 1568
    expected_head = (3 * 1568 + 1) * 256 + 2 * 257 * 256 + 257 * ACTION_DIM
    assert sum(p.numel() for p in policy.head.parameters()) == expected_head


def build_policy_at(size: int) -> LfsPolicy:
    """The Policy class built directly from PolicyFeatures (the other path besides make_policy)."""
    config = make_policy_config(
        "lfs_aug", device="cpu",
        input_features={CAMERA: PolicyFeature(type=FeatureType.VISUAL, shape=(3, size, size))},
        output_features={ACTION: PolicyFeature(type=FeatureType.ACTION, shape=(ACTION_DIM,))},
    )  # fmt: skip
    return get_policy_class("lfs_aug")(config)


def plain_path_loss(policy: LfsPolicy, batch: dict) -> torch.Tensor:
    """The training step written out as the paper describes it, in PyTorch's default layout: pad and
    shift (replicate), then center crop, then the ConvNet per frame, Flare fusion and the MLP."""
    from lfs_lerobot.policies.augment import center_crop, random_shift
    from lfs_lerobot.policies.frame_stack.modeling_frame_stack import flare_fuse

    stack = batch[CAMERA]
    if policy.shift_pad:
        stack = random_shift(stack, policy.shift_pad)
    frames = center_crop(stack, policy.crop_size).contiguous()
    b, t = frames.shape[:2]
    features = policy.encoder(frames.flatten(0, 1)).view(b, t, -1)
    pred = policy.head(flare_fuse(features))
    return ((pred - batch[ACTION]) ** 2).mean()


def float64_batch(b: int, size: int, g: torch.Generator) -> dict[str, torch.Tensor]:
    return {CAMERA: torch.rand(b, 3, 3, size, size, generator=g, dtype=torch.float64),
            ACTION: torch.rand(b, ACTION_DIM, generator=g, dtype=torch.float64)}


def assert_same_step_as_the_plain_path(policy: LfsPolicy, batch: dict) -> None:
    """The policy's own training loss and gradients equal `plain_path_loss`'s, with the same shifts."""
    results = []
    for plain in (False, True):
        policy.zero_grad()
        torch.manual_seed(11)  # the same shifts for both paths
        loss = plain_path_loss(policy, batch) if plain else policy(batch)[0]
        loss.backward()
        results.append((loss.detach(), [p.grad.clone() for p in policy.parameters()]))
    (own_loss, own_grads), (plain_loss, plain_grads) = results
    torch.testing.assert_close(own_loss, plain_loss, rtol=1e-10, atol=1e-12)
    for own, plain in zip(own_grads, plain_grads, strict=True):
        torch.testing.assert_close(own, plain, rtol=1e-8, atol=1e-10)


@pytest.fixture
def one_torch_thread():
    """One thread for the eager ops and for the kernels torch.compile writes, restored after: the sums
    of the two paths (BatchNorm's statistics, the convolutions' weight gradients) are then split the same
    way whatever the machine's or runner's thread count. Inductor's kernels get their thread count from
    its `cpp.threads` (part of its cache key) when written, not from torch's at run time: a kernel cached
    by a run on more threads is not reused. In float64 the paths differed by about 1e-6 of the
    tolerance at 1, 2 and 4 threads (a 2-core machine)."""
    import torch._inductor.config as inductor_config

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with inductor_config.patch({"cpp.threads": 1}):
            yield
    finally:
        torch.set_num_threads(threads)


@pytest.mark.usefixtures("one_torch_thread")
@pytest.mark.parametrize(("policy_type", "size"), [("lfs_aug", SIZE), ("lfs", SIZE), ("lfs_aug", 84)])
def test_fast_training_step_gives_the_plain_paths_outputs_and_gradients(policy_type, size):
    """The default (channels-last, shift and crop in one copy) step against the plain one, same draw.
    In float64: BatchNorm amplifies float32 rounding in channels of small variance (by 1/std), which
    would hide a real difference under a loose tolerance or fail a tight one by chance."""
    policy = build_policy(policy_type, size).double()
    policy.train()
    assert_same_step_as_the_plain_path(policy, float64_batch(6, size, torch.Generator().manual_seed(3)))


@pytest.mark.usefixtures("one_torch_thread")
def test_compiled_training_step_gives_the_plain_paths_outputs_and_gradients():
    """compile_encoder (what `lerobot train` turns on for long runs): torch.compile'd ConvNet against
    the plain step, same draw; a batch of another size (an epoch's last) takes the plain module."""
    policy = build_policy("lfs_aug", compile_encoder=True).double()  # float64: as in the test above
    plain_keys = set(build_policy("lfs_aug").state_dict())
    policy.train()
    g = torch.Generator().manual_seed(5)
    for b in (6, 6, 5):
        assert_same_step_as_the_plain_path(policy, float64_batch(b, SIZE, g))
    compiled_module, batch_size = policy._compiled
    assert torch.get_num_threads() == 1  # the fixture's, through the compile
    assert batch_size == 6 and compiled_module is not policy.encoder  # it was compiled, for the first size
    assert set(policy.state_dict()) == plain_keys  # nothing of the compiled module is saved
