"""What the five controllers share: a held-torque LeafSystem on the compiled control step.

* :class:`TorqueController` is the LeafSystem skeleton: input
  ``estimated_state``, a 1 kHz periodic discrete update whose state is the
  torque (zero-order hold), the torque clipped to the model's effort limits,
  outputs ``actuation`` and ``torque_clipped``; :class:`PoseReferenceController`
  adds the desired pose inputs of the four task- and tool-space controllers.
* The pieces they are built from have modules of their own: the kinds and the config check
  (:mod:`~drake_hfp.control.config`), the gains and the damped
  inverse (:mod:`~drake_hfp.control.gains`), the robot model
  (:mod:`~drake_hfp.control.model`), the step's parameters
  (:mod:`~drake_hfp.control.params`).

Sign conventions (docs/conventions.md): Drake's equation of motion is
M v̇ + C(q, v) v = τ_g(q) + τ + J_Cᵀ F_C, with F_C the wrench the environment
exerts on the tool (at C, expressed in C, order (f, τ)). The thesis writes it
D q̈ + C + G + Jᵀf = τ (eq. 3.1.1) with G = −τ_g and f = −F_C the wrench of the
tool on the environment. Every control law below is therefore

    τ = D q̈_cmd + C − τ_g − J_Cᵀ F_C   (eqs. 3.2.1, 3.3.4, 3.4.5),

and in a static press the torque holds the force (−J_Cᵀ F_C), never doubles it.

Timing: the plant's discrete step at t_k reads the torque held since t_{k−1},
so a command computed from x(t_k) acts on [t_{k+1}, t_{k+2}): one sample of
delay, as in a real 1 ms servo loop. An initialisation event computes the
first torque from the initial state, so the arm is not dropped at t = 0.
"""

import numpy as np
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from drake_hfp.control import joint_task_step, vectors
from drake_hfp.control.config import (
    validate_config,
)
from drake_hfp.control.gains import (
    CartesianGainsConfig,
)
from drake_hfp.control.hybrid import HybridState
from drake_hfp.control.model import ControllerModel
from drake_hfp.control.params import base_params, set_gains, set_posture_task
from drake_hfp.control.vectors import U
from drake_hfp.kernel.model import make_data

__all__ = ["TorqueController", "PoseReferenceController", "CONTROL_PERIOD", "declare_mode_ports", "STATE", "JOINTS"]

CONTROL_PERIOD = 1e-3
HYBRID_STATE_SIZE = HybridState.SIZE

#: The null-space posture task's (Kp 1/s², Kv 1/s) of a redundant arm: ω = 5 rad/s, ζ = 1, a quarter of
#: the task's 20 rad/s, so the posture settles slower than the tool and never fights it (docs/arms.md).
POSTURE_GAINS = (25.0, 10.0)

#: Port sizes in ``INPUTS`` that depend on the arm: its state (2n) and one entry per joint (n).
STATE, JOINTS = "2n", "n"

#: The field of the step's input vector (``vectors.INPUTS``) each input port is read into.
PORT_FIELDS = {
    "estimated_state": vectors.INPUTS["QV"],
    "y_des": vectors.INPUTS["REF"],
    "ydot_des": vectors.INPUTS["REF_DOT"],
    "yddot_des": vectors.INPUTS["REF_DDOT"],
    "q_des": vectors.INPUTS["REF"],
    "qdot_des": vectors.INPUTS["REF_DOT"],
    "qddot_des": vectors.INPUTS["REF_DDOT"],
    "wrench_C": vectors.INPUTS["WRENCH"],
    "f_des": vectors.INPUTS["F_DES"],
    "f_des_dot": vectors.INPUTS["F_DES_DOT"],
}


