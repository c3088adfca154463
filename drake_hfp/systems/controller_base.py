"""What the five controllers share: their own robot model and a held-torque loop.

* :class:`ControllerModel` owns a robot-only plant and context (never the
  simulation's, never any surface) and evaluates, once per control step, the
  dynamics terms (D, C q̇, G) and the tool kinematics (pose, Jacobian, J̇q̇) the
  control laws need, with the compiled kernel :mod:`drake_hfp.kernel` built
  from that plant (tests/test_kernel.py checks it against the plant's queries).
* :func:`damped_solve` is the singularity-robust inverse of thesis §3.3
  (eqs. 3.3.4–3.3.6 with J* a damped least-squares inverse).
* :class:`TorqueController` is the LeafSystem skeleton: input
  ``estimated_state``, a 1 kHz periodic discrete update whose state is the
  torque (zero-order hold), the torque clipped to the model's effort limits,
  outputs ``actuation`` and ``torque_clipped``.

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

import dataclasses
import inspect
import math

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from drake_hfp import kernel
from drake_hfp.systems import control_step
from drake_hfp.systems.hybrid_common import HybridState
from drake_hfp.frames import cross3
from drake_hfp.robot import NUM_JOINTS, Puma560, make_robot_plant

__all__ = [
    "ControllerKind",
    "JOINT_CT",
    "TASK_CT",
    "TOOL_CT",
    "TASK_HYBRID",
    "TOOL_HYBRID",
    "validate_config",
    "check_gain_vector",
    "PDGains",
    "DampedLeastSquaresConfig",
    "damped_solve",
    "CartesianGainsConfig",
    "ModelErrorConfig",
    "ControllerModel",
    "ToolKinematics",
    "TorqueController",
    "PoseReferenceController",
]

CONTROL_PERIOD = 1e-3
HYBRID_STATE_SIZE = HybridState.SIZE


@dataclasses.dataclass(frozen=True)
class ControllerKind:
    """What a controller config configures, declared by each config class as ``KIND`` (never guessed from its fields).

    The five kinds are the constants below (:data:`TOOL_HYBRID`, ...).
    """

    # The space the control law is written in: "joint", "task" or "tool".
    space: str
    # True for the hybrid force/position controllers (force loop, impact switch, wrench and f_des inputs).
    hybrid: bool = False


JOINT_CT = ControllerKind("joint")
TASK_CT = ControllerKind("task")
TOOL_CT = ControllerKind("tool")
TASK_HYBRID = ControllerKind("task", hybrid=True)  # pushes along a fixed task direction (push_direction)
TOOL_HYBRID = ControllerKind("tool", hybrid=True)  # pushes along its tool-frame force axis


def validate_config(config, path: str = "") -> None:
    """Calls ``validate()`` on a config dataclass and every nested one.

    YAML loading sets fields after construction, so ``__post_init__`` alone
    does not see loaded values; call this after loading. A ValueError is
    re-raised with the dotted field path of the config in front, e.g.
    ``controller.force: kpf must be >= 0; got -1``.
    """
    for field in dataclasses.fields(config):
        value = getattr(config, field.name)
        if dataclasses.is_dataclass(value):
            validate_config(value, f"{path}{field.name}.")
        elif isinstance(value, list):
            for i, item in enumerate(value):
                if dataclasses.is_dataclass(item):
                    validate_config(item, f"{path}{field.name}[{i}].")
    if _has_plain_validate(config):
        try:
            config.validate()
        except ValueError as error:
            raise ValueError(f"{path.rstrip('.')}: {error}" if path else str(error)) from None


def _has_plain_validate(config) -> bool:
    """True when ``config.validate()`` can be called without arguments."""
    method = getattr(config, "validate", None)
    if method is None:
        return False
    params = inspect.signature(method).parameters.values()
    return all(p.default is not inspect.Parameter.empty or p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
               for p in params)


def check_gain_vector(name: str, values, size: int = 6) -> np.ndarray:
    """A gain vector as an array, or a ValueError naming the field."""
    array = np.asarray(values, dtype=float)
    if array.shape != (size,):
        raise ValueError(f"{name} needs {size} entries; got {len(np.atleast_1d(array))}")
    if np.any(array < 0) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} entries must be finite and >= 0; got {list(array)}")
    return array


@dataclasses.dataclass
class PDGains:
    """Diagonal PD gains of an error e'' + Kv e' + Kp e = 0 loop (eqs. 3.2.4, 3.3.9, 3.4.9).

    Order: joints 1–6 for joint space; (x, y, z, rx, ry, rz) — or (x, y, z,
    O, A, T) for the task controller — in Cartesian spaces. Defaults give
    ω_n = 20 rad/s, ζ = 1 (settling ≈ 0.3 s) on every axis.
    """

    # Position gains Kp (1/s²), >= 0.
    kp: list[float] = dataclasses.field(default_factory=lambda: [400.0] * 6)
    # Velocity gains Kv (1/s), >= 0.
    kv: list[float] = dataclasses.field(default_factory=lambda: [40.0] * 6)

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when a gain is out of range."""
        check_gain_vector("kp", self.kp)
        check_gain_vector("kv", self.kv)

    @property
    def kp_array(self) -> np.ndarray:
        return check_gain_vector("kp", self.kp)

    @property
    def kv_array(self) -> np.ndarray:
        return check_gain_vector("kv", self.kv)


