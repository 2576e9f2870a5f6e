"""The frame-stack behavior-cloning policy that LfS and the pre-trained-encoder policies share.

    frames (B, T, 3, H, W) -> [training: random shift] -> `prepare` (the subclass's deterministic
    image step) -> `encoder` per frame (B, T, D) -> Flare fusion (B, T*D) [+ observation.state]
    -> `input_norm` (BatchNorm1d for pre-trained encoders, else identity) -> MLP head (B, A)

trained by MSE on the actions; in evaluation the policy keeps its own history of the last T frame
features. The paper's LfS model is drawn, with its shapes, in policies/lfs/modeling_lfs.py. Not a
LeRobot policy type itself: the types subclass its config and policy.
"""
