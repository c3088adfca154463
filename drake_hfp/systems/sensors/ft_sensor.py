"""A wrist six-axis force/torque sensor (JR3-like) read from the plant's weld reaction.

The robot model welds the sensor body to the flange with the joint
``ft_sensor_weld``; everything on the child side of that weld (the sensor body
itself and the tool welded to it) is "beyond" the weld. The plant reports the
reaction force of every joint on its *child* body; this system turns the one of
the sensor weld into what a real wrist sensor reports, sampled at the control
rate.

Drake's reaction-force port (``MultibodyPlant.get_reaction_forces_output_port()``)
holds, for each joint J, the spatial force ``F_CJc_Jc``: the force the joint
puts on its child body C, applied at the origin of the joint's child frame Jc
(``Joint.frame_on_child()``) and expressed in Jc. For ``ft_sensor_weld`` the
child body is ``ft_sensor_body`` and Jc is the frame ``ft_sensor_weld_child``
that the SDFormat parser creates from the joint's ``<pose relative_to=
"ft_sensor">``, i.e. it coincides with the measuring frame S (the system uses
the exact pose X_SJc from the plant anyway). It is the flange's push on the
sensor body; the wrench the tool side puts on the flange through the sensor is
its negative.

Sign (docs/conventions.md): in a static press with gravity compensation the reported
force is the force the environment exerts on the tool; pressing the tool along
its own +z on a surface gives f_z < 0.
"""

import collections
import copy
import dataclasses
import math

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, Context, Diagram, DiagramBuilder, DiscreteValues, LeafSystem
from pydrake.systems.primitives import Adder, AffineSystem, Demultiplexer, Multiplexer, Saturation

from drake_hfp.robots.arm import Arm, bodies_beyond

__all__ = ["ForceTorqueSensorConfig", "ForceTorqueSensor"]

_NOISE_BLOCK_ROWS = 4096
_NOISE_CACHE_BLOCKS = 4


def _six_zeros() -> list[float]:
    return [0.0] * 6


