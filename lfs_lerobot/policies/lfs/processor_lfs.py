"""Pre/post-processing pipelines of the LfS policies (LeRobot's default steps: rename, batch,
device, normalize / unnormalize, so `lerobot-eval` and fine-tuning overrides find their steps).

LeRobot resolves `make_<type>_pre_post_processors` by policy type, hence one name per type.
"""

from __future__ import annotations

from lerobot.processor import make_default_pre_post_processors

from lfs_lerobot.policies.lfs.configuration_lfs import FrameStackConfig


def make_lfs_pre_post_processors(config: FrameStackConfig, dataset_stats=None):
    return make_default_pre_post_processors(config, dataset_stats)


make_lfs_aug_pre_post_processors = make_lfs_pre_post_processors
make_lfs_jitter_pre_post_processors = make_lfs_pre_post_processors
make_lfs_overlay_pre_post_processors = make_lfs_pre_post_processors