class TorqueController(LeafSystem):
    """A controller LeafSystem: a 1 kHz update of held torque on the compiled control step.

    Each update reads the input ports (``INPUTS``, in the step's input layout ``vectors.INPUTS``)
    into one preallocated input vector, calls the step once (kinematics, dynamics and the law,
    compiled) and writes the held torque. ``extra_state_size`` declares a vector of extra discrete
    state (the hybrids' HybridState), read with :meth:`_extra`. ``wrench_port``: an optional input
    ``wrench_C`` (6) after ``INPUTS``, fed forward when connected (the tool computed torque's Jᵀf).

    Input ports:
        estimated_state: (2n,) q (rad) then q̇ (rad/s) of the arm's n joints, base to flange (and
            the subclass's, ``INPUTS``, each read into its field of the step's input vector).
    Output ports:
        actuation: (n,) joint torques, N·m, clipped to the model's effort
            limits, held between updates.
        torque_clipped: (1,) 1.0 if the last update clipped any joint, else 0.0.
    """

    INPUTS: tuple = (("estimated_state", STATE),)
    STEP = None  # the subclass's compiled step (joint_task_step.joint_step, task_step or tool_step)

    def __init__(
        self,
        model: ControllerModel,
        step,
        params: np.ndarray,
        *,
        period: float = CONTROL_PERIOD,
        extra_state_size: int = 0,
        extra_state_initial: np.ndarray | None = None,
        wrench_port: bool = False,
        singular_error=None,
        declare=None,
    ):
        LeafSystem.__init__(self)
        if not period > 0:
            raise ValueError(f"control period must be > 0 s; got {period}")
        self._model, self.period, self._step, self._params = model, period, step, params
        if model.num_joints > 6:  # a redundant arm: the null-space posture task (docs/arms.md)
            set_posture_task(params, model.q_nominal, *POSTURE_GAINS)
        self._declare_inputs(wrench_port)
        self._tau_index = self.DeclareDiscreteState(model.num_joints)
        self._clip_index = self.DeclareDiscreteState(1)
        self._extra_index = None
        self._extra_initial = None
        self._mirror = None  # (group, entry): one extra-state entry also held as a group of its own
        if extra_state_size:
            initial = np.zeros(extra_state_size) if extra_state_initial is None else extra_state_initial
            self._extra_initial = np.array(initial, dtype=float)
            self._extra_index = self.DeclareDiscreteState(BasicVector(initial))
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0, update=self._on_periodic)
        self.DeclareInitializationDiscreteUpdateEvent(update=self._on_initialize)
        self.DeclareStateOutputPort("actuation", self._tau_index)
        self.DeclareStateOutputPort("torque_clipped", self._clip_index)
        if declare is not None:  # more output ports (the hybrids' mode and t_switch)
            declare(self)
        # The step's arrays, allocated once: its own kernel workspace, inputs, work buffer.
        self._kernel_data = make_data(model.kernel_model)
        self._u = np.zeros(vectors.U_SIZE)
        self._work = np.zeros(vectors.WORK_SIZE)
        self._x_none = np.zeros(HYBRID_STATE_SIZE)
        self._singular_error = singular_error

    def _declare_inputs(self, wrench_port: bool) -> None:
        """The input ports of ``INPUTS`` (and ``wrench_C``), each with its slice of the step's input vector."""
        self._reads = []  # (the port's Eval, its slice of self._u) in the order of INPUTS
        n = self._model.num_joints
        for name, size in self.INPUTS:
            size = {STATE: 2 * n, JOINTS: n}.get(size, size)
            start = PORT_FIELDS[name].start
            port = self.DeclareVectorInputPort(name, size)
            self._reads.append((port.Eval, slice(start, start + size)))
        self._wrench = self.DeclareVectorInputPort("wrench_C", 6) if wrench_port else None

    @property
    def model(self) -> ControllerModel:
        return self._model

    def declare_state_output(self, name: str, entry: int) -> None:
        """An output port ``name`` (1) holding entry ``entry`` of the extra state, as a state output port.

        The entry is copied into a discrete group of its own at every update, so a C++ logger reads it
        without a call into Python (the hybrids' ``mode``, logged every step). One per controller.
        """
        if self._extra_index is None or self._mirror is not None:
            raise ValueError("declare_state_output: needs extra state, and is declared once")
        group = self.DeclareDiscreteState(BasicVector([self._extra_initial[entry]]))
        self.DeclareStateOutputPort(name, group)
        self._mirror = (group, entry)

    def _extra(self, state) -> np.ndarray:
        """The extra discrete state vector (a writable view) of a DiscreteValues or Context."""
        if isinstance(state, DiscreteValues):
            return state.get_mutable_value(self._extra_index)
        return state.get_discrete_state(self._extra_index).get_value()

    def _on_initialize(self, context: Context, discrete_state: DiscreteValues) -> None:
        self._update(context, discrete_state, 0.0)

    def _on_periodic(self, context: Context, discrete_state: DiscreteValues) -> None:
        self._update(context, discrete_state, self.period)

    def _read_inputs(self, context: Context) -> np.ndarray:
        """The step's input vector: every input port's value in its slice, and the time.

        One ``InputPort.Eval`` per port, its bound method kept from the declaration: ≈ 1 µs a port once the
        upstream values are computed (docs/performance.md), the cheapest of the reads pydrake offers.
        """
        u = self._u
        for evaluate, part in self._reads:
            u[part] = evaluate(context)
        u[U.T] = context.get_time()
        if self._wrench is not None:
            connected = self._wrench.HasValue(context)
            u[U.HAS_WRENCH] = 1.0 if connected else 0.0
            if connected:
                u[U.WRENCH] = self._wrench.Eval(context)
        return u

    def _update(self, context: Context, discrete_state: DiscreteValues, dt: float) -> None:
        u = self._read_inputs(context)
        u[U.DT] = dt
        x = discrete_state.get_mutable_value(self._extra_index) if self._extra_index is not None else self._x_none
        tau = discrete_state.get_mutable_value(self._tau_index)
        status = self._step(self._model.kernel_model, self._kernel_data, self._params, u, x, self._work, tau)
        if status == joint_task_step.STEP_SINGULAR:
            raise self._singular_error(self)
        discrete_state.get_mutable_value(self._clip_index)[0] = status
        if self._mirror is not None:
            group, entry = self._mirror
            discrete_state.get_mutable_value(group)[0] = x[entry]


