"""The real-arm driver against a fake XArmAPI at the SDK boundary (nothing above it is faked).

The fake (fake_xarm.py) records every call; each recorded call is also bound against the real SDK's
signatures, so the driver calls XArmAPI the way the SDK accepts. The camera is a frame source
(LeRobot's OpenCV camera cannot open a file at a fixed size)."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from fake_xarm import STOP, FakeXArmAPI, FrameSource
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from safety_strategies import ROBOT_EXAMPLES, assert_safe_command, command_sequences, fuzz, positions_near

import lfs_lerobot.robot.xarm as xarm_module
from lfs_lerobot.robot.configuration_xarm import XarmConfig
from lfs_lerobot.robot.safety import SafetyError, allowed_box
from lfs_lerobot.robot.xarm import Xarm, XarmFault


@pytest.fixture
def arm(monkeypatch):
    fakes: list[FakeXArmAPI] = []
    monkeypatch.setattr(xarm_module, "make_xarm_api", lambda ip: fakes.append(FakeXArmAPI(ip)) or fakes[-1])

    def connect(task: str = "pick", **fields) -> tuple[Xarm, FakeXArmAPI]:
        robot = Xarm(XarmConfig(task=task, ip="127.0.0.1", image_size=32, **fields))
        robot.cameras = {"front": FrameSource()}
        robot.connect()
        return robot, fakes[-1]

    return connect


def test_connect_clears_faults_enables_motion_and_moves_home_slowly(arm):
    robot, api = arm("reach")
    names = api.names()
    assert api.ip == "127.0.0.1"
    assert names[:4] == ["clean_warn", "clean_error", "motion_enable", "set_mode"]
    home = next(c for c in api.calls if c[0] == "set_position")
    assert home[1][:3] == pytest.approx((400.0, 0.0, 250.0)) and home[2]["wait"] is True
    assert home[2]["speed"] == robot.config.home_speed
    grip = next(c for c in api.calls if c[0] == "set_gripper_position")
    assert grip[1][0] == robot.config.gripper_closed  # reach: locked closed on the held object
    assert [c[1][0] for c in api.calls if c[0] == "set_mode"] == [0, 7]
    assert robot.cameras["front"].is_connected


def test_observation_is_in_metres_with_the_gripper_opening_and_a_square_image(arm):
    robot, api = arm("pick")
    obs = robot.get_observation()
    assert (obs["ee_x"], obs["ee_y"], obs["ee_z"]) == pytest.approx((0.4, 0.0, 0.25))
    assert obs["gripper_pos"] == pytest.approx(1.0)  # pick starts open
    assert obs["front"].shape == (32, 32, 3)
    assert set(obs) == set(robot.observation_features)


def test_commands_go_through_the_safety_layer(arm):
    robot, api = arm("pick", table_z=0.0, min_clearance=0.01)
    api.pose[:3] = [640.0, 0.0, 15.0]  # near the +x wall and the table
    sent = robot.send_action({"delta_x": 5.0, "delta_y": 0.5, "delta_z": -1.0, "gripper": 0.0})
    move = [c for c in api.calls if c[0] == "set_position"][-1]
    x, y, z = move[1][:3]
    assert x == pytest.approx(650.0)  # workspace box
    assert y == pytest.approx(10.0)  # 0.5 * step_size
    assert z == pytest.approx(10.0)  # never below table + clearance
    assert move[2]["wait"] is False and move[2]["speed"] == pytest.approx(250.0)
    assert sent["delta_x"] == pytest.approx(0.5)  # the clipped step that was actually sent
    assert [c[1][0] for c in api.calls if c[0] == "set_gripper_position"][-1] == robot.config.gripper_closed


def test_an_error_code_stops_the_arm_and_raises_a_clear_error(arm):
    robot, api = arm("reach")
    connected = len(api.calls)  # the home move (a set_position too) is among these
    api.errors["set_position"] = 31  # e.g. a collision, reported after this command's set_position
    with pytest.raises(XarmFault, match=r"error code 31 \(after set_position\).*error-code table"):
        robot.send_action({"delta_x": 1.0, "delta_y": 0.0, "delta_z": 0.0})
    measure, command, *after = api.calls[connected:]
    assert measure[0] == "get_position" and after and {c[0] for c in after} == {STOP}  # stopped, nothing else
    # the failing call is this command's move (one step of +x from home), not the home move
    assert command[0] == "set_position" and command[2]["wait"] is False
    assert command[1][:3] == pytest.approx((400.0 + 1000.0 * robot.config.step_size, 0.0, 250.0))


def test_a_failed_sdk_call_stops_the_arm(arm):
    robot, api = arm("reach")
    api.codes["get_position"] = 9
    with pytest.raises(XarmFault, match="get_position failed with code 9"):
        robot.get_observation()
    assert api.names()[-1] == STOP


def test_ctrl_c_during_a_command_stops_the_arm_and_propagates(arm):
    robot, api = arm("pick")
    api.raises["set_position"] = KeyboardInterrupt()
    with pytest.raises(KeyboardInterrupt):
        robot.send_action({"delta_x": 1.0, "delta_y": 0.0, "delta_z": 0.0, "gripper": 1.0})
    assert api.names()[-1] == STOP


@pytest.mark.parametrize(("task", "action", "message"), [
    ("reach", {"delta_x": float("nan"), "delta_y": 0.0, "delta_z": 0.0},
     r"Refusing end-effector action \[nan  0.  0.\]: it must be 3 finite numbers"),
    ("pick", {"delta_x": 0.0, "delta_y": float("-inf"), "delta_z": 0.0, "gripper": 1.0},
     r"Refusing end-effector action \[  0. -inf   0.\]"),
    ("pick", {"delta_x": 1.0, "delta_y": 0.0, "delta_z": 0.0, "gripper": float("nan")},
     "Refusing gripper action nan: it must be a finite number; no command was sent"),
])
def test_non_finite_actions_stop_the_arm_before_anything_moves(arm, task, action, message):
    robot, api = arm(task)
    connected = len(api.calls)
    with pytest.raises(SafetyError, match=message):
        robot.send_action(action)
    new = [c[0] for c in api.calls[connected:]]
    assert new == ["get_position", STOP]  # measured, refused, stopped: no motion command at all


def test_a_non_finite_measured_position_stops_the_arm(arm):
    robot, api = arm("reach")
    api.pose[1] = float("nan")
    with pytest.raises(SafetyError, match="Refusing the measured end-effector position"):
        robot.send_action({"delta_x": 0.0, "delta_y": 0.0, "delta_z": 0.0})
    assert api.names()[-2:] == ["get_position", STOP]


def test_warnings_are_reported_once_without_stopping(arm, caplog):
    robot, api = arm("reach")
    api.warn_code = 11
    robot.get_observation()
    robot.get_observation()
    assert [r.message for r in caplog.records].count(caplog.records[-1].message) == 1
    assert "warning code 11" in caplog.records[-1].message
    assert STOP not in api.names()


def test_disconnect_stops_the_arm_and_closes_everything(arm):
    robot, api = arm("pick")
    robot.disconnect()
    assert api.names()[-2:] == [STOP, "disconnect"]
    assert not robot.is_connected and not robot.cameras["front"].is_connected


def test_every_call_matches_the_real_sdk_signature(arm):
    robot, api = arm("pick")
    robot.get_observation()
    robot.send_action({"delta_x": 1.0, "delta_y": 0.0, "delta_z": 0.0, "gripper": 0.0})
    robot.disconnect()
    from xarm.wrapper import XArmAPI

    for name, args, kwargs in api.calls:
        inspect.signature(getattr(XArmAPI, name)).bind(None, *args, **kwargs)  # raises on a mismatch


def test_missing_ip_or_camera_is_explained(monkeypatch):
    monkeypatch.setattr(xarm_module, "make_xarm_api", FakeXArmAPI)
    with pytest.raises(ValueError, match="needs the controller's IP"):
        Xarm(XarmConfig(task="reach")).connect()
    with pytest.raises(ValueError, match="one camera named 'front'"):
        Xarm(XarmConfig(task="reach", ip="127.0.0.2")).connect()


# ---------------------------------------------------------------- property tests at the SDK boundary


# monkeypatch only swaps the SDK factory, the same for every example.
@settings(fuzz(ROBOT_EXAMPLES),
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(task=st.sampled_from(["reach", "pick"]), data=st.data())
def test_fuzzed_commands_and_measured_poses_give_safe_sdk_targets_or_stop_the_arm(monkeypatch, task, data):
    """Random command sequences while the measured pose follows each target with a random error, jumps
    anywhere, or turns non-finite: every set_position target is safe relative to the pose measured
    just before it; any refused command stops the arm before anything moves."""
    monkeypatch.setattr(xarm_module, "make_xarm_api", FakeXArmAPI)
    robot = Xarm(XarmConfig(task=task, ip="127.0.0.1", image_size=32))
    robot.cameras = {"front": FrameSource()}
    robot.connect()
    api, limits = robot.arm, robot.limits
    safe = 0
    for delta in data.draw(command_sequences(max_size=20, finite=False)):
        kind = data.draw(st.sampled_from(["tracked"] * 7 + ["anywhere"]))
        if kind == "anywhere":
            api.pose[:3] = (data.draw(positions_near(limits)) * 1000.0).tolist()
        else:
            error = np.array(data.draw(st.tuples(*[st.floats(-0.5, 0.5)] * 3))) * limits.step_limit
            api.pose[:3] = (np.array(api.pose[:3]) + error * 1000.0).tolist()
        measured = np.array(api.pose[:3]) / 1000.0
        gripper = None
        if task == "pick":
            gripper = np.nan if data.draw(st.integers(0, 9)) == 0 else data.draw(st.floats(-1, 3))
        action = dict(zip(("delta_x", "delta_y", "delta_z"), map(float, delta), strict=True))
        action.update({} if gripper is None else {"gripper": gripper})
        lo, hi = allowed_box(limits)
        calls_before = len(api.calls)
        finite = np.all(np.isfinite(measured)) and np.all(np.isfinite(delta)) and np.isfinite(gripper or 0)
        if finite and np.max(np.maximum(lo - measured, measured - hi)) <= limits.step_limit:
            robot.send_action(action)
            move = [c for c in api.calls[calls_before:] if c[0] == "set_position"]
            assert len(move) == 1 and move[0][2]["speed"] <= limits.max_speed * 1000.0 + 1e-9
            assert_safe_command(measured, np.array(move[0][1][:3]) / 1000.0, limits)
            safe += 1
            continue
        event("ended by a refused command")
        with pytest.raises(SafetyError, match="no command was sent"):
            robot.send_action(action)
        new = [c[0] for c in api.calls[calls_before:]]
        assert new[-1] == STOP and "set_position" not in new and "set_gripper_position" not in new
        break  # the arm is stopped: the operator reconnects
    event(f"safe commands sent: {'0' if not safe else '1-4' if safe < 5 else '5+'}")
