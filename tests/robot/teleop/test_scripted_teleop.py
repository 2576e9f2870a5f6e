"""The scripted teleoperator (as lerobot-record builds it) succeeds on the twin in most episodes."""

import pytest
from lerobot.robots.utils import make_robot_from_config
from lerobot.teleoperators.utils import make_teleoperator_from_config

from lfs_lerobot.robot.configuration_xarm import XarmSimConfig
from lfs_lerobot.robot.teleop.configuration_teleop import ScriptedTeleopConfig


@pytest.mark.parametrize("task", ["reach", "pick"])
def test_scripted_teleop_succeeds_in_most_episodes(task):
    teleop = make_teleoperator_from_config(ScriptedTeleopConfig(noise=0.1, seed=1))
    robot = make_robot_from_config(XarmSimConfig(task=task, image_size=32))
    teleop.connect()  # before the robot, as lerobot-record does
    robot.connect()
    successes = []
    for episode in range(3):
        robot.reset_episode(100 + episode)
        for _ in range(robot.config.episode_length):
            robot.get_observation()
            robot.send_action(teleop.get_action())
        successes.append(robot.success())
    robot.disconnect()
    teleop.disconnect()
    assert sum(successes) >= 2, successes


def test_scripted_teleop_needs_the_twin():
    teleop = make_teleoperator_from_config(ScriptedTeleopConfig())
    teleop.connect()
    with pytest.raises(RuntimeError, match="xarm_sim twin"):
        teleop.get_action()
