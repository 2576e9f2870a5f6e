"""LeRobot RobotConfigs `xarm` (the real UFACTORY xArm 7) and `xarm_sim` (its MuJoCo twin).

Importing this module registers both types; it loads neither the xArm SDK nor MuJoCo. Every
site-specific value comes from a `robot_cfg/` preset (`lerobot record robot=xarm7 ...` passes them
as `--robot.<field>`); the defaults below only make a bare `--robot.type=xarm_sim` work.
"""

from __future__ import annotations

from dataclasses import dataclass, field

# Registers the camera types a preset may name (config classes only; no camera SDK is imported).
import lerobot.cameras.opencv.configuration_opencv  # noqa: F401
import lerobot.cameras.realsense.configuration_realsense  # noqa: F401
from lerobot.cameras.configs import CameraConfig
from lerobot.robots.config import RobotConfig

from lfs_lerobot.robot.features import check_task
from lfs_lerobot.robot.safety import SafetyLimits


@dataclass(kw_only=True)
class XarmCommonConfig(RobotConfig):
    """What the arm and the twin share: task, control rate, image, safety limits, home (metres)."""

    task: str = "reach"  # reach: xyz actions, gripper locked closed; pick: xyz + gripper
    fps: int = 10  # commands per second (the dataset's fps)
    image_size: int = 256  # square frames, as the policies are trained on
    camera_name: str = "front"  # observation.images.<camera_name>
    step_size: float = 0.02  # m of end-effector motion per unit of delta action
    workspace_min: list[float] = field(default_factory=lambda: [0.25, -0.3, 0.0])
    workspace_max: list[float] = field(default_factory=lambda: [0.65, 0.3, 0.4])
    table_z: float = 0.0
    min_clearance: float = 0.005  # m above the table the end-effector never goes below
    max_step: float = 0.025  # m per command, per axis
    max_speed: float = 0.25  # m/s, per axis
    home: list[float] = field(default_factory=lambda: [0.4, 0.0, 0.25])  # end-effector xyz, m

    def __post_init__(self):
        super().__post_init__()
        check_task(self.task)
        if self.fps <= 0 or self.image_size <= 0 or self.step_size <= 0:
            raise ValueError(
                f"fps ({self.fps}), image_size ({self.image_size}) and step_size "
                f"({self.step_size}) must all be > 0."
            )
        limits = self.safety_limits()  # validates the box
        if (
            len(self.home) != 3
            or any(
                not lo <= h <= hi
                for h, lo, hi in zip(self.home, self.workspace_min, self.workspace_max, strict=True)
            )
            or self.home[2] < limits.floor
        ):
            raise ValueError(
                f"home {self.home} must be an xyz position inside the workspace box "
                f"{self.workspace_min}..{self.workspace_max} and above the table."
            )

    def safety_limits(self) -> SafetyLimits:
        return SafetyLimits(
            tuple(self.workspace_min),
            tuple(self.workspace_max),
            self.table_z,
            self.min_clearance,
            self.max_step,
            self.max_speed,
            1.0 / self.fps,
        )


@RobotConfig.register_subclass("xarm")
@dataclass(kw_only=True)
class XarmConfig(XarmCommonConfig):
    """The real arm over `xarm-python-sdk` (positions in the SDK are mm and degrees)."""

    ip: str = ""  # the controller's address, e.g. 192.168.1.185 (from the robot preset)
    home_rpy: list[float] = field(default_factory=lambda: [180.0, 0.0, 0.0])  # tool pointing down, deg
    motion_mode: int = 7  # 7: Cartesian online planning (a new target replaces the old); 0: position mode
    home_speed: float = 50.0  # mm/s for the slow move home
    max_acc: float = 1000.0  # mm/s^2 for every Cartesian command
    gripper_open: float = 850.0  # SDK gripper units (0..850)
    gripper_closed: float = 0.0
    gripper_speed: float = 3000.0
    pick_height: float = 0.1  # m: the pick detector's end-effector height at the end of a trial
    gripper_holding: float = 0.05  # gripper opening (0..1) above which a closed gripper holds something
    cameras: dict[str, CameraConfig] = field(default_factory=dict)

    def __post_init__(self):
        super().__post_init__()
        if self.cameras and set(self.cameras) != {self.camera_name}:
            raise ValueError(
                f"The xarm robot takes one camera named '{self.camera_name}' (camera_name); "
                f"got cameras {', '.join(self.cameras)}. Rename it or set camera_name."
            )


@RobotConfig.register_subclass("xarm_sim")
@dataclass(kw_only=True)
class XarmSimConfig(XarmCommonConfig):
    """The MuJoCo twin: same features and safety layer; episodes of `episode_length` commands."""

    episode_length: int = 50
    seed: int = 0  # the scene of episode i is drawn with seed + i
    # Random target (reach) / object (pick) positions, xyz boxes in metres (z ignored for pick). The
    # reach target rests on the table (z: its 2.5 cm radius), as a real one does; a box with a z range
    # floats it (a 3-D goal that one camera sees without depth).
    reach_goal_min: list[float] = field(default_factory=lambda: [0.3, -0.2, 0.025])
    reach_goal_max: list[float] = field(default_factory=lambda: [0.55, 0.2, 0.025])
    pick_object_min: list[float] = field(default_factory=lambda: [0.35, -0.15, 0.0])
    pick_object_max: list[float] = field(default_factory=lambda: [0.55, 0.15, 0.0])
    reach_threshold: float = 0.05  # m: success when the end-effector ends this close to the goal
    pick_height: float = 0.1  # m: success when the object ends this far above the table
