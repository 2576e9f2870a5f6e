# Adroit relocate (paper: 100 DAPG expert demos; cameras 'fixed' (near) and 'vil_camera' (far), RGB).
description: "Adroit relocate: carry the ball to the target; cameras fixed + vil_camera, 256x256 RGB + hand joint angles"
env:                      # fields of the LeRobot EnvConfig `lfs_adroit` (--env.<key>)
  type: lfs_adroit
  task: relocate
  cameras: [fixed, vil_camera]  # near and far view of the same scene, same viewing direction
  image_size: 256
  episode_length: 200     # mj_envs relocate-v0 max_episode_steps (control dt 0.01 s, so 100 fps)
oracle:                   # privileged, true-state expert (lfs_lerobot/oracles/dapg.py)
  kind: dapg
  task: relocate          # hand_dapg dapg/policies/relocate-v0.pickle, pinned by sha256; it is downloaded
                          # to $HF_LEROBOT_HOME/lfs/oracles/dapg/, or add `path: <file>` for a local copy
collect:
  episodes: 100
  seed: 0                 # episode i is reset with seed + i (lerobot-eval uses 1000 + i)
  keep_only_successful: true  # the paper's demos are expert successes (the expert's rate: docs/datasets.md);
                              # a failed seed is replaced by seed + i + k * episodes
  action_noise: 0.1       # DART: executed action = oracle's + N(0, 0.1), the oracle's is recorded;
                          # what it does to cloning: docs/oracles.md
eval:                     # ProtocolConfig fields (lfs_lerobot/protocol.py)
  episodes: 25            # fixed seeds 1000..1024 (eai-vc/PVR evaluate 50)
  metric: success         # success: more than 25 goal-achieved steps in the episode (DAPG)
