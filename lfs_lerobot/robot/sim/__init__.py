"""The xArm 7's MuJoCo twin: scene (MJCF built in code), world (physics + IK), Robot, gym env."""
