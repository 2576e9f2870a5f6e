"""Pre/post-processing of the pre-trained-encoder policies: the frame-stack pipelines (pixels stay in [0, 1];
the ImageNet normalization is part of the encoder, so cached and live features see the same input).

LeRobot resolves `make_<type>_pre_post_processors` by policy type, hence one name per type.
"""

from __future__ import annotations

from lfs_lerobot.policies.frame_stack.processor_frame_stack import make_frame_stack_pre_post_processors

make_pvr_pre_post_processors = make_frame_stack_pre_post_processors
make_pvr_ft_pre_post_processors = make_frame_stack_pre_post_processors
make_pvr_ft_aug_pre_post_processors = make_frame_stack_pre_post_processors
make_mvp_pre_post_processors = make_frame_stack_pre_post_processors
make_mvp_ft_pre_post_processors = make_frame_stack_pre_post_processors
make_mvp_ft_aug_pre_post_processors = make_frame_stack_pre_post_processors
make_r3m_pre_post_processors = make_frame_stack_pre_post_processors
make_r3m_ft_pre_post_processors = make_frame_stack_pre_post_processors
make_r3m_ft_aug_pre_post_processors = make_frame_stack_pre_post_processors
