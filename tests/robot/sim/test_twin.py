"""The twin Robot: scenes, control through the safety layer, the paper's detectors on known states."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import event, given
from hypothesis import strategies as st
from safety_strategies import ROBOT_EXAMPLES, assert_safe_command, command_sequences, finite_commands, fuzz

from lfs_lerobot.robot.configuration_xarm import XarmSimConfig
from lfs_lerobot.robot.safety import SafetyError, allowed_box
from lfs_lerobot.robot.sim.mjcf import PRISM_HALF_HEIGHT
from lfs_lerobot.robot.sim.robot import XarmSim
from lfs_lerobot.robot.sim.world import TOOL_DOWN


@pytest.fixture
def twin():
    robots = []

    def make(task: str, **fields) -> XarmSim:
        robot = XarmSim(XarmSimConfig(task=task, image_size=32, **fields))
        robot.connect()
        robots.append(robot)
        return robot

    yield make
    for robot in robots:
        robot.disconnect()


@pytest.fixture
def clock(monkeypatch) -> list[float]:
    """The twin's clock (its episode time), standing still unless the test moves it: `clock[0] += s`."""
    from types import SimpleNamespace

    from lfs_lerobot.robot.sim import robot as sim_robot

    now = [100.0]
    monkeypatch.setattr(sim_robot, "time", SimpleNamespace(perf_counter=lambda: now[0]))
    return now


@pytest.mark.parametrize("task", ["reach", "pick"])
def test_reset_puts_the_arm_home_tool_down_and_draws_the_scene(twin, task):
    robot = twin(task)
    robot.reset_episode(7)
    obs = robot.get_observation()
    assert set(obs) == set(robot.observation_features)
    np.testing.assert_allclose([obs["ee_x"], obs["ee_y"], obs["ee_z"]], robot.config.home, atol=2e-3)
    tool = robot.world.data.site_xmat[robot.world._tcp].reshape(3, 3)
    np.testing.assert_allclose(tool, TOOL_DOWN, atol=1e-2)
    assert obs["front"].shape == (32, 32, 3) and obs["front"].dtype == np.uint8 and obs["front"].std() > 5
    cfg = robot.config
    if task == "reach":
        assert obs["gripper_pos"] < 0.5  # locked closed on the red object
        goal = robot.world.goal
        assert np.all(goal >= cfg.reach_goal_min) and np.all(goal <= cfg.reach_goal_max)
    else:
        assert obs["gripper_pos"] == pytest.approx(1.0)
        assert robot.world.object_height() == pytest.approx(0.0, abs=2e-3)
    first = robot.world.goal.copy() if task == "reach" else robot.world.object_pos()
    robot.reset_episode(7)
    again = robot.world.goal if task == "reach" else robot.world.object_pos()
    np.testing.assert_allclose(first, again)  # a seed gives the same scene


def test_delta_commands_move_the_end_effector_within_the_safety_limits(twin):
    robot = twin("reach")
    start = robot.world.ee_pos()
    sent = robot.send_action({"delta_x": 1.0, "delta_y": 0.0, "delta_z": 0.0})
    moved = robot.world.ee_pos() - start
    assert moved[0] == pytest.approx(robot.config.step_size, abs=3e-3) and abs(moved[2]) < 3e-3
    assert sent["delta_x"] == pytest.approx(1.0)
    sent = robot.send_action({"delta_x": 0.0, "delta_y": 9.0, "delta_z": 0.0})  # clipped to max_step
    assert sent["delta_y"] == pytest.approx(robot.config.max_step / robot.config.step_size)
    for _ in range(20):  # straight down: stops at the table + clearance
        robot.send_action({"delta_x": 0.0, "delta_y": 0.0, "delta_z": -1.0})
    assert robot.world.ee_pos()[2] == pytest.approx(robot.limits.floor, abs=3e-3)


def test_reach_detector_uses_the_end_effector_to_goal_distance(twin):
    robot = twin("reach")
    robot.world.goal = robot.world.ee_pos() + [0.0, 0.0, 0.03]
    assert robot.success()
    robot.world.goal = robot.world.ee_pos() + [0.0, 0.08, 0.0]
    assert not robot.success()


