"""The render settings: "default" is the simulators' own rendering, "fast" drops shadows,
reflections and multisampling, and a dataset's setting reaches its evaluation env."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from dm_control import suite

from lfs_lerobot.envs.adroit import AdroitEnv
from lfs_lerobot.envs.dmc import DmcEnv
from lfs_lerobot.envs.render_quality import check_render_quality

SIZE = 48


def dm_control_frame(domain: str, task: str, camera: str, seed: int, fast: bool) -> np.ndarray:
    """dm_control's own render of the task's initial state, configured by hand."""
    env = suite.load(domain, task, task_kwargs={"random": 0})
    env.task.random.seed(seed)
    env.reset()
    flags = None
    if fast:
        env.physics.model.vis.quality.offsamples = 0
        flags = {"shadow": False, "reflection": False}
    return env.physics.render(SIZE, SIZE, camera_id=camera, render_flag_overrides=flags)


@pytest.mark.parametrize("quality", ["default", "fast"])
def test_dmc_frames_are_dm_controls_own_render_with_those_settings(quality):
    env = DmcEnv("walker_stand", cameras=("side",), image_size=SIZE, render_quality=quality)
    obs, _ = env.reset(seed=3)
    expected = dm_control_frame("walker", "stand", "side", seed=3, fast=quality == "fast")
    np.testing.assert_array_equal(obs["pixels"]["side"], expected)


def test_fast_rendering_changes_lighting_not_the_scene():
    frames = {}
    for quality in ("default", "fast"):
        env = DmcEnv("walker_stand", cameras=("side",), image_size=SIZE, render_quality=quality)
        frames[quality] = env.reset(seed=3)[0]["pixels"]["side"].astype(int)
    difference = np.abs(frames["default"] - frames["fast"])
    assert difference.max() > 0  # shadows and the floor's reflection are gone
    assert difference.mean() < 25  # same bodies, same camera: most pixels stay close


@pytest.mark.parametrize("quality", ["default", "fast"])
def test_adroit_frames_are_mujocos_own_renderer_with_those_settings(quality):
    env = AdroitEnv("pen", cameras=("fixed",), image_size=SIZE, render_quality=quality)
    frame = env.reset(seed=5)[0]["pixels"]["fixed"]
    model = env.model  # the task's own model; rendered again by a renderer configured here
    if quality == "fast":
        model.vis.quality.offsamples = 0
    renderer = mujoco.Renderer(model, SIZE, SIZE)
    if quality == "fast":
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
    renderer.update_scene(env.data, camera="fixed")
    np.testing.assert_array_equal(frame, renderer.render())
    assert model.vis.quality.offsamples == (0 if quality == "fast" else 8)  # the XML's 8 samples
    renderer.close()


def test_unknown_render_quality_is_refused():
    with pytest.raises(ValueError, match="valid settings are default, fast"):
        check_render_quality("ultra")
    with pytest.raises(ValueError, match="render_quality"):
        DmcEnv("reacher_easy", render_quality="ultra")
