"""The Hugging Face Hub, through LeRobot's and huggingface_hub's own mechanisms (docs/hub.md).

Repo ids: `repo_id=` when given, else `<namespace>/<name>`, the namespace being `$HF_USER` (the name
LeRobot's own docs put there: your Hub user or organization), else `local` (LOCAL_NAMESPACE), which is
never pushed: `push=true` needs `repo_id=` or `$HF_USER`. The Hub user is not asked for (`whoami` needs
the network, and no offline copy of it is kept).

Datasets by repo id are found where LeRobot keeps them: `$HF_LEROBOT_HOME/<repo_id>` (a local dataset,
LeRobot's first look-up), else its revision-safe Hub cache `$HF_LEROBOT_HOME/hub`, downloaded there as
LeRobot downloads (snapshot of the `v3.0` tag); offline (`HF_HUB_OFFLINE=1`), from that cache only.
Policies by repo id: huggingface_hub's cache (`$HF_HUB_CACHE`, `models--<ns>--<name>/snapshots/<rev>`),
where `PreTrainedPolicy.from_pretrained` puts them; offline, from that cache only.

Every location is read from the environment at each call, as in lfs_lerobot/paths.py.
"""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path

from lfs_lerobot.paths import lerobot_home
from lfs_lerobot.presets import PresetError

USER_ENV = "HF_USER"
LOCAL_NAMESPACE = "local"
DATASET_REVISION = "v3.0"  # LeRobot's CODEBASE_VERSION: the tag its push_to_hub sets, its downloads read


def is_repo_id(text: str) -> bool:
    """`owner/name` as the Hub accepts it (huggingface_hub's own check)."""
    from huggingface_hub.utils import HFValidationError, validate_repo_id

    if text.count("/") != 1:
        return False
    try:
        validate_repo_id(text)
    except HFValidationError:
        return False
    return True


def offline() -> bool:
    """huggingface_hub's offline switch (HF_HUB_OFFLINE, or TRANSFORMERS_OFFLINE), read now."""
    value = os.environ.get("HF_HUB_OFFLINE") or os.environ.get("TRANSFORMERS_OFFLINE") or ""
    return value.upper() in ("1", "ON", "YES", "TRUE")


def namespace() -> str | None:
    return os.environ.get(USER_ENV, "").strip() or None


def repo_id(values: dict[str, str], name: str, push: bool) -> str:
    """`repo_id=`, else `<$HF_USER or local>/<name>`; with `push`, a namespace is required."""
    if "repo_id" in values:
        return values["repo_id"]
    owner = namespace()
    if owner is None and push:
        raise PresetError(f"push=true needs a Hub namespace: pass repo_id=<user>/{name}, or set "
                          f"{USER_ENV}=<your Hub user or organization>.")
    return f"{owner or LOCAL_NAMESPACE}/{name}"


def check_can_push(target: str) -> None:
    """Before anything runs: a push that cannot happen fails now, not after hours of work."""
    if offline():
        raise PresetError(f"push=true: HF_HUB_OFFLINE is set, so {target} cannot be pushed to the Hub; unset "
                          "it (and log in with `hf auth login`), or leave push= out.")
    if target.startswith(f"{LOCAL_NAMESPACE}/"):
        raise PresetError(f"push=true: {target} is in the namespace '{LOCAL_NAMESPACE}', which means "
                          f"'not on the Hub'; pass repo_id=<user>/<name> or set {USER_ENV}.")


def push_dataset(repo_id: str, root: Path) -> None:
    """LeRobot's own upload of a finished dataset folder, meta/lfs_lerobot.json included: the files, a
    dataset card, and the codebase-version tag (v3.0) that LeRobotDataset(repo_id) downloads. A new repo
    is public (LeRobot's default); an existing one keeps its visibility."""
    from lerobot.datasets import LeRobotDataset  # deferred: heavy

    print(f"Pushing {root} to the Hub as {repo_id} (LeRobotDataset.push_to_hub) ...", flush=True)
    LeRobotDataset(repo_id, root=root).push_to_hub()
    print(f"Pushed: https://huggingface.co/datasets/{repo_id}")


def lerobot_hub_cache() -> Path:
    """LeRobot's revision-safe Hub cache for datasets (lerobot.utils.constants.HF_LEROBOT_HUB_CACHE)."""
    return lerobot_home() / "hub"