def test_pick_detector_uses_the_object_height(twin):
    robot = twin("pick")
    assert not robot.success()
    world = robot.world
    adr = world.model.joint("object").qposadr[0]
    world.data.qpos[adr + 2] = PRISM_HALF_HEIGHT + 0.15
    mujoco.mj_forward(world.model, world.data)
    assert robot.success()


def test_gripper_closes_and_opens_on_keyboard_ee_values(twin):
    robot = twin("pick")
    for _ in range(3):
        robot.send_action({"delta_x": 0.0, "delta_y": 0.0, "delta_z": 0.0, "gripper": 0.0})
    assert robot.get_observation()["gripper_pos"] < 0.1
    robot.send_action({"delta_x": 0.0, "delta_y": 0.0, "delta_z": 0.0, "gripper": 1.0})  # stay
    assert robot.get_observation()["gripper_pos"] < 0.1
    for _ in range(3):
        robot.send_action({"delta_x": 0.0, "delta_y": 0.0, "delta_z": 0.0, "gripper": 2.0})
    assert robot.get_observation()["gripper_pos"] > 0.9


def test_under_lerobot_record_a_new_scene_starts_after_episode_length_commands(twin, clock):
    robot = twin("reach", episode_length=3, fps=1)  # the clock stands still: only the command count counts
    goals = []
    for _ in range(3):
        robot.get_observation()
        goals.append(robot.world.goal.copy())
        robot.send_action({"delta_x": 1.0, "delta_y": 0.0, "delta_z": 0.0})
    assert robot.episode_index == 0  # the 4th observation starts scene 1 ...
    obs = robot.get_observation()
    assert robot.episode_index == 1 and robot.steps == 0 and robot.episode_seed == robot.config.seed + 1
    np.testing.assert_allclose([obs["ee_x"], obs["ee_y"], obs["ee_z"]], robot.config.home, atol=2e-3)
    assert not np.allclose(goals[0], robot.world.goal)
    robot.reset_episode(50)  # ... and evaluation takes over the episode boundaries
    for _ in range(5):
        robot.send_action({"delta_x": 0.0, "delta_y": 0.0, "delta_z": 0.0})
    robot.get_observation()
    assert robot.episode_seed == 50


def test_a_slow_recording_loop_still_gets_a_new_scene_after_its_episode_time(twin, clock):
    # lerobot-record's episode: 100 steps at 50 fps, 2 s; the twin allows half a period more.
    robot = twin("reach", episode_length=100, fps=50)
    robot.get_observation()
    robot.send_action({"delta_x": 0.0, "delta_y": 0.0, "delta_z": 0.0})
    clock[0] += 2.0
    robot.get_observation()
    assert robot.episode_index == 0  # in time (2 s, within the half period): the same scene
    robot.send_action({"delta_x": 0.0, "delta_y": 0.0, "delta_z": 0.0})
    clock[0] += 0.02  # the loop fell behind and lerobot-record ended the episode
    robot.get_observation()
    assert robot.episode_index == 1 and robot.steps == 0


# ---------------------------------------------------------------- property tests of the twin's safety


@pytest.fixture(scope="module")
def fuzzed_twin():
    """One connected twin per task; every world.step target is recorded (the real step still runs)."""
    robots = {}
    for task in ("reach", "pick"):
        robot = XarmSim(XarmSimConfig(task=task, image_size=16))
        robot.connect()
        robot.targets = []
        real_step = robot.world.step

        def recording_step(target, gripper, _targets=robot.targets, _step=real_step):
            _targets.append(np.array(target, float))
            _step(target, gripper)

        robot.world.step = recording_step
        robots[task] = robot
    yield robots
    for robot in robots.values():
        robot.disconnect()


def _action(delta, gripper=None) -> dict:
    action = dict(zip(("delta_x", "delta_y", "delta_z"), (float(v) for v in delta), strict=True))
    return action if gripper is None else {**action, "gripper": float(gripper)}


TRACKING = 0.01  # m: how far the twin's end-effector may end from a (safe) target after one period


