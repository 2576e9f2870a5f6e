"""`lerobot viz dataset=<preset> [episode=K] [save=FILE.rrd | serve=true] [augment=<policy preset>]`."""

from __future__ import annotations

import os
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager

from lfs_lerobot.cli.args import Command, as_bool, as_int
from lfs_lerobot.cli.resolve import resolve_dataset
from lfs_lerobot.presets import PresetError, load_preset

COMMAND = Command(
    name="viz",
    summary="Show one dataset episode in the Rerun viewer: cameras, actions, rewards, success, summary; "
    "with augment=<policy preset>, the raw frames next to that policy's training augmentation.",
    keys={
        "dataset": "dataset preset",
        "root": "dataset folder (default: $HF_LEROBOT_HOME/lfs/<dataset>[-overrides])",
        "image_size": "select the dataset collected at this frame size",
        "episode_length": "select the dataset collected with this episode length",
        "render_quality": "select the dataset collected with this render setting (default or fast)",
        "episode": "episode index (default 0)",
        "save": "write an .rrd file instead of opening a viewer (headless)",
        "serve": "true: serve over gRPC + web viewer for a remote machine, print the URL",
        "augment": "policy preset whose training augmentation to preview",
        "seed": "random seed of the augmentation preview (default 0)",
    },
    required=("dataset",),
)


@contextmanager
def viewer(values: dict[str, str], application_id: str) -> Iterator:
    # deferred, here and in run(): Rerun, torch and LeRobot's datasets take seconds; --help needs none
    import rerun as rr

    from lfs_lerobot.viz.dataset import rrd_file

    if "save" in values:
        with rrd_file(values["save"], application_id) as stream:
            yield stream
        print(f"Rerun recording: {values['save']}  (open it with: rerun {values['save']})")
        return
    stream = rr.RecordingStream(application_id, recording_id=uuid.uuid4())
    if as_bool(values, "serve", False):
        url = stream.serve_grpc()
        rr.serve_web_viewer(connect_to=url, open_browser=False)
        print(f"Serving the recording at {url} (web viewer on http://localhost:9090); Ctrl-C to stop.")
        yield stream
        try:
            while True:
                time.sleep(1)
        except KeyboardInterrupt:
            pass
        return
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise PresetError("No display to open the Rerun viewer on: pass save=FILE.rrd or serve=true.")
    stream.spawn()
    yield stream
    stream.flush()


def run(values: dict[str, str], passthrough: list[str]) -> int:
    from lerobot.datasets import LeRobotDataset

    from lfs_lerobot.viz.dataset import log_augmentation_preview, log_dataset_episode, training_augmentation

    ref = resolve_dataset(values)
    dataset = LeRobotDataset(ref.repo_id, root=ref.root)
    episode = as_int(values, "episode", 0)
    if not 0 <= episode < dataset.meta.total_episodes:
        last = dataset.meta.total_episodes - 1
        raise PresetError(f"episode={episode}: the dataset has episodes 0..{last}.")
    with viewer(values, f"{ref.repo_id}/episode_{episode}") as stream:
        if "augment" in values:
            policy_fields = load_preset("policy", values["augment"])["policy"]
            augment, n_obs_steps = training_augmentation(policy_fields, dataset, as_int(values, "seed", 0))
            log_augmentation_preview(dataset, episode, augment, stream, n_obs_steps=n_obs_steps)
        else:
            summary = log_dataset_episode(dataset, episode, stream)
            print(f"Logged episode {episode}: {summary.get('frames')} frames")
    return 0
