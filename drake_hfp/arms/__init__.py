"""Any arm: the scenario's ``robot:`` section, a user's arm in a plant, numerical IK, model-info (docs/arms.md).

* :mod:`~drake_hfp.arms.config`: ``!Puma560 {}`` and ``!UserArm {file, packages, base, flange, ...}``.
* :mod:`~drake_hfp.arms.tool`: the F/T sensor body and the ball tool (SDFormat text, shared with the PUMA's generator).
* :mod:`~drake_hfp.arms.loading`: the arm in a MultibodyPlant (chain, locked joints, actuators, tool).
* :mod:`~drake_hfp.arms.ik`: inverse kinematics of the tool tip for any arm.
* :mod:`~drake_hfp.arms.info`: ``drake-hfp model-info`` for any arm.
"""

from drake_hfp.arms.config import Puma560, RobotConfig, UserArm, load_robot_section
from drake_hfp.arms.ik import ArmIK
from drake_hfp.arms.info import arm_info, describe_robot
from drake_hfp.arms.loading import Arm, JointData, add_arm, add_user_arm, example_robot_data_dir, make_arm_plant
from drake_hfp.arms.tool import BallToolConfig, FtSensorBodyConfig

__all__ = [
    "Puma560",
    "UserArm",
    "RobotConfig",
    "load_robot_section",
    "BallToolConfig",
    "FtSensorBodyConfig",
    "Arm",
    "JointData",
    "add_user_arm",
    "add_arm",
    "make_arm_plant",
    "example_robot_data_dir",
    "ArmIK",
    "arm_info",
    "describe_robot",
]
