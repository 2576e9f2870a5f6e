"""`lerobot viz serve=true` in a real browser: the printed viewer URL, opened in headless Chromium
(tests/browser.py; software WebGL), draws the episode, the camera panel showing the episode's frame.

Set LFS_VIZ_SCREENSHOT=<file.png> to keep the screenshot (docs/images/viz_web_viewer.png is one)."""

from __future__ import annotations

import io
import os
import re
import select
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from browser import Browser, browser_binary, save
from support import ctrl_c_enabled, reacher_plan

pytestmark = pytest.mark.slow
# Each wait's bound on a hang, not a speed target: every wait returns on its event. Generous, since under
# the full suite the command's imports alone took over 45 s (stop 43's CI) on 2 busy cores.
TIMEOUT_S = 180
# The viewer's own handle (index.html keeps it in a local variable): captured from the method its page
# calls every second, has_panicked, once the viewer's script has loaded.
HOOK = """(() => {
  if (typeof wasm_bindgen === 'undefined' || !wasm_bindgen.WebHandle) return false;
  const proto = wasm_bindgen.WebHandle.prototype;
  if (!proto.__lfs_hooked) {
    const original = proto.has_panicked;
    proto.has_panicked = function () { window.__lfs_viewer = this; return original.call(this); };
    proto.__lfs_hooked = true;
  }
  return true;
})()"""
RECEIVED = """(() => {
  const viewer = window.__lfs_viewer;
  const recording = viewer && viewer.get_active_recording_id();
  const range = recording && viewer.get_timeline_time_range(recording, 'frame_index');
  return range && range.max === %d ? recording : null;
})()"""
SHOW_FRAME = """(() => {
  const viewer = window.__lfs_viewer, recording = '%s';
  viewer.set_active_timeline(recording, 'frame_index');
  viewer.set_playing(recording, false);
  viewer.set_time_for_timeline(recording, 'frame_index', %d);
  return true;
})()"""


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def printed_url(process: subprocess.Popen, timeout: float) -> str:
    """The viewer URL `lerobot viz serve=true` prints, read as soon as it is printed."""
    deadline, output = time.monotonic() + timeout, b""
    while time.monotonic() < deadline:
        if not select.select([process.stdout], [], [], max(0.0, deadline - time.monotonic()))[0]:
            break
        chunk = os.read(process.stdout.fileno(), 65536)
        if not chunk:
            break
        output += chunk
        found = re.search(rb"open the web viewer at (http://\S+)", output)
        if found:
            return found.group(1).decode()
    raise AssertionError(f"no viewer URL printed (exit code {process.poll()}):\n{output.decode()[-2000:]}")


def drawn_image(screenshot: np.ndarray, frame: np.ndarray) -> tuple[np.ndarray, tuple[int, int, int, int]]:
    """The screenshot's region drawn in the frame's dominant color (the camera panel's image), resampled
    at the frame's pixel centers, and its box (top, bottom, left, right)."""
    background = np.median(frame.reshape(-1, 3), axis=0)
    ys, xs = np.nonzero((np.abs(screenshot.astype(int) - background) < 30).all(-1))
    if len(ys) == 0:
        return np.zeros_like(frame), (0, 0, 0, 0)
    top, bottom, left, right = ys.min(), ys.max() + 1, xs.min(), xs.max() + 1
    rows = (top + (np.arange(frame.shape[0]) + 0.5) * (bottom - top) / frame.shape[0]).astype(int)
    cols = (left + (np.arange(frame.shape[1]) + 0.5) * (right - left) / frame.shape[1]).astype(int)
    return screenshot[rows][:, cols], (top, bottom, left, right)


@pytest.fixture(scope="module")
def default_rendered(tmp_path_factory):
    """The tiny reacher dataset at the default rendering quality: `drawn_image` finds the camera panel by
    the frame's dominant colour, and the fast-rendered frame's dark blue is also the viewer's selection
    colour (the session's tiny datasets render fast)."""
    from lerobot.datasets import LeRobotDataset

    from lfs_lerobot.collect import collect

    root = collect(reacher_plan(tmp_path_factory.mktemp("data") / "reacher", render_quality="default"))
    return root, LeRobotDataset("lfs/dmc_reacher_easy", root=root)


def test_web_viewer_draws_the_episodes_camera(default_rendered, tmp_path):
    from PIL import Image

    from lfs_lerobot.viz.dataset import to_hwc_uint8

    tiny_reacher_dataset, dataset = default_rendered

    binary = browser_binary()  # skipped (failed under CI) where the browser is missing
    last = dataset.meta.episodes[0]["length"] - 1
    frames = {t: to_hwc_uint8(dataset[t]["observation.images.fixed"]) for t in (0, last)}
    web_port, grpc_port = free_port(), free_port()
    viz = subprocess.Popen(
        [sys.executable, "-X", "faulthandler", "-c",
         "import sys; from lfs_lerobot.cli import main; sys.exit(main())", "viz",
         "dataset=dmc_reacher_easy", f"root={tiny_reacher_dataset}", "episode=0", "serve=true",
         f"web_port={web_port}", f"grpc_port={grpc_port}"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, preexec_fn=ctrl_c_enabled)
    try:
        with Browser(1280, 800, binary) as page:  # starts while the command loads the dataset
            url = printed_url(viz, TIMEOUT_S)
            assert url == f"http://localhost:{web_port}/?url=rerun%2Bhttp://127.0.0.1:{grpc_port}/proxy"
            page.open(url)
            page.wait_for(HOOK, TIMEOUT_S, "the viewer's script loaded")
            # every frame of the episode received (the frame_index timeline spans 0..last)
            recording = page.wait_for(RECEIVED % last, TIMEOUT_S, f"the recording's frames 0..{last}")
            page.evaluate(SHOW_FRAME % (recording, last))  # the time cursor on the last frame, paused
            deadline = time.monotonic() + TIMEOUT_S
            while True:
                page.next_frames()
                png = page.screenshot()
                shot = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
                drawn, (top, bottom, left, right) = drawn_image(shot, frames[last])
                error = np.abs(drawn.astype(int) - frames[last]).mean()
                if error < 3 or time.monotonic() > deadline:
                    break
                time.sleep(0.5)
        save(png, tmp_path / "viz_web_viewer.png")
        if os.environ.get("LFS_VIZ_SCREENSHOT"):
            save(png, Path(os.environ["LFS_VIZ_SCREENSHOT"]))
        # The camera panel shows the episode's frame at the time cursor, scaled up from 32 px, and it is
        # that frame, not another one of the episode.
        assert error < 3, f"the camera frame is not drawn (mean difference {error:.1f}; {tmp_path})"
        assert min(bottom - top, right - left) >= 3 * frames[last].shape[0]
        assert np.abs(drawn.astype(int) - frames[0]).mean() > error + 1
    finally:
        output = b""
        if viz.poll() is None:
            viz.send_signal(signal.SIGINT)  # what Ctrl-C does: the command stops serving and returns
            try:  # its output read meanwhile: a full pipe would keep it from exiting
                output = viz.communicate(timeout=60)[0]
            except subprocess.TimeoutExpired:  # where it hangs: faulthandler prints every thread's stack
                viz.send_signal(signal.SIGABRT)
                output = viz.communicate()[0]
        viz.stdout.close()
    printed = output.decode(errors="replace")
    stacks = printed.partition("Fatal Python error")[2].partition("Extension modules")[0]
    assert viz.returncode == 0, f"Ctrl-C did not stop the command (exit {viz.returncode}):\n{stacks[:6000]}"
