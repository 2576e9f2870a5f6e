"""On-robot evaluation: N trials of a trained policy (or the twin's scripted demonstrator) on the real
xArm or its twin, through the Robot API (the same features and safety layer as recording).

Between trials the twin resets itself (trial i uses scene seed `seed + i`); on the real arm the
operator resets the scene and presses Enter. Success comes from the paper's detector; on the real arm
the operator confirms or overrides it (reach needs the operator: the arm cannot see the target).
The policy is loaded with LeRobot's `from_pretrained` and its own saved pre/post-processors.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import torch
from lerobot.configs.policies import PreTrainedConfig

from lfs_lerobot.presets import PresetError
from lfs_lerobot.protocol import FIRST_EVAL_SEED
from lfs_lerobot.robot.features import STATE_KEYS, TASK_DESCRIPTIONS, action_keys
from lfs_lerobot.robot.sim.expert import ScriptedExpert


class Agent(Protocol):
    def reset(self) -> None: ...
    def act(self, observation: dict[str, Any]) -> dict[str, float]: ...


class PolicyAgent:
    """A LeRobot policy checkpoint with its saved processors, acting on Robot observations."""

    def __init__(self, model_dir: Path, task: str, camera: str, device: str | None = None):
        # deferred: LeRobot's policy factory (about a second), for policy agents only
        from lerobot.policies.factory import get_policy_class, make_pre_post_processors

        config = PreTrainedConfig.from_pretrained(model_dir)
        if device:
            config.device = device
        self.keys = action_keys(task)
        width = config.output_features["action"].shape[0]
        if width != len(self.keys):
            raise PresetError(
                f"The policy in {model_dir} outputs {width} action values, but task {task} takes "
                f"{len(self.keys)} ({', '.join(self.keys)}): was it trained on the other task?"
            )
        self.image_key = f"observation.images.{camera}"
        if self.image_key not in config.input_features:
            raise PresetError(
                f"The policy in {model_dir} reads {', '.join(config.input_features)}, not this "
                f"robot's camera {self.image_key}; set the robot preset's camera_name to match."
            )
        # Checked before the weights and processors are loaded: a mismatch costs nothing.
        self.policy = get_policy_class(config.type).from_pretrained(model_dir, config=config).eval()
        self.device = torch.device(config.device or "cpu")
        self.preprocessor, self.postprocessor = make_pre_post_processors(
            config,
            pretrained_path=str(model_dir),
            preprocessor_overrides={"device_processor": {"device": str(self.device)}},
        )
        self.task = TASK_DESCRIPTIONS[task]
        self.camera = camera

    def reset(self) -> None:
        self.policy.reset()
        self.preprocessor.reset()
        self.postprocessor.reset()

    def act(self, observation: dict[str, Any]) -> dict[str, float]:
        from lerobot.policies.utils import prepare_observation_for_inference  # deferred, as the factory

        frame = {
            self.image_key: observation[self.camera],
            "observation.state": np.array([observation[k] for k in STATE_KEYS], np.float32),
        }
        with torch.inference_mode():
            batch = prepare_observation_for_inference(frame, self.device, self.task)
            action = self.postprocessor(self.policy.select_action(self.preprocessor(batch)))
        values = action.squeeze(0).to("cpu").numpy()
        return {k: float(v) for k, v in zip(self.keys, values, strict=True)}


class ScriptedAgent:
    """The twin's privileged demonstrator (what `teleop=scripted` records), for its success rate."""

    def __init__(self, twin, noise: float = 0.1, seed: int = 0):
        self.twin, self.expert = twin, ScriptedExpert(noise=noise, seed=seed)

    def reset(self) -> None:
        self.expert.reset()

    def act(self, observation: dict[str, Any]) -> dict[str, float]:
        return self.expert.act(self.twin)


@dataclass
class Trial:
    trial: int
    success: bool
    judged_by: str  # "detector" or "operator"
    detector: bool | None
    seed: int | None = None
    seconds: float = 0.0


