"""Hybrid force/position control in the task space (thesis §4.2) — the baseline."""

import dataclasses
import typing

import numpy as np

from drake_hfp.control.config import TASK_HYBRID, ControllerKind, validate_config
from drake_hfp.control.hybrid_config import HYBRID_INPUTS, HYBRID_STATE, ForceLoopConfig, ImpactDetectionConfig
from drake_hfp.control.model import ControllerModel
from drake_hfp.control.params import base_params, hybrid_params
from drake_hfp.control.vectors import P
from drake_hfp.systems.controllers.base import CONTROL_PERIOD, declare_mode_ports
from drake_hfp.systems.controllers.task_ct import TaskComputedTorque, TaskComputedTorqueConfig

__all__ = ["TaskHybridConfig", "TaskHybrid"]


@dataclasses.dataclass
class TaskHybridConfig:
    """Gains, selection and thresholds of :class:`TaskHybrid`."""

    KIND: typing.ClassVar[ControllerKind] = TASK_HYBRID

    # Position loops on (x, y, z, O, A, T) and the damped inverse of J0.
    position: TaskComputedTorqueConfig = dataclasses.field(default_factory=TaskComputedTorqueConfig)
    # Force-controlled task axes among x, y, z (the selection matrix S; 1 = force).
    selection: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 1.0])
    # Direction (in T) in which the tool pushes with f_des; unit vector.
    push_direction: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, -1.0])
    # Force PID along each selected axis after the switch.
    force: ForceLoopConfig = dataclasses.field(default_factory=ForceLoopConfig)
    # Impact detection (switch to force control).
    impact: ImpactDetectionConfig = dataclasses.field(default_factory=ImpactDetectionConfig)

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when a value is out of range."""
        s = np.asarray(self.selection, dtype=float)
        if s.shape != (3,) or not np.all((s == 0) | (s == 1)) or not s.any():
            raise ValueError(f"selection needs 3 entries of 0 or 1 (x, y, z), at least one 1; got {self.selection}")
        d = np.asarray(self.push_direction, dtype=float)
        if d.shape != (3,) or abs(np.linalg.norm(d) - 1) > 1e-9:
            raise ValueError(f"push_direction must be a unit 3-vector; got {self.push_direction}")


class TaskHybrid(TaskComputedTorque):
    """Task-space hybrid controller (§4.2, eqs. 4.2.1–4.2.7).

    Linearised and decoupled in task coordinates (ÿ = ν, eq. 4.2.1). Before the
    impact all six axes are under the PD position law (4.2.2–4.2.3). After the
    switch the selected task axes (S, default z) are under explicit force PID
    on the push along them (4.2.7, with the velocity damping of
    :class:`ForceLoopConfig`), the others stay under position control (4.2.6).
    The desired push vector is f_des · ``push_direction`` in T. The force is
    controlled only along fixed task axes: on a surface not aligned with them
    the thesis's criticism applies (and the ``parabola_task_hybrid`` scenario
    shows it). The switch happens once; there is no contact-loss handling.

    Input ports:
        estimated_state: (12,) q, q̇ (rad, rad/s).
        y_des, ydot_des, yddot_des: (6,) desired pose in T and derivatives.
        wrench_C: (6,) sensed wrench of the environment on the tool at C,
            expressed in C, (f, τ), N and N·m.
        f_des: (1,) desired push magnitude, N (>= 0).
        f_des_dot: (1,) its rate, N/s.
    Output ports:
        actuation: (n,) joint torques of the arm's n joints, N·m (held, clipped to effort limits).
        torque_clipped: (1,) 1 when the last update clipped.
        mode: (1,) 0 free motion, 1 contact (force control on the selected axes).
        t_switch: (1,) time of the impact switch, s (NaN before it).
    """

    INPUTS = TaskComputedTorque.INPUTS + HYBRID_INPUTS

    def __init__(
        self, model: ControllerModel, config: TaskHybridConfig | None = None, *, period: float = CONTROL_PERIOD
    ):
        config = config or TaskHybridConfig()
        validate_config(config)
        params = hybrid_params(base_params(model.effort_limits), config)
        params[P.SELECT] = np.asarray(config.selection, dtype=float)
        params[P.PUSH] = np.asarray(config.push_direction, dtype=float)
        self._build(model, config.position, period, params=params, declare=declare_mode_ports, **HYBRID_STATE)
        self.hybrid_config = config