def hub_cache() -> Path:
    """huggingface_hub's cache (its constants.HF_HUB_CACHE, with the same precedence of variables)."""
    env = os.environ
    if env.get("HF_HUB_CACHE") or env.get("HUGGINGFACE_HUB_CACHE"):
        return Path(env.get("HF_HUB_CACHE") or env["HUGGINGFACE_HUB_CACHE"]).expanduser()
    home = env.get("HF_HOME") or os.path.join(env.get("XDG_CACHE_HOME") or "~/.cache", "huggingface")
    return Path(home).expanduser() / "hub"


def _not_found(key: str, name: str, cache: Path, error: Exception) -> PresetError:
    from huggingface_hub.errors import GatedRepoError, LocalEntryNotFoundError, RepositoryNotFoundError

    if isinstance(error, LocalEntryNotFoundError) and offline():
        return PresetError(f"{key}={name}: not in the Hub cache {cache}, and HF_HUB_OFFLINE is set, so "
                           "nothing is downloaded; download it once online, or pass a local folder.")
    if isinstance(error, GatedRepoError):
        return PresetError(f"{key}={name}: the repository is gated; accept its terms on the Hub and log in "
                           "(`hf auth login`).")
    if isinstance(error, RepositoryNotFoundError):
        return PresetError(f"{key}={name}: no such repository on the Hub (or it is private: log in with "
                           "`hf auth login`).")
    return PresetError(f"{key}={name}: could not be fetched from the Hub ({type(error).__name__}: "
                       f"{str(error).splitlines()[0][:160] if str(error) else ''}).")


@lru_cache(maxsize=16)
def _dataset_snapshot(name: str, cache: Path, is_offline: bool) -> Path:
    from huggingface_hub import snapshot_download
    from huggingface_hub.errors import HfHubHTTPError, LocalEntryNotFoundError

    try:
        if is_offline:
            revision = DATASET_REVISION
        else:  # LeRobot's own choice of revision: the newest tag its codebase version can read
            from lerobot.datasets.utils import get_safe_version

            revision = get_safe_version(name, DATASET_REVISION)
        return Path(snapshot_download(name, repo_type="dataset", revision=revision, cache_dir=cache,
                                      local_files_only=is_offline))
    except (LocalEntryNotFoundError, HfHubHTTPError, OSError, ValueError) as error:
        raise _not_found("dataset", name, cache, error) from None
    except Exception as error:  # get_safe_version: no version tag, or one LeRobot 0.6 cannot read
        raise PresetError(f"dataset={name}: {str(error).splitlines()[0][:200]}") from None


def dataset_root(name: str) -> Path:
    """The folder of dataset `name` (owner/name) where LeRobotDataset(repo_id) without root finds it:
    `$HF_LEROBOT_HOME/<repo_id>`, else the snapshot in LeRobot's Hub cache (downloaded, unless offline).
    LeRobot's own metadata loading then checks it, and that every episode's files are there."""
    from lerobot.datasets import LeRobotDatasetMetadata

    local = lerobot_home() / name
    root = local if (local / "meta" / "info.json").is_file() else \
        _dataset_snapshot(name, lerobot_hub_cache(), offline())
    try:
        meta = LeRobotDatasetMetadata(name, root=root)
    except Exception as error:  # not a LeRobot v3 dataset
        why = str(error).splitlines()[0][:160] if str(error) else ""
        raise PresetError(f"dataset={name}: {root} is not a LeRobot dataset LeRobot 0.6 can read "
                          f"({type(error).__name__}: {why}).") from None
    missing = [path for ep in range(meta.total_episodes)
               for path in [meta.get_data_file_path(ep)] + [meta.get_video_file_path(ep, key)
                                                            for key in meta.video_keys]
               if not (root / path).is_file()]
    if missing:
        raise PresetError(f"dataset={name}: its copy at {root} lacks {missing[0]}"
                          + (f" and {len(missing) - 1} more files" if len(missing) > 1 else "")
                          + ("; HF_HUB_OFFLINE is set, so it is not downloaded" if offline() else "") + ".")
    return root


@lru_cache(maxsize=16)
def _policy_snapshot(name: str, cache: Path, is_offline: bool) -> Path:
    from huggingface_hub import snapshot_download
    from huggingface_hub.errors import HfHubHTTPError, LocalEntryNotFoundError

    try:
        return Path(snapshot_download(name, cache_dir=cache, local_files_only=is_offline))
    except (LocalEntryNotFoundError, HfHubHTTPError, OSError, ValueError) as error:
        raise _not_found("policy", name, cache, error) from None


def policy_dir(name: str) -> Path:
    """The snapshot folder of policy `name` (owner/name) in huggingface_hub's cache, where
    `PreTrainedPolicy.from_pretrained(repo_id)` downloads it (revision main); offline, from the cache."""
    return _policy_snapshot(name, hub_cache(), offline())