@dataclasses.dataclass
class ForceTorqueSensorConfig:
    """Parameters of :class:`ForceTorqueSensor`; the defaults make the sensor ideal.

    Six-vectors are in the sensor frame S, ordered (f, τ) = (fx, fy, fz, τx,
    τy, τz), in N and N·m. Loaded from YAML with
    ``pydrake.common.yaml.yaml_load_typed``; that loader fills the fields of a
    default instance, so call :meth:`validate` after loading (the sensor's
    constructor does).
    """

    # Sampling period of the sensor and of its held outputs, s (> 0).
    period: float = 1e-3

    # When True, subtract (in software, after the filter) the static weight
    # wrench of everything beyond the sensor weld (sensor body + tool) in the
    # current orientation; masses and centres of mass come from the plant.
    gravity_compensation: bool = False

    # Constant offset added to the transducer reading, (f, τ) in S, N and N·m.
    bias: list[float] = dataclasses.field(default_factory=_six_zeros)

    # Standard deviation of the zero-mean Gaussian noise added to each axis of
    # the transducer reading, (f, τ) in S, N and N·m (>= 0; 0 = no noise).
    noise_std: list[float] = dataclasses.field(default_factory=_six_zeros)

    # Seed of the noise (>= 0). Same seed, same samples.
    seed: int = 0

    # Cut-off frequency of the first-order low-pass filter, Hz (>= 0; 0 = no
    # filter). Discretised exactly: y_k = y_{k-1} + α (x_k − y_{k-1}),
    # α = 1 − exp(−2π f_c T).
    cutoff_hz: float = 0.0

    # Transducer range per axis, (f, τ) in S, N and N·m: the reading is clipped
    # to ±saturation[i]; 0 or inf means no limit on that axis.
    saturation: list[float] = dataclasses.field(default_factory=_six_zeros)

    # Fault injection: outlier samples [t, fx, fy, fz, τx, τy, τz] (s, then N
    # and N·m in S) added to the transducer reading of the one sample taken at
    # t (to the nearest period), e.g. a single spike. Empty = none.
    outliers: list[list[float]] = dataclasses.field(default_factory=list)

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Checks every field.

        Raises:
            ValueError: naming the field and what is wrong with it.
        """
        name = type(self).__name__
        _positive_finite(f"{name}.period", self.period, strict=True)
        _positive_finite(f"{name}.cutoff_hz", self.cutoff_hz, strict=False)
        if not isinstance(self.gravity_compensation, (bool, np.bool_)):
            raise ValueError(f"{name}.gravity_compensation must be true or false; got {self.gravity_compensation!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"{name}.seed must be an integer >= 0; got {self.seed!r}")
        bias = _six_vector(f"{name}.bias", self.bias)
        if not np.all(np.isfinite(bias)):
            raise ValueError(f"{name}.bias must be finite; got {list(self.bias)}")
        std = _six_vector(f"{name}.noise_std", self.noise_std)
        if not np.all(np.isfinite(std)) or np.any(std < 0):
            raise ValueError(f"{name}.noise_std must be finite and >= 0 on every axis; got {list(self.noise_std)}")
        for i, row in enumerate(self.outliers):
            if len(row) != 7 or not np.all(np.isfinite(row)) or row[0] < 0:
                raise ValueError(f"{name}.outliers[{i}] must be [t >= 0, fx, fy, fz, tx, ty, tz]; got {row}")
        saturation = _six_vector(f"{name}.saturation", self.saturation)
        if np.any(np.isnan(saturation)) or np.any(saturation < 0):
            raise ValueError(
                f"{name}.saturation must be >= 0 on every axis (0 or inf: no limit); got {list(self.saturation)}"
            )


def _positive_finite(field: str, value, *, strict: bool) -> None:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{field} must be a number; got {value!r}") from None
    if not math.isfinite(x) or (x <= 0 if strict else x < 0):
        raise ValueError(f"{field} must be finite and {'> 0' if strict else '>= 0'}; got {value!r}")


def _six_vector(field: str, value) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{field} must be a list of 6 numbers (fx, fy, fz, tx, ty, tz); got {value!r}") from None
    if v.shape != (6,):
        raise ValueError(f"{field} must have 6 entries (fx, fy, fz, tx, ty, tz); got {value!r}")
    return v


def _skew(p: np.ndarray) -> np.ndarray:
    """The matrix [p]× with [p]× v = p × v."""
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def _joint_ordinal(plant: MultibodyPlant, joint) -> int:
    """The joint's entry in the plant's reaction forces: its place among the plant's joints.

    The port has one entry per joint of the plant; after a ``RemoveJoint`` (a user arm's own
    joint to the world) a joint's index is no longer its place, its ordinal is (Drake 1.51's
    Python has no ``Joint.ordinal()``).
    """
    return [int(i) for i in plant.GetJointIndices()].index(int(joint.index()))


class ForceTorqueSensor(Diagram):
    """A wrist six-axis force/torque sensor, sampled every ``config.period``.

    .. pydrake_system::

        name: ForceTorqueSensor
        input_ports:
        - reaction_forces
        - body_poses
        output_ports:
        - wrench_S
        - wrench_C

    Input ports (abstract, connect them to the simulation plant):

    ===================  =============================================================
    ``reaction_forces``  ``plant.get_reaction_forces_output_port()``: list of
                         SpatialForce F_CJc_Jc, indexed by JointIndex.
    ``body_poses``       ``plant.get_body_poses_output_port()``: list of X_WB by
                         BodyIndex; evaluated at initialisation and, with gravity
                         compensation, at every sample.
    ===================  =============================================================

    Output ports (held discrete state, updated every ``period`` from t = 0):

    ============  ====  ================================  ======  =========================
    name          size  frame                             units   order
    ============  ====  ================================  ======  =========================
    ``wrench_S``  6     at S's origin, expressed in S     N, N·m  (fx, fy, fz, τx, τy, τz)
    ``wrench_C``  6     about C's origin, expressed in C  N, N·m  (fx, fy, fz, τx, τy, τz)
    ============  ====  ================================  ======  =========================

    Meaning and sign: ``wrench_S`` is the wrench the tool side (the tool with
    its contact load, and the sensor body beyond the weld) exerts on the
    sensor at S, expressed in S: the negative of Drake's reaction on the weld's
    child body, shifted from Jc to S. With ``gravity_compensation`` the static
    weight wrench of the bodies beyond the weld is subtracted, so in a static
    press ``wrench_C`` is the force the environment exerts on the tool:
    pressing along tool +z gives f_z < 0 (docs/conventions.md). ``wrench_C`` is the
    same measured wrench moved to the tool frame C (force in C, moment about
    C's origin in C); bias, noise, saturation and filter act in S (the
    transducer axes) and are carried along rigidly.

    Processing per sample k (time t_k = k · period):

    1. true wrench x = −F_CJc_Jc moved to S (includes the weight of the bodies
       beyond the weld and, in motion, their inertial forces);
    2. + bias + noise, noise sample k = noise_std ⊙ z_k with z_k standard
       normals of a counter-based stream: block b = k // 4096 of 4096 × 6
       draws from ``np.random.default_rng([seed, b])``, k = round(t_k / period)
       (a function of the time alone, so contexts are independent and a run
       is repeatable);
    3. saturation: per-axis clip to ±saturation (the transducer range);
    4. low-pass filter y_k = y_{k-1} + α (x_k − y_{k-1}), α = 1 − exp(−2π f_c T),
       y_{-1} = the initial load (no filter: y_k = x_k);
    5. gravity compensation (software): y_k − W_S(R_WS), with R_WS from the
       body poses at t_k;
    6. outputs: ``wrench_S``, and ``wrench_C`` moved from it.

    Structure (Drake C++ wherever Drake has the piece): a small Python system
    (``reader``) reads the two abstract ports — the weld's reaction and, with
    compensation, the child body's pose have no vector form in Drake — and
    adds the noise; a ``Saturation`` clips the reading when a range is set;
    one discrete ``AffineSystem`` (period T) holds the filter and the held
    outputs, with the frame changes Jc → S → C, the bias and the weight
    wrench as constant matrices. The filter runs on the deviation from the
    initial load, which the reader records at initialisation, so the sensor
    starts as one that has been running (the filter holds the initial load, the
    compensated output starts at zero) and an impact detector sees no start-up
    transient.

    Timing (measured with drake 1.51, discrete plant, sampled output ports —
    Drake's default): the plant takes its step x_k -> x_{k+1} in an
    unrestricted update at t_k, which the simulator performs *before* the
    discrete updates at the same time. The sensor's update at t_k therefore
    reads the reaction forces of the step [t_k, t_{k+1}) and the body poses of
    x_{k+1}: the data of time t_k + T. A load applied from t = 0 is seen by
    the very first sample (k = 0), and through the filter (starting at the
    initial load, 0 without gravity) the output of update k is exactly
    (1 − exp(−2π f_c (t_k + T))) times the final value — the continuous
    filter's step response at the time of the data. A controller updated at
    the same instants reads this held output one period later, together with
    plant state x_{k+2}: the sensor data it uses are one period older than
    its q, v.
    """

    def __init__(self, plant: MultibodyPlant, robot: Arm, config: ForceTorqueSensorConfig | None = None):
        """Builds the sensor for ``robot`` inside the simulation ``plant``.

        Args:
            plant: the finalised plant holding the robot; used only here, to
                find the weld, the bodies beyond it (their masses and centres of
                mass) and the fixed poses X_SJc, X_SC.
            robot: the robot's handles in ``plant`` (``ft_sensor`` = S,
                ``tool_tip`` = C, ``ft_sensor_weld``).
            config: the sensor parameters; None gives the ideal sensor.

        Raises:
            ValueError: a bad config value (naming the field), a plant that
                is not finalised, or a sensor load that is not one rigid body
                group beyond the weld.
        """
        super().__init__()
        config = ForceTorqueSensorConfig() if config is None else copy.deepcopy(config)
        config.validate()
        if not plant.is_finalized():
            raise ValueError("ForceTorqueSensor needs a finalised plant (call plant.Finalize() first)")
        if robot.plant is not plant:
            raise ValueError("ForceTorqueSensor: `robot` holds handles of a different plant than `plant`")
        self._config = config
        weld = robot.ft_sensor_weld
        S, C = robot.ft_sensor, robot.tool_tip
        context = plant.CreateDefaultContext()

        bodies = bodies_beyond(plant, weld)
        indices = {body.index() for body in bodies}
        for frame in (S, C):
            if frame.body().index() not in indices:
                raise ValueError(
                    f"frame '{frame.name()}' must be attached to a body beyond the weld "
                    f"'{weld.name()}'; it is on '{frame.body().name()}'"
                )
        self._bodies_beyond_names = tuple(body.name() for body in bodies)

        # Load beyond the weld: total mass and centre of mass Cm in S.
        mass = 0.0
        moment = np.zeros(3)
        for body in bodies:
            m = body.default_mass()
            X_SB = plant.CalcRelativeTransform(context, S, body.body_frame())
            mass += m
            moment += m * (X_SB @ np.asarray(body.default_com(), dtype=float))
        self._mass = mass
        self._p_SCm_S = moment / mass if mass > 0 else np.zeros(3)
        self._g_W = np.array(plant.gravity_field().gravity_vector(), dtype=float)

        # Fixed poses (all frames are on the rigid load, so any context will do).
        X_SJc = plant.CalcRelativeTransform(context, S, weld.frame_on_child())
        self._X_SC = plant.CalcRelativeTransform(context, S, C)
        child = weld.child_body()
        self._R_BS = plant.CalcRelativeTransform(context, child.body_frame(), S).rotation().matrix()
        R_SB = self._R_BS.T
        # g_B (gravity expressed in the child body B) -> weight wrench W_S (f, τ).
        self._G = mass * np.vstack([R_SB, _skew(self._p_SCm_S) @ R_SB])

        parts = _SensorMatrices(X_SJc, self._X_SC, self._G, self._g_W)
        self._noise = _NoiseStream(config)
        builder = DiagramBuilder()
        reader = builder.AddNamedSystem(
            "reader",
            WeldReader(
                plant,
                config,
                parts,
                weld_index=_joint_ordinal(plant, weld),
                child_body_index=int(child.index()),
                noise=self._noise,
            ),
        )
        _add_filter_and_hold(builder, reader, config, parts)
        builder.ExportInput(reader.GetInputPort("reaction_forces"), "reaction_forces")
        builder.ExportInput(reader.GetInputPort("body_poses"), "body_poses")
        builder.BuildInto(self)

    # ----------------------------------------------------------------- API

    @property
    def config(self) -> ForceTorqueSensorConfig:
        """A copy of the (validated) parameters."""
        return copy.deepcopy(self._config)

    @property
    def mass_beyond_sensor(self) -> float:
        """Total mass of the bodies beyond the weld (sensor body + tool), kg."""
        return self._mass

    @property
    def p_SCm_S(self) -> np.ndarray:
        """Centre of mass of the bodies beyond the weld, from S's origin, in S (m)."""
        return self._p_SCm_S.copy()

    @property
    def X_SC(self) -> RigidTransform:
        """Pose of the tool frame C in the sensor frame S (fixed)."""
        return RigidTransform(self._X_SC)

    @property
    def bodies_beyond_sensor(self) -> tuple[str, ...]:
        """Names of the bodies whose weight and load the sensor carries."""
        return self._bodies_beyond_names

    def tool_gravity_wrench_S(self, R_WS) -> np.ndarray:
        """Static weight wrench of the bodies beyond the weld, at S, in S.

        Args:
            R_WS: orientation of S in the world (RotationMatrix or 3×3 array).

        Returns:
            (6,) (f, τ) in N and N·m: f = m R_WSᵀ g_W, τ = p_SCm_S × f. This is
            what the ideal sensor reads when the arm is static and nothing
            touches the tool.
        """
        R = R_WS.matrix() if isinstance(R_WS, RotationMatrix) else np.asarray(R_WS, dtype=float)
        g_B = self._R_BS @ (R.T @ self._g_W)
        return self._G @ g_B

    def get_reaction_forces_input_port(self):
        return self.GetInputPort("reaction_forces")

    def get_body_poses_input_port(self):
        return self.GetInputPort("body_poses")

    def get_wrench_S_output_port(self):
        return self.GetOutputPort("wrench_S")

    def get_wrench_C_output_port(self):
        return self.GetOutputPort("wrench_C")