@dataclasses.dataclass
class DampedLeastSquaresConfig:
    """Singularity-robust inverse of a square Jacobian (thesis §3.3, refs. [63]–[65]).

    Damping is switched in when the manipulability w = |det J| falls below
    ``manipulability_threshold`` (Nakamura & Hanafusa 1986):
    λ² = max_damping² (1 − w/w₀)², and x = Jᵀ (J Jᵀ + λ² I)⁻¹ b. Above the
    threshold the exact solve J x = b is used. For the PUMA's tool Jacobian
    (translational rows in m) w ≈ 0.1 m³ at the nominal posture and
    w ≈ 0.11·|sin q5| near the wrist singularity, so the default threshold
    0.01 m³ switches damping in about 5° from q5 = 0. The task controller's
    OAT Jacobian J0 = diag(I, Φ⁻¹)·J has |det J0| = |det J| / |cos A|
    (det Φ = −cos A), the same near A = 0 and larger towards the OAT
    singularity A = ±π/2, where the task controllers stop anyway.
    """

    # Manipulability |det J| below which damping is switched in (> 0).
    manipulability_threshold: float = 0.01
    # Damping factor λ reached at w = 0 (>= 0; units of J's singular values).
    max_damping: float = 0.04

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when a value is out of range."""
        if not self.manipulability_threshold > 0:
            raise ValueError(f"manipulability_threshold must be > 0; got {self.manipulability_threshold}")
        if not self.max_damping >= 0:
            raise ValueError(f"max_damping must be >= 0; got {self.max_damping}")


def damped_solve(J: np.ndarray, b: np.ndarray, config: DampedLeastSquaresConfig) -> tuple[np.ndarray, float]:
    """Solves J x = b, damped near singular J (eqs. 3.3.4–3.3.6; :func:`control_step.damped_solve_into`).

    Returns:
        (x, λ²): the solution and the damping used (0 for the exact solve).
    """
    J = np.ascontiguousarray(J, dtype=float)
    n = J.shape[0]
    x = np.empty(n)
    lam2 = control_step.damped_solve_into(J, np.ascontiguousarray(b, dtype=float), config.manipulability_threshold,
                                          config.max_damping, x, np.empty((n, n)), np.empty((n, n)), np.empty(n))
    return x, lam2


@dataclasses.dataclass
class CartesianGainsConfig:
    """PD gains and the damped inverse of a Cartesian computed-torque law.

    The task and tool computed-torque configs are this pair; their own
    docstrings give the order of the six axes.
    """

    # PD gains on the six-axis pose error (eqs. 3.3.6, 3.4.6).
    gains: PDGains = dataclasses.field(default_factory=PDGains)
    # Singularity-robust inverse of the Cartesian Jacobian (eqs. 3.3.4–3.3.6).
    dls: DampedLeastSquaresConfig = dataclasses.field(default_factory=DampedLeastSquaresConfig)


@dataclasses.dataclass
class ModelErrorConfig:
    """Deliberate error of the controller's robot model (robustness studies; the plant is untouched).

    Each link's mass is multiplied by its factor with the centre of mass and
    the unit inertia (inertia per kg) kept, so the link's whole spatial inertia
    scales; ``tool_mass_scale`` does the same to the tool body (ball included).
    All factors 1 (the default) is the exact model.
    """

    # Factors of the masses of link1 ... link6 (> 0).
    link_mass_scale: list[float] = dataclasses.field(default_factory=lambda: [1.0] * 6)
    # Factor of the tool's mass (> 0).
    tool_mass_scale: float = 1.0

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when a factor is out of range."""
        scales = np.asarray(self.link_mass_scale, dtype=float)
        if scales.shape != (NUM_JOINTS,) or not np.all(scales > 0) or not np.all(np.isfinite(scales)):
            raise ValueError(f"link_mass_scale needs {NUM_JOINTS} finite factors > 0; got {self.link_mass_scale}")
        if not (self.tool_mass_scale > 0 and math.isfinite(self.tool_mass_scale)):
            raise ValueError(f"tool_mass_scale must be > 0; got {self.tool_mass_scale}")

    def scales(self) -> dict[str, float]:
        """Body name → mass factor, for the bodies whose factor is not 1."""
        named = {f"link{i + 1}": float(s) for i, s in enumerate(self.link_mass_scale)}
        named["tool"] = float(self.tool_mass_scale)
        return {name: s for name, s in named.items() if s != 1.0}


