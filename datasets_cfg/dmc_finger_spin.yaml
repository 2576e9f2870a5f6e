# DMControl finger-spin (paper: 100 oracle demos, camera 0, RGB only, no proprioception).
description: "DMControl finger spin: spin the hinged body with the finger tip; camera 0 ('cam0'), 256x256 RGB, action repeat 2"
env:                      # fields of the LeRobot EnvConfig `lfs_dmc` (--env.<key>)
  type: lfs_dmc
  task: finger_spin
  cameras: [cam0]          # camera id 0 of finger.xml
  image_size: 256
  action_repeat: 2        # as in DrQ-v2; rewards are summed over the repeat (returns stay 0-1000)
  episode_length: 500     # policy steps: 1000 simulator-control steps / action_repeat
oracle:                   # state-based SAC trained here on first use, cached by its settings (lfs_lerobot/oracles/sac.py)
  kind: sac
  task: finger_spin
  steps: 200000          # environment steps of training (time, shorter runs: docs/oracles.md)
  seed: 0
  action_repeat: 2        # must match env: (the expert is trained on the same env)
  episode_length: 500
  trainer:                # train_sac's hyper-parameters that differ from its defaults (docs/oracles.md)
    init_temperature: 0.1 # at the default 1.0, three trainings settled near 570, below DDPG's 743
collect:
  episodes: 100
  seed: 0                 # episode i is reset with seed + i (lerobot-eval uses 1000 + i)
  keep_only_successful: false
eval:                     # ProtocolConfig fields (lfs_lerobot/protocol.py) that differ from its defaults
  max_return: 1000        # normalized return = return / 1000
