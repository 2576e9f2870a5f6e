# DMControl reacher-easy (paper: 100 oracle demos, camera 0, RGB only, no proprioception).
description: "DMControl reacher-easy, camera 0 ('fixed'), 256x256 RGB, action repeat 2"
env:                      # fields of the LeRobot EnvConfig `lfs_dmc` (--env.<key>)
  type: lfs_dmc
  task: reacher_easy
  cameras: [fixed]        # camera id 0 of reacher.xml
  image_size: 256
  action_repeat: 2        # as in DrQ-v2; rewards are summed over the repeat (returns stay 0-1000)
  episode_length: 500     # policy steps: 1000 simulator-control steps / action_repeat
oracle:                   # privileged, true-state expert (lfs_lerobot/oracles)
  kind: reacher_ik        # two-link inverse kinematics + joint PD (lfs_lerobot/oracles/reacher.py)
  kp: 3.0                 # joint-space gains: low, so actions stay smooth and clone well
  kd: 0.3
collect:
  episodes: 100
  seed: 0                 # episode i is reset with seed + i (lerobot-eval uses 1000 + i)
  keep_only_successful: false
  action_noise: 1.0       # DART: executed action = oracle's + N(0, 1) (clipped), the oracle's is recorded;
                          # what it does to cloning: docs/oracles.md
eval:                     # ProtocolConfig fields (lfs_lerobot/protocol.py) that differ from its defaults
  max_return: 1000        # normalized return = return / 1000