class PoseReferenceController(TorqueController):
    """A :class:`TorqueController` following a desired task-frame pose.

    Holds the task and tool computed-torque controllers' :class:`CartesianGainsConfig`; a subclass
    names its config type in ``CONFIG`` (the default when none is given) and its step in ``STEP``.

    Input ports (besides ``estimated_state``):
        y_des: (6,) desired tool pose (x, y, z, O, A, T) in T, m and rad.
        ydot_des: (6,) its rate, m/s and rad/s.
        yddot_des: (6,) its second derivative, m/s² and rad/s².
    """

    CONFIG = CartesianGainsConfig
    SINGULAR_ERROR = None  # f(controller) -> Exception, when the step can report a singular configuration
    WRENCH_PORT = False  # an optional wrench_C input after INPUTS (fed forward when connected)
    INPUTS = (("estimated_state", STATE), ("y_des", 6), ("ydot_des", 6), ("yddot_des", 6))

    def __init__(
        self, model: ControllerModel, config: CartesianGainsConfig | None = None, *, period: float = CONTROL_PERIOD
    ):
        self._build(model, config, period)

    def _build(self, model: ControllerModel, config, period: float, params: np.ndarray | None = None, **extra) -> None:
        """The constructor's work; the hybrids call it with their parameters, output ports and state."""
        config = config or self.CONFIG()
        validate_config(config)
        params = base_params(model.effort_limits) if params is None else params
        set_gains(params, config.gains, config.dls, size_scale=model.size_scale)
        TorqueController.__init__(
            self,
            model,
            type(self).STEP,
            params,
            period=period,
            wrench_port=self.WRENCH_PORT,
            singular_error=type(self).SINGULAR_ERROR,
            **extra,
        )
        self.config = config


def declare_mode_ports(controller) -> None:
    """The output ports ``mode`` (1: 0 free, 1 contact, 2 contact lost) and ``t_switch`` (1: t_sw in s, NaN
    before the impact), from the held HybridState of a controller (its extra state).

    ``mode``, which a logger reads every step, is a state output port (the controller copies it at each update:
    no call into Python); ``t_switch``, read only on demand, is computed from the HybridState.
    """
    controller.declare_state_output("mode", HybridState.MODE)

    def calc_t_switch(context, output):
        output.SetAtIndex(0, controller._extra(context)[HybridState.T_SWITCH])

    controller.DeclareVectorOutputPort("t_switch", 1, calc_t_switch, {controller.all_state_ticket()})
