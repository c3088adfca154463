"""The LeafSystems of the drake_hfp diagram, one per file (docs/layout.md)."""

from drake_hfp.systems.contact_truth import ContactGroundTruth
from drake_hfp.systems.controller_base import (
    ControllerModel,
    DampedLeastSquaresConfig,
    ModelErrorConfig,
    PDGains,
    TorqueController,
    damped_solve,
)
from drake_hfp.systems.force_profile import Constant, ForceProfile, ForceProfileSource, Piecewise, Ramp, Sine, Sum
from drake_hfp.systems.ft_sensor import ForceTorqueSensor, ForceTorqueSensorConfig
from drake_hfp.systems.hybrid_common import ForceLoopConfig, ImpactDetectionConfig
from drake_hfp.systems.joint_ct import JointComputedTorque, JointComputedTorqueConfig
from drake_hfp.systems.task_ct import TaskComputedTorque, TaskComputedTorqueConfig
from drake_hfp.systems.task_hybrid import TaskHybrid, TaskHybridConfig
from drake_hfp.systems.tool_ct import ToolComputedTorque, ToolComputedTorqueConfig
from drake_hfp.systems.tool_hybrid import AlignmentConfig, ContactLossConfig, ToolHybrid, ToolHybridConfig
from drake_hfp.systems.trajectory_source import (
    Analytic,
    Hold,
    Line,
    Sampled,
    TaskSpaceTrajectorySource,
    TaskTrajectory,
    ThesisCircle,
    TrajectoryError,
)

__all__ = [
    "AlignmentConfig",
    "Analytic",
    "Constant",
    "ContactGroundTruth",
    "ContactLossConfig",
    "ControllerModel",
    "DampedLeastSquaresConfig",
    "ForceLoopConfig",
    "ForceProfile",
    "ForceProfileSource",
    "ForceTorqueSensor",
    "ForceTorqueSensorConfig",
    "Hold",
    "ImpactDetectionConfig",
    "JointComputedTorque",
    "JointComputedTorqueConfig",
    "Line",
    "ModelErrorConfig",
    "PDGains",
    "Piecewise",
    "Ramp",
    "Sampled",
    "Sine",
    "Sum",
    "TaskComputedTorque",
    "TaskComputedTorqueConfig",
    "TaskHybrid",
    "TaskHybridConfig",
    "TaskSpaceTrajectorySource",
    "TaskTrajectory",
    "ThesisCircle",
    "ToolComputedTorque",
    "ToolComputedTorqueConfig",
    "ToolHybrid",
    "ToolHybridConfig",
    "TorqueController",
    "TrajectoryError",
    "damped_solve",
]