class _SensorMatrices:
    """The sensor's constant maps (all from the plant's fixed poses and the load's mass)."""

    def __init__(self, X_SJc: RigidTransform, X_SC: RigidTransform, G: np.ndarray, g_W: np.ndarray):
        # Drake coefficients [τ; f] of F_CJc_Jc -> true wrench_S (f, τ) = −F at S, in S.
        R_SJc, p_SJc = X_SJc.rotation().matrix(), X_SJc.translation()
        self.A = -np.block([[np.zeros((3, 3)), R_SJc], [R_SJc, _skew(p_SJc) @ R_SJc]])
        # wrench_S (f, τ) -> wrench_C: f_C = R_CS f_S, τ_C = R_CS (τ_S + p_CS × f_S).
        R_CS = X_SC.rotation().matrix().T
        p_CS_S = -X_SC.translation()
        self.B = np.block([[R_CS, np.zeros((3, 3))], [R_CS @ _skew(p_CS_S), R_CS]])
        # The child body's pose read as X_WB.GetAsMatrix34() (row-major [R_WB | p_WB]) -> weight
        # wrench W_S = G g_B with g_B = R_WBᵀ g_W: g_B[j] = Σ_i g_W[i] R_WB[i, j].
        g_B_of_X34 = np.zeros((3, 12))
        for i in range(3):
            for j in range(3):
                g_B_of_X34[j, 4 * i + j] = g_W[i]
        self.W = G @ g_B_of_X34
        self.g_W = g_W


