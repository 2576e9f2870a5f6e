"""What this package adds to a LeRobot dataset: `meta/lfs_lerobot.json`.

Written by `lerobot collect` (collect.py) and `lerobot record` (cli/record.py); `lerobot train` and
`lerobot eval` rebuild the evaluation env from its `env` (None for data recorded on the real arm).
Keys: `preset`, `env` (the EnvConfig's recorded settings, `type` included), `episodes` (one entry
per episode, with its `length`), `settings` (what determined the data); collected datasets add
`oracle`, `seed`, `keep_only_successful`, `action_noise`, `mean_return`, `success_rate` and
`seconds_per_episode`; recorded ones `task`, `robot`, `robot_type`, `teleop`, `recorded_with`, `fps`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

METADATA_FILE = "meta/lfs_lerobot.json"


def content_of(metadata: dict[str, Any]) -> dict[str, Any]:
    """The metadata less what was timed while collecting (`seconds_per_episode`, each episode's
    `seconds`): what a dataset's content fingerprint covers, since two collections of the same data
    never take the same time."""
    content = {k: v for k, v in metadata.items() if k != "seconds_per_episode"}
    if isinstance(content.get("episodes"), list):
        content["episodes"] = [{k: v for k, v in e.items() if k != "seconds"} if isinstance(e, dict) else e
                               for e in content["episodes"]]
    return content


def read_metadata(root: str | Path) -> dict[str, Any] | None:
    """The dataset's `meta/lfs_lerobot.json`; None when the folder holds no dataset of ours."""
    path = Path(root) / METADATA_FILE
    return json.loads(path.read_text()) if path.is_file() else None


def write_metadata(root: str | Path, metadata: dict[str, Any]) -> None:
    (Path(root) / METADATA_FILE).write_text(json.dumps(metadata, indent=2))


def recorded_episodes(root: Path) -> int | None:
    """Episodes saved in a LeRobot dataset folder (its `meta/info.json`); None when there is no dataset."""
    info = root / "meta" / "info.json"
    return int(json.loads(info.read_text()).get("total_episodes", 0)) if info.is_file() else None
