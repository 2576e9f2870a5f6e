#!/usr/bin/env bash
# The main job on an embedded default: oracle demos -> LeRobot dataset -> lfs_aug trained by
# lerobot-train -> evaluated by lerobot-eval in the simulator -> a Rerun recording of the rollouts.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-demo_out}
BIN=.venv/bin
if [ -z "${DISPLAY:-}" ]; then export MUJOCO_GL=${MUJOCO_GL:-egl}; fi
export HF_HUB_OFFLINE=${HF_HUB_OFFLINE:-1}
SMALL="image_size=64 episode_length=100"
start=$(date +%s)

# The dataset is kept between runs (collection resumes or is a no-op); runs are redone.
rm -rf "$OUT/train" "$OUT/eval"
"$BIN/lerobot" collect dataset=dmc_reacher_easy episodes=20 $SMALL root="$OUT/dataset"
"$BIN/lerobot" train policy=lfs_aug dataset=dmc_reacher_easy root="$OUT/dataset" \
  steps=${STEPS:-1500} batch_size=64 protocol=final eval_episodes=4 output_dir="$OUT/train"
"$BIN/lerobot" eval policy="$OUT/train" dataset=dmc_reacher_easy root="$OUT/dataset" episodes=5 \
  viz="$OUT/eval_rollouts.rrd" output_dir="$OUT/eval"
"$BIN/lerobot" viz dataset=dmc_reacher_easy root="$OUT/dataset" episode=0 save="$OUT/dataset_episode0.rrd"

"$BIN/python" - "$OUT" "$start" <<'PY'
import json, sys, time
from pathlib import Path
out, start = Path(sys.argv[1]), float(sys.argv[2])
oracle = json.loads((out / "dataset/meta/lfs_lerobot.json").read_text())
overall = json.loads((out / "eval/eval_info.json").read_text())["overall"]
print("\n=== demo results " + "=" * 50)
print(f"dataset (LeRobot v3.0)      {out / 'dataset'}   oracle mean return {oracle['mean_return']:.1f}")
print(f"trained lfs_aug checkpoint  {out / 'train/checkpoints/last/pretrained_model'}")
print(f"evaluation (lerobot-eval)   {out / 'eval/eval_info.json'}   mean return "
      f"{overall['avg_sum_reward']:.1f} over {overall['n_episodes']} episodes")
print(f"evaluation videos           {out / 'eval/videos'}")
print(f"Rerun: rollouts             rerun {out / 'eval_rollouts.rrd'}")
print(f"Rerun: dataset episode 0    rerun {out / 'dataset_episode0.rrd'}")
print(f"wall time                   {time.time() - start:.0f} s")
PY
