"""An oracle's own return (and success) over many episodes, one row per dataset preset.

    .venv/bin/python bench/oracle_returns.py PRESET [PRESET ...] [--episodes 100] [--json FILE]
        [--actor oracle|zero|random]

The oracle of each preset (its `oracle:` section; a SAC oracle is trained on first use) acts on the
true state, without rendering and without the collection's `action_noise`, on the seeds policies
are evaluated on (1000..). This is the figure to hold against the prior work's experts (DMControl
DDPG: walker_stand 971, walker_walk 918, reacher_easy 963, cheetah_run 759, finger_spin 743).

`--actor zero` (all-zero actions) and `--actor random` (uniform in the action space, one seeded stream;
`analysis.learnability.blind_actor`) give a task's floor instead: what a policy that ignores its images
scores, the figure to read a collapsed return against (e.g. a test domain's).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("MUJOCO_GL", "egl")

def oracle_episodes(preset_name: str, episodes: int, actor: str = "oracle") -> dict:
    from lfs_lerobot.analysis.learnability import blind_actor, true_state_episodes
    from lfs_lerobot.oracles.factory import make_oracle
    from lfs_lerobot.presets import load_preset
    from lfs_lerobot.protocol import ProtocolConfig

    preset = load_preset("dataset", preset_name)
    if actor == "oracle":
        oracle = make_oracle(preset["oracle"])
        act, reset, described = oracle.act, oracle.reset, oracle.describe()
    else:
        act, reset, described = blind_actor(actor), None, {"kind": actor}
    returns, successes = true_state_episodes(act, preset["env"], episodes, reset=reset)
    return {"preset": preset_name, "oracle": described, "episodes": episodes,
            "mean_return": float(np.mean(returns)), "std_return": float(np.std(returns)),
            "min_return": float(np.min(returns)), "max_return": float(np.max(returns)),
            "success_rate": float(np.mean(successes)), "returns": returns,
            "metric": preset.get("eval", {}).get("metric", ProtocolConfig.metric)}


def success(row: dict) -> str:
    """Adroit's metric; DMControl has no success signal."""
    return f"{100 * row['success_rate']:.0f}%" if row["metric"] == "success" else "-"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("presets", nargs="+")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--json", type=Path, help="also write the rows (with every return) here")
    parser.add_argument("--actor", choices=("oracle", "zero", "random"), default="oracle",
                        help="the preset's oracle, or a floor: all-zero or uniformly random actions")
    args = parser.parse_args()
    rows = [oracle_episodes(name, args.episodes, args.actor) for name in args.presets]
    print("\n| preset | oracle | episodes | mean return | std | min | max | success |"
          "\n|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['preset']} | {r['oracle']['kind']} | {r['episodes']} | {r['mean_return']:.1f} "
              f"| {r['std_return']:.1f} | {r['min_return']:.1f} | {r['max_return']:.1f} "
              f"| {success(r)} |")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