def _scale_body_masses(plant, context, instance, scales: dict[str, float]) -> None:
    """Multiplies bodies' spatial inertias (mass, same CoM and unit inertia) in a context."""
    for name, factor in scales.items():
        body = plant.GetBodyByName(name, instance)
        M = body.CalcSpatialInertiaInBodyFrame(context)
        body.SetSpatialInertiaInBodyFrame(context, SpatialInertia(
            M.get_mass() * factor, M.get_com(), M.get_unit_inertia()))


class ToolKinematics:
    """Kinematics of the tool frame C at one step, expressed in C (tool-space controllers).

    Attributes:
        p_TC: (3,) position of C in T, m.
        R_TC: (3, 3) orientation of C in T.
        J_C: (6, 6) tool Jacobian 𝔍 = λ J, λ = diag(R_TCᵀ, R_TCᵀ): rows (v; ω) of
            the twist of C in T expressed in C (App. B eq. B.5).
        V_C: (6,) ḣ = 𝔍 q̇ (eq. 3.4.2); ``omega_C`` is its rotational part.
        Jdotv_C: (6,) 𝔍̇ q̇ = λ J̇ q̇ + λ̇ J q̇ (eq. B.6). λ̇ = diag(−R_TCᵀ[ω]×, −R_TCᵀ[ω]×)
            gives λ̇ J q̇ = (−R_TCᵀ(ω × v), 0) = (−ω_C × v_C, 0), and λ J̇ q̇ is
            Drake's bias acceleration expressed in C.
    """

    __slots__ = ("p_TC", "R_TC", "J_C", "V_C", "omega_C", "Jdotv_C")

    def __init__(self, p_TC, R_TC, J_C, Abias_C, v):
        self.p_TC, self.R_TC, self.J_C = p_TC, R_TC, J_C
        self.V_C = J_C @ v
        self.omega_C = self.V_C[3:]
        self.Jdotv_C = Abias_C
        Abias_C[:3] -= cross3(self.omega_C, self.V_C[:3])


