"""Pre/post-processing of the LfS policies: the frame-stack policies' (LeRobot's default steps).

LeRobot resolves `make_<type>_pre_post_processors` by policy type, hence one name per type.
"""

from __future__ import annotations

from lfs_lerobot.policies.frame_stack.processor_frame_stack import make_frame_stack_pre_post_processors

make_lfs_pre_post_processors = make_frame_stack_pre_post_processors
make_lfs_aug_pre_post_processors = make_frame_stack_pre_post_processors
make_lfs_jitter_pre_post_processors = make_frame_stack_pre_post_processors
make_lfs_overlay_pre_post_processors = make_frame_stack_pre_post_processors
