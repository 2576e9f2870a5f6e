"""`lerobot viz dataset=<preset | Hub id> [episode=K] [save=FILE.rrd | serve=true] [augment=<preset>]`, or
`lerobot viz dataset=<preset> distraction=color_hard,video [episodes=N] [save=FILE.rrd]` (test domains)."""

from __future__ import annotations

import os
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from lfs_lerobot import hub
from lfs_lerobot.cli.args import DISTRACTION, Command, as_bool, as_int, integer, listed
from lfs_lerobot.cli.resolve import env_settings, resolve_dataset
from lfs_lerobot.presets import PresetError, load_preset

WEB_PORT, GRPC_PORT = 9090, 9876  # Rerun's defaults

COMMAND = Command(
    name="viz",
    summary="Show one dataset episode in the Rerun viewer: cameras, actions, rewards, success, summary; "
    "with augment=<policy preset>, the raw frames next to that policy's training augmentation; with "
    "distraction=..., seeded evaluation frames of those test domains beside the clean frame (no data "
    "needed).",
    keys={
        "dataset": "dataset preset, or a Hub dataset id owner/name: any LeRobot dataset (LeRobot's copy in "
                   "$HF_LEROBOT_HOME, downloaded unless HF_HUB_OFFLINE=1; docs/hub.md)",
        "root": "dataset folder (default: $HF_LEROBOT_HOME/lfs/<dataset>[-overrides])",
        "image_size": "select the dataset collected at this frame size",
        "episode_length": "select the dataset collected with this episode length",
        "render_quality": "select the dataset collected with this render setting (default or fast)",
        "episode": "episode index (default 0)",
        "save": "write an .rrd file instead of opening a viewer (headless)",
        "serve": "true: serve the recording over gRPC with Rerun's web viewer (for a remote machine) and "
                 "print the viewer's URL; Ctrl-C stops",
        "web_port": f"with serve=true: the web viewer's port (default {WEB_PORT})",
        "grpc_port": f"with serve=true: the recording's gRPC port (default {GRPC_PORT})",
        "augment": "policy preset whose training augmentation to preview",
        "seed": "random seed of the augmentation preview (default 0); with distraction=, the first "
                "episode's seed (default 1000, the evaluation's)",
        "distraction": "comma-separated test domains to show beside the clean frame: color_hard, video",
        "background_dir": "with distraction=video: a folder of videos or images for the background",
        "episodes": "with distraction=: seeded episodes shown (default 4)",
    },
    required=("dataset",),
    values={"distraction": listed(DISTRACTION), "episodes": integer(1, 16), "web_port": integer(1, 65535),
            "grpc_port": integer(1, 65535)},
)


def viewer_url(web_port: int, grpc_url: str) -> str:
    """The web viewer's address with the recording to open (Rerun's `?url=` query; without it the viewer
    starts empty)."""
    return f"http://localhost:{web_port}/?url={grpc_url.replace('+', '%2B', 1)}"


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
        web_port = as_int(values, "web_port", WEB_PORT)
        url = stream.serve_grpc(grpc_port=as_int(values, "grpc_port", GRPC_PORT))
        rr.serve_web_viewer(web_port=web_port, connect_to=url, open_browser=False)
        print(f"Serving the recording at {url}; open the web viewer at {viewer_url(web_port, url)} "
              "(Ctrl-C to stop).", flush=True)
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


def show_test_domains(values: dict[str, str]) -> int:
    """Seeded frames of the test domains beside the clean frame, for the dataset preset's env."""
    from lfs_lerobot.envs.factory import frames_in_domains
    from lfs_lerobot.protocol import FIRST_EVAL_SEED
    from lfs_lerobot.viz.test_domains import PREVIEW_STEPS, log_test_domains

    env = (resolve_dataset(values).metadata.get("env") or {}) if hub.is_repo_id(values["dataset"]) else \
        env_settings(values["dataset"], values)
    if env.get("type") != "lfs_dmc":
        raise PresetError(f"distraction= shows DMControl test domains; dataset {values['dataset']} is "
                          f"{env.get('type')}.")
    distractions = [d for d in values["distraction"].split(",") if d != "none"]
    if "background_dir" in values and "video" not in distractions:
        raise PresetError("background_dir= sets the frames of distraction=video; add video to distraction=.")
    first = as_int(values, "seed", FIRST_EVAL_SEED)
    seeds = list(range(first, first + as_int(values, "episodes", 4)))
    background = str(Path(values["background_dir"]).expanduser().resolve()) if "background_dir" in values \
        else None
    frames = frames_in_domains(env, ["none", *dict.fromkeys(distractions)], seeds, PREVIEW_STEPS, background)
    with viewer(values, f"lfs/{values['dataset']}/test_domains") as stream:
        log_test_domains(frames, seeds, stream)
    print(f"Logged {', '.join(frames)} for seeds {seeds[0]}..{seeds[-1]}, {PREVIEW_STEPS} steps each")
    return 0


def run(values: dict[str, str], passthrough: list[str]) -> int:
    for key in ("web_port", "grpc_port"):
        if key in values and not as_bool(values, "serve", False):
            raise PresetError(f"{key}= goes with serve=true.")
    if "distraction" in values:
        if "augment" in values or "episode" in values:
            raise PresetError("distraction= shows the test domains of the env, not a dataset episode: "
                              "leave out augment= and episode=.")
        return show_test_domains(values)
    for key in ("background_dir", "episodes"):
        if key in values:
            raise PresetError(f"{key}= goes with distraction=.")
    from lerobot.datasets import LeRobotDataset

    from lfs_lerobot.viz.dataset import log_augmentation_preview, log_dataset_episode, training_augmentation

    ref = resolve_dataset(values, ours=False)  # any LeRobot dataset: ours add a summary of the episode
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