class ControllerModel:
    """A controller's own robot model (robot-only plant and context).

    Built from the robot model file and the task-frame placement only: it has no
    access to the simulation's plant or to any surface (docs/surfaces.md). The
    per-step terms come from the compiled kernel (:mod:`drake_hfp.kernel`),
    whose constant model is read from this plant and context at construction
    (mass errors included): the plant stays the single source of truth.

    Args:
        X_ST: task frame placement relative to the shoulder (as in
            :func:`drake_hfp.robot.add_puma560`).
        model_error: deliberate mass errors of the model (default: exact).
    """

    def __init__(self, X_ST: RigidTransform | None = None, model_error: ModelErrorConfig | None = None):
        self.robot: Puma560 = make_robot_plant(X_ST=X_ST)
        self.plant = self.robot.plant
        self._context = self.plant.CreateDefaultContext()
        if model_error is not None:
            _scale_body_masses(self.plant, self._context, self.robot.instance, model_error.scales())
        self.effort_limits = np.array(
            [self.plant.get_joint_actuator(i).effort_limit() for i in self.plant.GetJointActuatorIndices()])
        self.kernel_model = kernel.kernel_model_from_plant(self.plant, self._context, tool_frame=self.robot.tool_tip,
                                                           task_frame=self.robot.task)
        self.kernel_data = kernel.make_data(self.kernel_model)
        self._terms = kernel.data_views(self.kernel_model, self.kernel_data)  # views of the kernel's results
        self._x = self.plant.GetPositionsAndVelocities(self._context)
        self._context_x = self._x.copy()
        self._update()

    @property
    def context(self) -> Context:
        """The plant's context at the last :meth:`set_state` (synchronised when read)."""
        if not np.array_equal(self._x, self._context_x):
            self.plant.SetPositionsAndVelocities(self._context, self._x)
            self._context_x[:] = self._x
        return self._context

    def set_state(self, x: np.ndarray) -> None:
        """Sets (q, q̇) and evaluates the kinematics at it, only when it changed."""
        x = np.asarray(x, dtype=float)
        if x.tobytes() != self._x.tobytes():  # a tenth of np.array_equal's cost
            self._x[:] = x
            self._update()

    def _update(self) -> None:
        kernel.update_tool_kinematics(self.kernel_model, self.kernel_data, self._x[:NUM_JOINTS],
                                      self._x[NUM_JOINTS:])

    def mass_matrix(self) -> np.ndarray:
        """D(q), rotor inertia included (eq. 3.1.1)."""
        return kernel.mass_matrix(self.kernel_model, self.kernel_data).copy()

    def bias_term(self) -> np.ndarray:
        """C(q, q̇) q̇ (Coriolis and centripetal terms of eq. 3.1.1)."""
        return kernel.bias_term(self.kernel_model, self.kernel_data).copy()

    def gravity_forces(self) -> np.ndarray:
        """τ_g(q) = −G(q): generalised forces of gravity."""
        return kernel.gravity_forces(self.kernel_model, self.kernel_data).copy()

    def tool_kinematics(self) -> ToolKinematics:
        """Pose of C in T; Jacobian, twist and 𝔍̇q̇ expressed in C."""
        k = self._terms
        return ToolKinematics(k.p_TC.copy(), k.R_TC.copy(), k.J_C.copy(), k.Jdotv_C.copy(), self._x[NUM_JOINTS:])

    def torque(self, qddot: np.ndarray, wrench: np.ndarray | None = None,
               J: np.ndarray | None = None) -> np.ndarray:
        """τ = D q̈ + C − τ_g − Jᵀ F (eqs. 3.2.1, 3.3.4, 3.4.5; see module docstring).

        F is the sensed environment wrench on the tool at C, (f, τ), expressed
        in the frame J's rows are expressed in (J_C with F_C, or J_T with F_T).

        D q̈ + C − τ_g comes from one recursive Newton–Euler pass (gravity and
        joint damping as the applied forces, reflected rotor inertia included),
        cheaper than forming D.
        """
        qddot = np.ascontiguousarray(qddot, dtype=float)
        tau = kernel.inverse_dynamics(self.kernel_model, self.kernel_data, qddot, True).copy()
        if wrench is not None:
            tau -= J.T @ wrench
        return tau


