"""Pre/post-processing of the frame-stack policies: LeRobot's default pipelines, plus the square step."""

from __future__ import annotations

from lerobot.processor.factory import make_default_policy_processor_steps, make_policy_processor_pipelines

from lfs_lerobot.policies.frame_stack.configuration_frame_stack import FrameStackConfig
from lfs_lerobot.policies.frame_stack.frames import SquareFramesProcessorStep


def make_frame_stack_pre_post_processors(config: FrameStackConfig, dataset_stats=None):
    """LeRobot's default steps (rename, batch, device, normalize / unnormalize), so `lerobot-eval` and
    fine-tuning overrides find their steps, with the policy camera's frames squared (frames.py) on the
    device before normalization: the same in lerobot-train, lerobot-eval and on the robot."""
    s = make_default_policy_processor_steps(config, dataset_stats)
    square = [SquareFramesProcessorStep(keys=[config.camera_key], side=config.frame_side)] \
        if config.image_features else []  # no features yet: nothing to square
    return make_policy_processor_pipelines(
        input_steps=[s.rename_observations, s.add_batch_dim, s.to_device, *square, s.normalize],
        output_steps=[s.unnormalize, s.to_cpu],
    )