class _NoiseStream:
    """The sensor's noise: sample k = noise_std ⊙ z_k, z_k from counter-based blocks of standard normals."""

    def __init__(self, config: ForceTorqueSensorConfig):
        self.std = np.asarray(config.noise_std, dtype=float)
        self.seed = int(config.seed)
        self._blocks: collections.OrderedDict[int, np.ndarray] = collections.OrderedDict()

    @property
    def active(self) -> bool:
        return bool(np.any(self.std != 0))

    def sample(self, k: int) -> np.ndarray:
        """noise_std ⊙ z_k (6,), N and N·m."""
        return self.std * self._standard_normals(k)

    def _standard_normals(self, k: int) -> np.ndarray:
        block, row = divmod(k, _NOISE_BLOCK_ROWS)
        draws = self._blocks.get(block)
        if draws is None:
            draws = np.random.default_rng([self.seed, block]).standard_normal((_NOISE_BLOCK_ROWS, 6))
            self._blocks[block] = draws
            if len(self._blocks) > _NOISE_CACHE_BLOCKS:
                self._blocks.popitem(last=False)
        return draws[row]


class WeldReader(LeafSystem):
    """The sensor's reading of the plant: the weld's reaction, the child body's pose, the noise.

    Output ``reading`` (computed when the sampling system reads it, once per
    sample): [F (6): Drake's coefficients [τ; f] of F_CJc_Jc; X_WB (12, with
    compensation): the child body's pose, ``GetAsMatrix34()`` row-major;
    n (6, with noise or outliers): the noise and outlier of sample
    k = round(t / period), in S]. Discrete state, set once at initialisation
    (Simulator.Initialize) and held: ``filter_start`` (12) = [y_init; c] and
    ``start_offset`` (12) = [c; B c] with y_init = sat(W_S(R_WS) + bias) the
    initial load (the static weight, before the plant's first step its
    reaction forces are not yet computed) and c = y_init − W_S (compensated)
    or y_init the output the sensor holds until its first sample.
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        config: ForceTorqueSensorConfig,
        parts: _SensorMatrices,
        *,
        weld_index: int,
        child_body_index: int,
        noise: _NoiseStream,
    ):
        super().__init__()
        self._parts = parts
        self._weld_index = weld_index
        self._child_body_index = child_body_index
        self._compensate = bool(config.gravity_compensation)
        self._period = float(config.period)
        self._noise = noise if noise.active else None
        self._outliers = {
            int(round(row[0] / config.period)): np.asarray(row[1:], dtype=float) for row in config.outliers
        }
        self._bias = np.asarray(config.bias, dtype=float)
        limits = np.asarray(config.saturation, dtype=float)
        self._limits = np.where(limits == 0, np.inf, limits)
        self.adds_noise = self._noise is not None or bool(self._outliers)
        size = 6 + (12 if self._compensate else 0) + (6 if self.adds_noise else 0)
        self._buffer = np.zeros(size)
        self._reaction_forces_port = self.DeclareAbstractInputPort(
            name="reaction_forces", model_value=plant.get_reaction_forces_output_port().Allocate()
        )
        self._body_poses_port = self.DeclareAbstractInputPort(
            name="body_poses", model_value=plant.get_body_poses_output_port().Allocate()
        )
        self.DeclareVectorOutputPort("reading", size, self._calc_reading)
        self._filter_start_index = self.DeclareDiscreteState(12)
        self._start_offset_index = self.DeclareDiscreteState(12)
        self.DeclareStateOutputPort("filter_start", self._filter_start_index)
        self.DeclareStateOutputPort("start_offset", self._start_offset_index)
        self.DeclareInitializationDiscreteUpdateEvent(update=self._initialize)

    def _calc_reading(self, context: Context, output: BasicVector) -> None:
        buffer = self._buffer
        buffer[:6] = self._reaction_forces_port.Eval(context)[self._weld_index].get_coeffs()
        if self._compensate:
            buffer[6:18] = self._body_poses_port.Eval(context)[self._child_body_index].GetAsMatrix34().ravel()
        if self.adds_noise:
            k = int(round(context.get_time() / self._period))
            n = self._noise.sample(k) if self._noise is not None else np.zeros(6)
            outlier = self._outliers.get(k)
            buffer[-6:] = n if outlier is None else n + outlier
        output.SetFromVector(buffer)

    def _initialize(self, context: Context, discrete_state: DiscreteValues) -> None:
        """Starts as a sensor that has been running: the filter holds the initial load.

        Before the plant's first step its reaction forces are not yet computed
        (they read zero), so the initial load is taken as the static weight of
        the bodies beyond the weld in the initial orientation (plus bias,
        saturated): the filter starts there, the compensated output starts at
        zero. No noise sample is drawn.
        """
        X_WB = self._body_poses_port.Eval(context)[self._child_body_index].GetAsMatrix34().ravel()
        weight = self._parts.W @ X_WB
        y_init = np.clip(weight + self._bias, -self._limits, self._limits)
        c = y_init - weight if self._compensate else y_init
        discrete_state.get_mutable_value(self._filter_start_index)[:] = np.concatenate([y_init, c])
        discrete_state.get_mutable_value(self._start_offset_index)[:] = np.concatenate([c, self._parts.B @ c])


def _add_filter_and_hold(
    builder: DiagramBuilder, reader: WeldReader, config: ForceTorqueSensorConfig, parts: _SensorMatrices
) -> None:
    """The C++ part of the sensor: [Saturation], the sampled filter with its held outputs, the start offset.

    The discrete ``AffineSystem`` (period T) holds z = [e; o] (with a filter)
    or z = o, and outputs [o; B o]; the outputs are those plus the start
    offset [c; B c]:

        e_k = (1 − α) e_{k−1} + α x_k − α y_init        (filter deviation y_k − y_init, e_{−1} = 0)
        o_k = (1 − α) e_{k−1} + α x_k + (1 − α) y_init − W X_k − c
            = y_k − W_S(X_k) − c                        (compensated; without compensation no W term)

    so that y_k = y_{k−1} + α (x_k − y_{k−1}) from y_{−1} = y_init, and the
    held ``wrench_S`` = o + c (= c before the first sample).
    """
    n_F = 6
    n_X = 12 if config.gravity_compensation else 0
    n_n = 6 if reader.adds_noise else 0
    n_read = n_F + n_X + n_n
    limits = np.asarray(config.saturation, dtype=float)
    limits = np.where(limits == 0, np.inf, limits)
    bias = np.asarray(config.bias, dtype=float)
    x_of_reading = np.hstack([parts.A, np.zeros((6, n_X)), np.eye(6)[:, :n_n]])  # x = A F + n (+ bias)
    W_of_reading = np.hstack([np.zeros((6, n_F)), parts.W if n_X else np.zeros((6, 0)), np.zeros((6, n_n))])
    reading = reader.GetOutputPort("reading")
    if np.any(np.isfinite(limits)):
        front = builder.AddNamedSystem("reading_in_S", AffineSystem(D=x_of_reading, y0=bias))
        clip = builder.AddNamedSystem("saturation", Saturation(-limits, limits))
        builder.Connect(reading, front.get_input_port())
        builder.Connect(front.get_output_port(), clip.get_input_port())
        sources = [clip.get_output_port(), reading]  # the clipped x, and the reading for the pose
        X_of_u = np.hstack([np.eye(6), np.zeros((6, n_read))])
        W_of_u = np.hstack([np.zeros((6, 6)), W_of_reading])
        x_bias = np.zeros(6)
    else:
        sources = [reading]
        X_of_u, W_of_u, x_bias = x_of_reading, W_of_reading, bias
    inputs = builder.AddNamedSystem("filter_inputs", Multiplexer([port.size() for port in sources] + [12]))
    for i, port in enumerate(sources):
        builder.Connect(port, inputs.get_input_port(i))
    builder.Connect(reader.GetOutputPort("filter_start"), inputs.get_input_port(len(sources)))
    n_u = X_of_u.shape[1]
    I6, Z6 = np.eye(6), np.zeros((6, 6))
    y_init_of_s, c_of_s = np.hstack([I6, Z6]), np.hstack([Z6, I6])
    if config.cutoff_hz > 0:
        alpha = -math.expm1(-2.0 * math.pi * config.cutoff_hz * config.period)
        A = np.block([[(1 - alpha) * I6, Z6], [(1 - alpha) * I6, Z6]])
        B = np.vstack(
            [
                np.hstack([alpha * X_of_u, -alpha * y_init_of_s]),
                np.hstack([alpha * X_of_u - W_of_u, (1 - alpha) * y_init_of_s - c_of_s]),
            ]
        )
        f0 = np.concatenate([alpha * x_bias, alpha * x_bias])
        C = np.block([[Z6, I6], [Z6, parts.B]])
    else:
        A = np.zeros((6, 6))
        B = np.hstack([X_of_u - W_of_u, -c_of_s])
        f0 = x_bias
        C = np.vstack([I6, parts.B])
    assert B.shape[1] == n_u + 12
    held = builder.AddNamedSystem("filter_and_hold", AffineSystem(A=A, B=B, f0=f0, C=C, time_period=config.period))
    builder.Connect(inputs.get_output_port(), held.get_input_port())
    offset = builder.AddNamedSystem("start_offset", Adder(2, 12))
    builder.Connect(held.get_output_port(), offset.get_input_port(0))
    builder.Connect(reader.GetOutputPort("start_offset"), offset.get_input_port(1))
    split = builder.AddNamedSystem("wrenches", Demultiplexer([6, 6]))
    builder.Connect(offset.get_output_port(), split.get_input_port())
    builder.ExportOutput(split.get_output_port(0), "wrench_S")
    builder.ExportOutput(split.get_output_port(1), "wrench_C")