class TorqueController(LeafSystem):
    """A controller LeafSystem: a 1 kHz update of held torque on the compiled control step.

    Each update reads the input ports (``INPUTS``, in the step's input layout ``control_step.U_*``)
    into one preallocated input vector, calls the step once (kinematics, dynamics and the law,
    compiled) and writes the held torque. ``extra_state_size`` declares a vector of extra discrete
    state (the hybrids' HybridState), read with :meth:`_extra`. ``wrench_port``: an optional input
    ``wrench_C`` (6) after ``INPUTS``, fed forward when connected (the tool computed torque's Jᵀf).

    Input ports:
        estimated_state: (12,) q (rad) then q̇ (rad/s), joints 1–6 (and the subclass's, ``INPUTS``).
    Output ports:
        actuation: (6,) joint torques, N·m, clipped to the model's effort
            limits, held between updates.
        torque_clipped: (1,) 1.0 if the last update clipped any joint, else 0.0.
    """

    INPUTS: tuple = (("estimated_state", 2 * NUM_JOINTS),)
    STEP = None  # the subclass's compiled step (control_step.joint_step, task_step or tool_step)

    def __init__(self, model: ControllerModel, step, params: np.ndarray, *, period: float = CONTROL_PERIOD,
                 extra_state_size: int = 0, extra_state_initial: np.ndarray | None = None,
                 wrench_port: bool = False, singular_error=None, declare=None):
        LeafSystem.__init__(self)
        if not period > 0:
            raise ValueError(f"control period must be > 0 s; got {period}")
        self._model, self.period, self._step, self._params = model, period, step, params
        self._declare_inputs(wrench_port)
        self._tau_index = self.DeclareDiscreteState(NUM_JOINTS)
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
        self._kernel_data = kernel.make_data(model.kernel_model)
        self._u = np.zeros(control_step.U_SIZE)
        self._work = np.zeros(control_step.WORK_SIZE)
        self._x_none = np.zeros(HYBRID_STATE_SIZE)
        self._singular_error = singular_error

    def _declare_inputs(self, wrench_port: bool) -> None:
        """The input ports of ``INPUTS`` (and ``wrench_C``), each with its slice of the step's input vector."""
        self._reads = []  # (the port's Eval, its slice of self._u) in the order of INPUTS
        offset = 0
        for name, size in self.INPUTS:
            port = self.DeclareVectorInputPort(name, size)
            self._reads.append((port.Eval, slice(offset, offset + size)))
            offset += size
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
        u[control_step.U_T] = context.get_time()
        if self._wrench is not None:
            connected = self._wrench.HasValue(context)
            u[control_step.U_HAS_WRENCH] = 1.0 if connected else 0.0
            if connected:
                u[control_step.U_WRENCH:control_step.U_WRENCH + 6] = self._wrench.Eval(context)
        return u

    def _update(self, context: Context, discrete_state: DiscreteValues, dt: float) -> None:
        u = self._read_inputs(context)
        u[control_step.U_DT] = dt
        x = discrete_state.get_mutable_value(self._extra_index) if self._extra_index is not None else self._x_none
        tau = discrete_state.get_mutable_value(self._tau_index)
        status = self._step(self._model.kernel_model, self._kernel_data, self._params, u, x, self._work, tau)
        if status == control_step.STEP_SINGULAR:
            raise self._singular_error(self)
        discrete_state.get_mutable_value(self._clip_index)[0] = status
        if self._mirror is not None:
            group, entry = self._mirror
            discrete_state.get_mutable_value(group)[0] = x[entry]


def base_params(effort_limits: np.ndarray) -> np.ndarray:
    """The parameter vector of a control step with the effort limits set (``control_step.P_*`` slots)."""
    p = np.zeros(control_step.P_SIZE)
    p[control_step.P_EFFORT:control_step.P_EFFORT + NUM_JOINTS] = effort_limits
    return p


def set_gains(p: np.ndarray, gains: PDGains, dls: DampedLeastSquaresConfig | None = None) -> None:
    """The PD gains (eqs. 3.2.4, 3.3.9, 3.4.9) and the damped inverse's parameters into a step's parameters."""
    cs = control_step
    p[cs.P_KP:cs.P_KP + 6], p[cs.P_KV:cs.P_KV + 6] = gains.kp_array, gains.kv_array
    if dls is not None:
        p[cs.P_DLS_W0], p[cs.P_DLS_LMAX] = dls.manipulability_threshold, dls.max_damping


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
    WRENCH_PORT = False    # an optional wrench_C input after INPUTS (fed forward when connected)
    INPUTS = (("estimated_state", 2 * NUM_JOINTS), ("y_des", 6), ("ydot_des", 6), ("yddot_des", 6))

    def __init__(self, model: ControllerModel, config: CartesianGainsConfig | None = None, *,
                 period: float = CONTROL_PERIOD):
        self._build(model, config, period)

    def _build(self, model: ControllerModel, config, period: float, params: np.ndarray | None = None,
               **extra) -> None:
        """The constructor's work; the hybrids call it with their parameters, output ports and state."""
        config = config or self.CONFIG()
        validate_config(config)
        params = base_params(model.effort_limits) if params is None else params
        set_gains(params, config.gains, config.dls)
        TorqueController.__init__(self, model, type(self).STEP, params, period=period, wrench_port=self.WRENCH_PORT,
                                  singular_error=type(self).SINGULAR_ERROR, **extra)
        self.config = config
