#!/usr/bin/env bash
# The main job on an embedded default: oracle demos -> LeRobot dataset -> lfs_aug trained by
# lerobot-train -> evaluated in the simulator (LeRobot's evaluation loop, fixed seeds) -> Rerun
# recordings -> the policy's figure beside its oracle's on the same seeds.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-demo_out}
BIN=.venv/bin
if [ -z "${DISPLAY:-}" ]; then export MUJOCO_GL=${MUJOCO_GL:-egl}; fi
export HF_HUB_OFFLINE=${HF_HUB_OFFLINE:-1}
# 200 reaching demos (200 target positions: what the policy must generalise over; with 100 it held
# 44% of the oracle's return, with 200 52%, docs/demo.md) of 50 steps, at 64 px with fast
# rendering: small enough to collect and train in minutes on 2 cores.
SMALL="image_size=64 episode_length=50 render_quality=fast"
EPISODES=10
start=$(date +%s)

# The dataset is kept between runs (collection resumes or is a no-op); runs are redone.
rm -rf "$OUT/train" "$OUT/eval"
"$BIN/lerobot" collect dataset=dmc_reacher_easy episodes=200 $SMALL root="$OUT/dataset"
"$BIN/lerobot" train policy=lfs_aug dataset=dmc_reacher_easy root="$OUT/dataset" \
  steps=${STEPS:-1800} batch_size=64 num_workers=1 protocol=final eval_episodes=$EPISODES output_dir="$OUT/train"
"$BIN/lerobot" eval policy="$OUT/train" dataset=dmc_reacher_easy root="$OUT/dataset" episodes=2 \
  viz="$OUT/eval_rollouts.rrd" output_dir="$OUT/eval"
"$BIN/lerobot" viz dataset=dmc_reacher_easy root="$OUT/dataset" episode=0 save="$OUT/dataset_episode0.rrd"

"$BIN/python" - "$OUT" "$start" "$EPISODES" <<'PY'
import json, sys, time
from pathlib import Path

from lfs_lerobot.analysis.learnability import true_state_episodes
from lfs_lerobot.oracles.factory import make_oracle
from lfs_lerobot.presets import load_preset
from lfs_lerobot.protocol import FIRST_EVAL_SEED

out, start, episodes = Path(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
meta = json.loads((out / "dataset/meta/lfs_lerobot.json").read_text())
policy = json.loads((out / "train/protocol.json").read_text())
oracle = make_oracle(load_preset("dataset", meta["preset"])["oracle"])
returns, _ = true_state_episodes(oracle.act, meta["env"], episodes, reset=oracle.reset)
oracle_return = sum(returns) / episodes
print("\n=== demo results " + "=" * 50)
print(f"dataset (LeRobot v3.0)      {out / 'dataset'}   demos' mean return {meta['mean_return']:.1f}")
print(f"trained lfs_aug checkpoint  {out / 'train/checkpoints/last/pretrained_model'}")
print(f"evaluation (fixed seeds)    {out / 'train/protocol.json'}")
print(f"Rerun: rollouts             rerun {out / 'eval_rollouts.rrd'}")
print(f"Rerun: dataset episode 0    rerun {out / 'dataset_episode0.rrd'}")
print(f"wall time                   {time.time() - start:.0f} s")
print(f"evaluation seeds            {FIRST_EVAL_SEED}..{FIRST_EVAL_SEED + episodes - 1}")
print(f"policy return {policy['top_k_mean']:.1f} vs oracle {oracle_return:.1f} on the same {episodes} seeds")
PY
