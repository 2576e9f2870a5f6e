"""Render settings shared by our MuJoCo envs.

"default" draws exactly what the simulators' own renderers draw (dm_control's `physics.render`,
`mujoco.Renderer` on the task's XML). "fast" is for CPU-sized datasets under a software renderer:
no shadow maps, no reflections and no multisampling, whose cost per frame does not shrink with the
image size. A dataset records the setting, so its policies are evaluated on frames drawn the same way.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the configs import this module; MuJoCo loads only when an env renders
    import mujoco

RENDER_QUALITIES = ("default", "fast")


def check_render_quality(quality: str) -> str:
    if quality not in RENDER_QUALITIES:
        raise ValueError(f"render_quality={quality!r}: valid settings are {', '.join(RENDER_QUALITIES)}.")
    return quality


def fast_model(model: mujoco.MjModel) -> None:
    """Multisampling off in `model`'s offscreen buffer; must run before a rendering context is made."""
    model.vis.quality.offsamples = 0


def fast_scene(scene: mujoco.MjvScene) -> None:
    """Shadows and reflections off (dm_control's render flags "shadow" and "reflection")."""
    import mujoco  # deferred: see above

    for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
        scene.flags[flag] = 0