def ask_operator(prompt: Callable[[str], str], trial: int, detector: bool | None) -> tuple[bool, str]:
    """Accept the detector with Enter (when it has a verdict), or mark the trial y / n."""
    said = {True: "success", False: "failure", None: "no verdict (it cannot see this task's state)"}[detector]
    while True:
        answer = prompt(
            f"Trial {trial}: the detector says {said}. "
            + ("Enter to accept, or " if detector is not None else "")
            + "y = success, n = failure: "
        )
        answer = answer.strip().lower()
        if answer == "" and detector is not None:
            return detector, "detector"
        if answer in ("y", "yes", "n", "no"):
            return answer.startswith("y"), "operator"


def run_trials(
    robot,
    agent: Agent,
    trials: int,
    episode_length: int,
    *,
    seed: int = FIRST_EVAL_SEED,
    prompt: Callable[[str], str] | None = None,
    realtime: bool | None = None,
    on_trial: Callable[[Trial], None] | None = None,
) -> list[Trial]:
    """`trials` episodes of `episode_length` commands; the twin (has `reset_episode`) resets itself.

    `prompt`: the operator's input (default `input`); `on_trial`: called with each finished trial, so
    a caller keeps the trials finished before a Ctrl-C or a fault. On the real arm each command is
    paced to `1 / fps` (`time.perf_counter` and `time.sleep`)."""
    prompt = prompt or input  # looked up now, not at import: a test's scripted operator replaces it
    twin = hasattr(robot, "reset_episode")
    realtime = not twin if realtime is None else realtime
    period = 1.0 / robot.config.fps
    results = []
    for i in range(trials):
        if twin:
            robot.reset_episode(seed + i)
        else:
            prompt(
                f"Trial {i + 1}/{trials}: reset the scene, then press Enter to start (Ctrl-C stops the arm). "
            )
            robot.configure()  # back home, gripper as the task starts
        agent.reset()
        start = time.perf_counter()
        for _ in range(episode_length):
            tick = time.perf_counter()
            robot.send_action(agent.act(robot.get_observation()))
            if realtime:
                time.sleep(max(0.0, period - (time.perf_counter() - tick)))
        seconds = time.perf_counter() - start
        if twin:
            verdict = robot.success()
            results.append(Trial(i, verdict, "detector", verdict, seed + i, seconds))
        else:
            detector = robot.detect_success(robot.get_observation())
            verdict, judge = ask_operator(prompt, i + 1, detector)
            results.append(Trial(i, verdict, judge, detector, None, seconds))
        print(
            f"trial {i + 1}/{trials}: {'success' if results[-1].success else 'failure'} "
            f"({results[-1].judged_by})",
            flush=True,
        )
        if on_trial is not None:
            on_trial(results[-1])
    return results


def summarize(results: list[Trial], info: dict[str, Any]) -> dict[str, Any]:
    return {
        **info,
        "trials": len(results),
        "successes": sum(r.success for r in results),
        "success_rate": float(np.mean([r.success for r in results])) if results else 0.0,
        "per_trial": [asdict(r) for r in results],
    }


def format_table(report: dict[str, Any]) -> str:
    lines = [f"{'trial':>5}  {'seed':>6}  {'result':<8} judged by", "-" * 36]
    for r in report["per_trial"]:
        seed = "-" if r["seed"] is None else str(r["seed"])
        lines.append(
            f"{r['trial'] + 1:>5}  {seed:>6}  {'success' if r['success'] else 'failure':<8} {r['judged_by']}"
        )
    lines.append("-" * 36)
    lines.append(
        f"{report['robot']} {report['task']}: {report['successes']}/{report['trials']} = "
        f"{100 * report['success_rate']:.0f}% success  (policy: {report['policy']})"
    )
    return "\n".join(lines)


def write_report(report: dict[str, Any], path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(report, indent=2))
    return path
