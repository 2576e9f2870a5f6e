"""Pre/post-processing of the frame-stack policies: LeRobot's default pipelines."""

from __future__ import annotations

from lerobot.processor import make_default_pre_post_processors

from lfs_lerobot.policies.frame_stack.configuration_frame_stack import FrameStackConfig


def make_frame_stack_pre_post_processors(config: FrameStackConfig, dataset_stats=None):
    """LeRobot's default steps (rename, batch, device, normalize / unnormalize), so `lerobot-eval` and
    fine-tuning overrides find their steps."""
    return make_default_pre_post_processors(config, dataset_stats)