def target_by_hand(current: np.ndarray, delta: np.ndarray, config: XarmSimConfig) -> np.ndarray:
    """Where a delta command should send the end-effector, from the robot preset's numbers: each axis
    moves delta x step_size metres, at most max_step and max_speed / fps, and ends inside the
    workspace box, never below the table plus the clearance."""
    per_axis = min(config.max_step, config.max_speed / config.fps)
    target = []
    for axis in range(3):
        move = min(max(float(delta[axis]) * config.step_size, -per_axis), per_axis)
        low = config.workspace_min[axis] if axis < 2 else max(config.workspace_min[2],
                                                                config.table_z + config.min_clearance)
        target.append(min(max(float(current[axis]) + move, low), config.workspace_max[axis]))
    return np.array(target)


@fuzz(ROBOT_EXAMPLES)
@given(task=st.sampled_from(["reach", "pick"]), seed=st.integers(0, 10_000), data=st.data())
def test_fuzzed_command_sequences_keep_the_twin_in_the_box_and_refuse_non_finite_input(
    fuzzed_twin, task, seed, data
):
    robot = fuzzed_twin[task]
    robot.reset_episode(seed)
    limits = robot.limits
    lo, hi = allowed_box(limits)
    for delta in data.draw(command_sequences(max_size=15, finite=False)):
        gripper = data.draw(st.one_of(st.floats(-1, 3), st.sampled_from([np.nan, np.inf]))) \
            if task == "pick" else None
        current, qpos, sent_before = robot.world.ee_pos(), robot.world.data.qpos.copy(), len(robot.targets)
        if not (np.all(np.isfinite(delta)) and (gripper is None or np.isfinite(gripper))):
            event("a non-finite command")
            with pytest.raises(SafetyError, match="finite number.*no command was sent"):
                robot.send_action(_action(delta, gripper))
            assert len(robot.targets) == sent_before  # nothing commanded, the arm did not move
            np.testing.assert_array_equal(robot.world.data.qpos, qpos)
            continue
        sent = robot.send_action(_action(delta, gripper))
        target = robot.targets[-1]
        assert_safe_command(current, target, limits)
        expected = target_by_hand(current, delta, robot.config)
        np.testing.assert_allclose(target, expected, rtol=0, atol=1e-9)
        np.testing.assert_allclose([sent[k] for k in ("delta_x", "delta_y", "delta_z")],
                                   (expected - current) / robot.config.step_size, rtol=0, atol=1e-7)
        reached = robot.world.ee_pos()
        assert np.all(reached >= lo - TRACKING) and np.all(reached <= hi + TRACKING), (reached, lo, hi)


@fuzz(ROBOT_EXAMPLES)
@given(seed=st.integers(0, 10_000), offsets=st.lists(st.floats(-0.6, 0.6), min_size=7, max_size=7),
       delta=finite_commands)
def test_from_a_random_arm_posture_the_twin_moves_one_safe_step_or_refuses(fuzzed_twin, seed, offsets, delta):
    """Random joint postures put the measured position anywhere, also outside the box."""
    robot = fuzzed_twin["reach"]
    robot.reset_episode(seed)
    world = robot.world
    q = world.data.qpos[world._arm_qpos] + np.array(offsets)
    world.data.qpos[world._arm_qpos] = q
    world.data.ctrl[: len(q)] = q
    mujoco.mj_forward(world.model, world.data)
    current, qpos, sent_before = world.ee_pos(), world.data.qpos.copy(), len(robot.targets)
    lo, hi = allowed_box(robot.limits)
    outside = np.max(np.maximum(lo - current, current - hi))
    event("measured outside the box" if outside > 0 else "measured inside the box")
    if outside > robot.limits.step_limit:
        with pytest.raises(SafetyError, match="outside the allowed box"):
            robot.send_action(_action(delta))
        assert len(robot.targets) == sent_before
        np.testing.assert_array_equal(world.data.qpos, qpos)
    else:
        robot.send_action(_action(delta))
        assert_safe_command(current, robot.targets[-1], robot.limits)
