"""The real-arm trial loop (lfs_lerobot/robot/evaluate.py, the path without the twin) against the fake
SDK (fake_xarm.py) with a scripted operator: trials recorded, the move home before each trial, pacing
at the preset's fps, success from the operator and from `detect_success`, Ctrl-C during a move home
and a connection lost mid-trial.

Time is virtual: the loop's `time` is replaced by a clock that only moves when the loop sleeps (or an
agent says it computed), so pacing is asserted on commanded steps and requested sleeps, never on
wall-clock durations. The robot is the `xarm7` preset with its IP overridden by loopback."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
from fake_xarm import STOP, FakeXArmAPI, FrameSource
from lerobot.configs.types import FeatureType, PolicyFeature
from lerobot.policies.factory import get_policy_class, make_policy_config, make_pre_post_processors

import lerobot_policy_lfs  # noqa: F401  (registers our policy types)
import lfs_lerobot.cli.eval as eval_cli
import lfs_lerobot.robot.evaluate as evaluate
import lfs_lerobot.robot.xarm as xarm_module
from lfs_lerobot.cli import main
from lfs_lerobot.presets import load_preset
from lfs_lerobot.robot.evaluate import Trial, run_trials
from lfs_lerobot.robot.robot_preset import make_robot_config, robot_fields
from lfs_lerobot.robot.xarm import Xarm, XarmFault

LOOPBACK = "127.0.0.1"  # never the preset's LAN address
PRESET_FPS = load_preset("robot", "xarm7")["robot"]["fps"]
HOME_MM = [1000.0 * v for v in load_preset("robot", "xarm7")["robot"]["home"]]


class VirtualClock:
    """`perf_counter` and `sleep` for the loop's `time`: sleeping advances the clock, nothing waits."""

    def __init__(self):
        self.now, self.sleeps = 100.0, []

    def perf_counter(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        assert seconds >= 0
        self.sleeps.append(seconds)
        self.now += seconds


class Arm(FakeXArmAPI):
    """The fake SDK plus what a trial needs: `holding` (an object between the fingers stops the gripper
    at 400 of 850 when it closes), `interrupt_home` (Ctrl-C during the n-th blocking move home),
    `drop_after` (the connection is lost after the n-th step command: from then on `connected` is false
    and every call fails with code -1, as XArmAPI's own `xarm_is_connected` answers) and `raise_after`
    (after the n-th step command the next get_position raises ConnectionResetError)."""

    def __init__(self, ip: str):
        super().__init__(ip)
        self.holding = False
        self.interrupt_home: int | None = None
        self.drop_after: int | None = None
        self.raise_after: int | None = None
        self.homes = self.steps = 0

    def _record(self, name, args, kwargs, value=None):
        if not self.connected and name != "disconnect":
            self.calls.append((name, args, kwargs))
            return -1 if value is None and name != "get_position" else (-1, "xArm is not connect")
        if name == "set_position" and kwargs.get("wait"):
            self.homes += 1
            if self.homes == self.interrupt_home:
                self.raises[name] = KeyboardInterrupt()
        if name == "get_position" and self.raise_after is not None and self.steps == self.raise_after:
            self.raises[name] = ConnectionResetError(104, "Connection reset by peer")
        result = super()._record(name, args, kwargs, value)
        if name == "set_position" and kwargs.get("wait") is False:
            self.steps += 1
            if self.steps == self.drop_after:
                self.connected = False
        return result

    def __getattr__(self, name):
        method = super().__getattr__(name)
        if name != "set_gripper_position":
            return method

        def grip(position, *args, **kwargs):
            result = method(position, *args, **kwargs)
            if self.holding and self.connected:
                self.gripper = max(self.gripper, 400.0)
            return result

        return grip

    def segments(self) -> list[list[tuple]]:
        """The command log split at each blocking move home: [before the first, after each]."""
        parts: list[list[tuple]] = [[]]
        for call in self.calls:
            if call[0] == "set_position" and call[2].get("wait"):
                parts.append([])
            parts[-1].append(call)
        return parts


def steps_in(calls: list[tuple]) -> int:
    return sum(1 for name, _, kwargs in calls if name == "set_position" and kwargs.get("wait") is False)


class Operator:
    """Scripted answers: Enter at each "press Enter to start" (placing the object as `holding` says), then
    the next of `verdicts` at each verdict prompt."""

    def __init__(self, verdicts: list[str], arms: list[Arm], holding: list[bool] | None = None):
        self.verdicts, self.arms, self.holding = list(verdicts), arms, holding
        self.prompts: list[str] = []
        self.started = 0

    def __call__(self, text: str) -> str:
        self.prompts.append(text)
        if "press Enter to start" in text:
            if self.holding is not None:
                self.arms[-1].holding = self.holding[self.started]
            self.started += 1
            return ""
        assert "the detector says" in text, text
        return self.verdicts.pop(0)


class Agent:
    """Up and, for pick, close the gripper; `compute` seconds of virtual time per action (inference)."""

    def __init__(self, clock: VirtualClock, task: str, compute: float = 0.0):
        self.clock, self.task, self.compute = clock, task, compute
        self.resets = 0

    def reset(self) -> None:
        self.resets += 1

    def act(self, observation) -> dict[str, float]:
        self.clock.now += self.compute
        action = {"delta_x": 0.0, "delta_y": 0.0, "delta_z": 0.5}
        return {**action, "gripper": 0.0} if self.task == "pick" else action


@pytest.fixture
def arms(monkeypatch) -> list[Arm]:
    """Every xArm the code under test connects to is a fake on loopback with a frame source camera."""
    made: list[Arm] = []

    def api(ip: str) -> Arm:
        assert ip == LOOPBACK, f"refusing to fake an arm at {ip}"
        made.append(Arm(ip))
        return made[-1]

    monkeypatch.setattr(xarm_module, "make_xarm_api", api)
    monkeypatch.setattr(xarm_module, "make_cameras_from_configs", lambda configs: {"front": FrameSource()})
    real_fields = eval_cli.robot_fields

    def loopback_fields(name, task, overrides=None):  # the preset's, its LAN address and camera replaced
        fields = real_fields(name, task, overrides)
        if fields["type"] == "xarm":
            fields.update(ip=LOOPBACK, cameras={})
        return fields

    monkeypatch.setattr(eval_cli, "robot_fields", loopback_fields)
    return made


@pytest.fixture
def clock(monkeypatch) -> VirtualClock:
    virtual = VirtualClock()
    monkeypatch.setattr(evaluate, "time", virtual)
    return virtual


def connect(arms: list[Arm], task: str, **overrides) -> tuple[Xarm, Arm]:
    fields = robot_fields("xarm7", task, {"image_size": 32, **overrides})
    robot = Xarm(make_robot_config({**fields, "ip": LOOPBACK, "cameras": {}}))
    robot.connect()
    return robot, arms[-1]


# ---------------------------------------------------------------- the loop itself


@pytest.mark.parametrize("fps", [PRESET_FPS, 25])
def test_n_trials_each_start_at_home_and_command_the_trial_length_at_the_fps(arms, clock, fps):
    robot, api = connect(arms, "pick", **({} if fps == PRESET_FPS else {"fps": fps}))
    assert robot.config.fps == fps
    trials, length = 3, 7
    agent, operator = Agent(clock, "pick"), Operator(["", "", ""], arms)
    results = run_trials(robot, agent, trials, length, prompt=operator)

    assert [r.trial for r in results] == [0, 1, 2] and agent.resets == trials
    _, *each = api.segments()
    assert len(each) == 1 + trials  # connect's move home, then one before every trial
    assert steps_in(each[0]) == 0  # connect: home, no step before the first trial
    for part in each[1:]:
        home = part[0]
        assert home[1][:3] == pytest.approx(HOME_MM) and home[2]["speed"] == robot.config.home_speed
        assert steps_in(part) == length  # exactly the trial's commands between two moves home
    assert [name for name, *_ in each[1]].count("set_gripper_position") >= 2  # opened at home, then closed
    # pacing: one sleep per command, each asking for 1 / fps (nothing else took time)
    assert clock.sleeps == pytest.approx([1.0 / fps] * (trials * length))
    assert [r.seconds for r in results] == pytest.approx([length / fps] * trials)
    assert STOP not in api.names()


def test_pacing_subtracts_the_time_a_command_took_and_never_sleeps_negative(arms, clock):
    robot, _ = connect(arms, "reach")
    period = 1.0 / PRESET_FPS
    run_trials(robot, Agent(clock, "reach", compute=0.3 * period), 1, 5, prompt=Operator(["y"], arms))
    assert clock.sleeps == pytest.approx([0.7 * period] * 5)  # every command starts 1 / fps after the last
    clock.sleeps.clear()
    results = run_trials(robot, Agent(clock, "reach", compute=2 * period), 1, 4, prompt=Operator(["n"], arms))
    assert clock.sleeps == [0.0] * 4  # a slow step is not made up for by later ones
    assert results[0].seconds == pytest.approx(8 * period)


def test_success_from_the_detector_or_the_operator_on_pick(arms, clock):
    """The detector (lifted with the gripper closed on the object) decides with Enter; y / n overrides."""
    robot, api = connect(arms, "pick")
    held = [True, False, True, False]
    operator = Operator(["", "", "n", "yes"], arms, holding=held)
    results = run_trials(robot, Agent(clock, "pick"), 4, 3, prompt=operator)
    assert [r.detector for r in results] == held
    assert [(r.success, r.judged_by) for r in results] == [
        (True, "detector"), (False, "detector"), (False, "operator"), (True, "operator")]
    verdicts = [p for p in operator.prompts if "the detector says" in p]
    assert "says success. Enter to accept" in verdicts[0] and "says failure. Enter to accept" in verdicts[1]


def test_reach_has_no_detector_so_the_operator_must_answer(arms, clock):
    robot, _ = connect(arms, "reach")
    operator = Operator(["", "maybe", "Y", "n"], arms)
    results = run_trials(robot, Agent(clock, "reach"), 2, 2, prompt=operator)
    assert [(r.success, r.judged_by, r.detector) for r in results] == [(True, "operator", None),
                                                                       (False, "operator", None)]
    asked = [p for p in operator.prompts if "the detector says" in p]
    assert len(asked) == 4 and all("no verdict" in p and "Enter to accept" not in p for p in asked)


def test_ctrl_c_during_a_move_home_stops_the_arm_and_keeps_the_finished_trials(arms, clock):
    robot, api = connect(arms, "pick")
    api.interrupt_home = 3  # connect's, trial 1's, then Ctrl-C during trial 2's
    kept: list[Trial] = []
    with pytest.raises(KeyboardInterrupt):
        run_trials(robot, Agent(clock, "pick"), 3, 4, prompt=Operator(["y"], arms), on_trial=kept.append)
    assert [(t.trial, t.success) for t in kept] == [(0, True)]
    names = api.names()
    interrupted = max(i for i, (n, _, kw) in enumerate(api.calls) if n == "set_position" and kw.get("wait"))
    assert names[interrupted + 1:] == [STOP]  # stopped at once, nothing commanded after it


@pytest.mark.parametrize("failure", ["drop_after", "raise_after"])
def test_a_connection_lost_mid_trial_stops_the_arm_with_one_clear_error(arms, clock, failure):
    robot, api = connect(arms, "reach")
    setattr(api, failure, 4 + 2)  # trial 1: 4 commands; trial 2 fails after its second
    kept: list[Trial] = []
    with pytest.raises(XarmFault, match=f"Lost the connection to the xArm at {LOOPBACK} ") as error:
        run_trials(robot, Agent(clock, "reach"), 3, 4, prompt=Operator(["y", "n"], arms),
                   on_trial=kept.append)
    assert "\n" not in str(error.value) and "check the arm, the cable" in str(error.value)
    assert len(kept) == 1 and api.steps == 6
    assert api.names()[-1] == STOP


# ---------------------------------------------------------------- through `lerobot eval ... robot=xarm7`


@pytest.fixture(scope="module")
def pick_policy(tmp_path_factory) -> Path:
    """A fixed (untrained, seeded) lfs checkpoint for the arm's pick task, saved as lerobot-train saves
    one: 32 px front camera + the 4 state values in, 4 actions out, with its processors."""
    torch.manual_seed(0)
    config = make_policy_config("lfs", device="cpu", push_to_hub=False)
    config.input_features = {"observation.images.front": PolicyFeature(FeatureType.VISUAL, (3, 32, 32)),
                             "observation.state": PolicyFeature(FeatureType.STATE, (4,))}
    config.output_features = {"action": PolicyFeature(FeatureType.ACTION, (4,))}
    folder = tmp_path_factory.mktemp("arm_policy") / "pretrained_model"
    preprocessor, postprocessor = make_pre_post_processors(config, dataset_stats=None)
    for part in (get_policy_class("lfs")(config), preprocessor, postprocessor):
        part.save_pretrained(folder)
    return folder


def eval_on_arm(pick_policy: Path, out: Path, trials: int, length: int = 3) -> int:
    # only with the `arms` fixture's loopback preset and fake SDK in place: never the preset's LAN address
    assert eval_cli.robot_fields("xarm7", "pick")["ip"] == LOOPBACK
    return main(["eval", f"policy={pick_policy}", "robot=xarm7", "task=pick", f"trials={trials}",
                 f"episode_length={length}", f"output_dir={out}", "device=cpu"])


def result_file(out: Path) -> dict:
    return json.loads((out / "robot_eval_xarm7_pick.json").read_text())


def test_the_cli_runs_the_trials_on_the_arm_with_the_operators_verdicts(pick_policy, arms, clock, tmp_path,
                                                                        monkeypatch, capsys):
    operator = Operator(["y", "n", "y"], arms)
    monkeypatch.setattr("builtins.input", operator)
    assert eval_on_arm(pick_policy, tmp_path, trials=3, length=5) == 0
    report = result_file(tmp_path)
    assert report["trials"] == report["trials_planned"] == 3 and "stopped" not in report
    assert [(t["success"], t["judged_by"]) for t in report["per_trial"]] == [
        (True, "operator"), (False, "operator"), (True, "operator")]
    assert report["episode_length"] == 5 and report["provenance"]["checkpoint"] == str(pick_policy)
    (api,) = arms
    assert [steps_in(part) for part in api.segments()[1:]] == [0, 5, 5, 5]
    assert clock.sleeps and all(0 <= s <= 1.0 / PRESET_FPS for s in clock.sleeps)
    assert len(clock.sleeps) == 15
    assert api.names()[-2:] == [STOP, "disconnect"]
    assert "xarm7 pick: 2/3" in capsys.readouterr().out


def test_the_cli_keeps_the_finished_trials_when_ctrl_c_stops_a_move_home(pick_policy, arms, clock, tmp_path,
                                                                         monkeypatch, capsys):
    def interrupting(api_factory):
        def make(ip):
            api = api_factory(ip)
            api.interrupt_home = 4  # connect's, trial 1's, trial 2's, then Ctrl-C during trial 3's
            return api
        return make

    monkeypatch.setattr(xarm_module, "make_xarm_api", interrupting(xarm_module.make_xarm_api))
    monkeypatch.setattr("builtins.input", Operator(["y", "n"], arms))
    assert eval_on_arm(pick_policy, tmp_path, trials=4) == 130
    out, err = capsys.readouterr()
    assert err.strip() == "Interrupted: the arm was stopped; 2 of 4 trials finished."
    report = result_file(tmp_path)
    assert report["trials"] == 2 and report["trials_planned"] == 4 and report["successes"] == 1
    assert report["stopped"] == "interrupted (Ctrl-C)"
    assert "Results (the 2 trials finished before it stopped)" in out
    (api,) = arms
    interrupted = max(i for i, (n, _, kw) in enumerate(api.calls) if n == "set_position" and kw.get("wait"))
    assert api.names()[interrupted + 1:] == [STOP, STOP, "disconnect"]  # at once, and again on disconnect


def test_the_cli_answers_a_lost_connection_with_one_line_and_keeps_the_finished_trials(
        pick_policy, arms, clock, tmp_path, monkeypatch, capsys):
    def dropping(api_factory):
        def make(ip):
            api = api_factory(ip)
            api.drop_after = 3 + 1  # trial 1: 3 commands; lost after trial 2's first
            return api
        return make

    monkeypatch.setattr(xarm_module, "make_xarm_api", dropping(xarm_module.make_xarm_api))
    monkeypatch.setattr("builtins.input", Operator(["n"], arms))
    assert eval_on_arm(pick_policy, tmp_path, trials=3) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"error: Lost the connection to the xArm at {LOOPBACK} ")
    report = result_file(tmp_path)
    assert report["trials"] == 1 and report["stopped"].startswith("Lost the connection")
    (api,) = arms
    after = api.names()[after_step(api, 4) + 1:]
    assert after[0] in ("get_position", "set_gripper_position") and STOP in after
    assert "set_position" not in after  # nothing moved after the connection was lost


def after_step(api: Arm, n: int) -> int:
    """The index in the command log of the n-th step command."""
    return [i for i, (name, _, kw) in enumerate(api.calls)
            if name == "set_position" and kw.get("wait") is False][n - 1]
