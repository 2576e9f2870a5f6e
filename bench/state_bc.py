"""Learnability of oracle demonstrations: state-BC return vs the oracle's, one row per dataset.

    .venv/bin/python bench/state_bc.py ROOT [ROOT ...] [--episodes 10] [--steps 10000]

ROOT: datasets made by `lerobot collect` (they record `observation.environment_state`). The clone
is an MLP on the true state (lfs_lerobot/analysis/learnability.py) evaluated on seeds 1000..; the
oracle's figures are its demos' own, or, for demos collected with `action_noise` (DART) or only
successful ones, the oracle run on the same seeds 1000.. as the clone. Goal: clone >= 80% of the oracle.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("MUJOCO_GL", "egl")


def success_ratio(row: dict) -> str:
    """Adroit's metric; DMControl has no success signal."""
    if not row["oracle_success"]:
        return "-"
    return f"{100 * row['bc_success'] / row['oracle_success']:.0f}%"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("roots", nargs="+", type=Path)
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--steps", type=int, help="MLP training steps (default: learnability.BC_STEPS)")
    parser.add_argument("--json", type=Path, help="also write the rows here")
    args = parser.parse_args()

    from lfs_lerobot.analysis.learnability import BC_STEPS, state_bc_check
    from lfs_lerobot.dataset_meta import read_metadata

    rows = []
    for root in args.roots:
        result = state_bc_check(root, episodes=args.episodes, steps=args.steps or BC_STEPS)
        meta = read_metadata(root)
        rows.append({"dataset": meta["preset"], "demos": len(meta["episodes"]),
                     "oracle_return": result.oracle_return, "oracle_success": result.oracle_success,
                     "demo_return": result.demo_return, "action_noise": meta.get("action_noise", 0.0),
                     "seconds_per_episode": meta["seconds_per_episode"], "bc_return": result.bc_return,
                     "bc_success": result.bc_success, "bc_episodes": result.episodes,
                     "ratio": result.return_ratio})
    print("\n| dataset | demos | action noise | demo return | oracle return | oracle success | s / episode "
          "| state-BC return | state-BC success | BC / oracle return | BC / oracle success |"
          "\n|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['dataset']} | {r['demos']} | {r['action_noise']:g} | {r['demo_return']:.1f} "
              f"| {r['oracle_return']:.1f} "
              f"| {100 * r['oracle_success']:.0f}% "
              f"| {r['seconds_per_episode']:.1f} | {r['bc_return']:.1f} | {100 * r['bc_success']:.0f}% "
              f"| {100 * r['ratio']:.0f}% | {success_ratio(r)} |")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
