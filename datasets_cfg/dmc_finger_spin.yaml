# DMControl finger-spin (paper: 100 oracle demos, camera 0, RGB only, no proprioception).
description: "DMControl finger spin: spin the hinged body with the finger tip; camera 0 ('cam0'), 256x256 RGB, action repeat 2"
env:                      # fields of the LeRobot EnvConfig `lfs_dmc` (--env.<key>)
  type: lfs_dmc
  task: finger_spin
  cameras: [cam0]          # camera id 0 of finger.xml
  image_size: 256
  action_repeat: 2        # as in DrQ-v2; rewards are summed over the repeat (returns stay 0-1000)
  episode_length: 500     # policy steps: 1000 simulator-control steps / action_repeat
oracle:                   # privileged planner on the true MuJoCo state (lfs_lerobot/oracles/mppi.py)
  kind: mppi
  task: finger_spin
  samples: 256
  horizon: 25              # decisions (50 control steps, 1 s)
  sigma: 0.6
  knots: 0                # white noise: flicks need sharp actions
  shaping: 8.0            # + 8 * clip(-hinge velocity, +-40) / 40: the spin reward is a threshold (15 rad/s)
  temperature: 0.1        # softmax(score / (temperature * std(score)))
  seed: 0                 # noise generator, reseeded every episode: collection is deterministic
collect:
  episodes: 100
  seed: 0                 # episode i is reset with seed + i (lerobot-eval uses 1000 + i)
  keep_only_successful: false
eval:
  episodes: 10            # the paper's DMC protocol, on fixed seeds 1000..1009
  metric: return          # DMControl: return (Adroit: success)
  max_return: 1000        # normalized return = return / 1000
