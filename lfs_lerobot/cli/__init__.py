"""The `lerobot` command: preset-driven front end to LeRobot's own scripts.

    lerobot collect dataset=dmc_reacher_easy episodes=100
    lerobot train policy=lfs_aug dataset=dmc_reacher_easy seed=1
    lerobot eval policy=runs/lfs_aug-dmc_reacher_easy-seed1 episodes=10
    lerobot viz dataset=dmc_reacher_easy episode=0 save=ep0.rrd
    lerobot study study=reacher_cpu
    lerobot report studies=table2_reacher,table2_pen
    lerobot record robot=xarm7_sim task=reach teleop=scripted episodes=10
"""

from __future__ import annotations

import importlib
import sys

from lfs_lerobot.cli.args import parse
from lfs_lerobot.plugin import register_all
from lfs_lerobot.presets import UserError

SUBCOMMANDS = ("collect", "train", "eval", "viz", "study", "report", "record")


def _usage() -> str:
    return (__doc__ or "").strip() + "\n\nsubcommands: " + ", ".join(SUBCOMMANDS) + \
        "\n`lerobot <subcommand> --help` lists its keys and the presets."


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return 0
    name, rest = argv[0], argv[1:]
    if name not in SUBCOMMANDS:
        print(f"error: unknown subcommand '{name}'. Valid subcommands: {', '.join(SUBCOMMANDS)}.",
              file=sys.stderr)
        return 2
    module = importlib.import_module(f"lfs_lerobot.cli.{name}")
    asks_help = any(a in ("-h", "--help") for a in rest)
    if asks_help:
        print(module.COMMAND.help())
        rest = [a for a in rest if a not in ("-h", "--help")]
        if not (hasattr(module, "explain") and rest):
            return 0
    try:
        parsed = parse(module.COMMAND, rest)
        register_all()  # our LeRobot types, for the subcommands that build configs in-process
        if asks_help:  # `lerobot train policy=P dataset=D --help`: that run's values and their sources
            print("\n" + module.explain(parsed.values))
            return 0
        return module.run(parsed.values, parsed.passthrough)
    except UserError as error:  # a bad value, a missing file or package: the message, no traceback
        print(f"error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
