"""The ``[control]`` scenario table: controllers, sensors, actuators, reference plant.

Every default below that is marked ``estimate=True`` is an engineering estimate (EST in
docs/reference/hst-parameters.md §2): the real HST PID gains, SAGA filters, sensor noise and
wheel limits were not found in any source reached. Parameters chosen so that the compensators
meet the design targets (≥10 dB lower |S| at the disturbance frequencies, ≥6 dB gain margin,
≥30 deg phase margin) say so in their ``source``.

Offers
------
ControlConfig         the ``[control]`` table
ControllerConfig      one named controller: PID per axis + roll-off + augmentation filters, or
                      (``kind = "lti"``) the user's own LTI compensator
TransferFunctionConfig   one axis's K(s) or K(z) coefficients (``kind = "lti"``)
FilterConfig          one gain-augmentation (disturbance-rejection) filter
SensorConfig          gyro and FGS noise and quantisation
ActuatorConfig        reaction-wheel assembly: geometry (per-axis, HST skewed four-wheel, custom),
                      per-wheel torque limit, bandwidth, quantisation, friction
WheelConfig           one wheel of a custom wheel set (spin axis, torque limit)
hst_wheel_axes        spin axes of the HST-style skewed four-wheel pyramid (EST)
ReferencePlantConfig  rigid telescope + a few flexible modes, used only when the structure stage
                      is not available (``ReferenceModeConfig`` per mode)
GyroConfig            one gyro input axis
flies_mechanisms      whether a scenario's closed loop flies the array mechanisms itself

Examples
--------
>>> from jitterlab.config import parse_section
>>> cfg = parse_section(ControlConfig, {"controllers": {"pid": {"bandwidth_hz": 0.2}},
...                                      "active": "pid"}, "[control]")
>>> cfg.controllers["pid"].damping_ratio
0.7
"""

from __future__ import annotations

import dataclasses
import math
import types

import numpy as np

from jitterlab.config import param
from jitterlab.errors import InputError

__all__ = [
    "ControlConfig",
    "ControllerConfig",
    "FilterConfig",
    "SensorConfig",
    "ActuatorConfig",
    "ReferencePlantConfig",
    "ReferenceModeConfig",
    "GyroConfig",
    "TransferFunctionConfig",
    "WheelConfig",
    "hst_wheel_axes",
    "flies_mechanisms",
    "MAX_WHEELS",
    "AXES",
]

#: Body axes the per-axis controllers act about.
AXES = ("V1", "V2", "V3")


def _check_axes(axes, what):
    for a in axes:
        if a not in AXES:
            raise InputError(f"{what}: expected axes among {', '.join(AXES)}, got {a!r}")


@dataclasses.dataclass(frozen=True)
class FilterConfig:
    """One gain-augmentation filter in series with the PID of the chosen axes.

    ``kind = "resonant"``: F(s) = 1 + (k − 1)·2ζω(s cos φ − ω sin φ)/(s² + 2ζωs + ω²), a peak filter
    whose gain at ω is |1 + (k − 1)e^{jφ}| (= k for φ = 0) and which is 1 far from ω. The phase
    φ rotates the resonant circle of the Nyquist plot away from −1; ``phase_deg`` unset means
    φ = −∠L₀(jω) of the rigid-body loop without this filter (the circle then lies along the
    positive real axis of L₀·F/L₀ ... i.e. the augmentation adds gain in phase with the loop).
    ``kind = "dipole"``: F(s) = (s² + 2ζ_z ωs + ω²)/(s² + 2ζωs + ω²) with ζ_z = ζ·k, the
    hst-parameters.md §2.3 EST form (peak gain k = ζ_z/ζ at ω; phase lead below, lag above).
    """

    frequency_hz: float = param(unit="Hz", gt=0.0, doc="centre frequency of the augmentation [Hz]")
    gain_db: float = param(20.0, gt=0.0, le=60.0, doc="peak loop-gain augmentation at the centre [dB]",
                           estimate=True, source="EST: hst-parameters.md §2.3 (+20 to +28 dB)")
    damping_ratio: float = param(0.03, gt=0.0, lt=1.0, doc="damping ratio of the filter poles (width)",
                                 estimate=True, source="EST: hst-parameters.md §2.3 (ζ_p = 0.02-0.05)")
    kind: str = param("resonant", choices=("resonant", "dipole"), doc="filter form (see class doc)")
    phase_deg: float | None = param(None, unit="deg", doc="resonant phase φ [deg]; unset = automatic")
    axes: tuple[str, ...] = param(AXES, doc="axes whose loop the filter augments")

    def __post_init__(self):
        _check_axes(self.axes, "axes")


@dataclasses.dataclass(frozen=True)
class TransferFunctionConfig:
    """One axis's compensator K as polynomial coefficients (highest power first).

    In s (``domain = "s"``, SI: s in 1/s) or in z (``domain = "z"``, at the control rate); from
    the attitude θ_i [rad] to the torque [N·m] in the negative-feedback convention τ = −K·θ
    (python-control ``feedback(P, K)``); the inertia is part of K.
    """

    num: tuple[float, ...] = param(doc="numerator coefficients, highest power first")
    den: tuple[float, ...] = param(doc="denominator coefficients, highest power first")

    def __post_init__(self):
        if not self.num or not any(self.num):
            raise InputError("num: expected at least one non-zero coefficient")
        if not self.den or not any(self.den):
            raise InputError("den: expected at least one non-zero coefficient")
        if len(self.den) > 201 or len(self.num) > 201:
            raise InputError("num/den: at most 201 coefficients (order 200)")


@dataclasses.dataclass(frozen=True)
class ControllerConfig:
    """A named pointing controller: PID per axis at the control rate + filters.

    Per axis i the continuous design law is τ_i = −J_ii (K_p θ_i + K_d ω_i + K_i ∫θ_i) with
    K_p = ω_n², K_d = 2ζω_n, K_i = r·ω_n³ (hst-parameters.md §2.2), followed by a second-order
    roll-off and the augmentation filters, discretised with Tustin (prewarped at each filter's
    centre) and delayed by the computation delay.
    """

    bandwidth_hz: float = param(0.2, unit="Hz", gt=0.0, doc="PID natural frequency ω_n/2π [Hz]",
                                estimate=True, source="EST: hst-parameters.md §2.2 (ω_n = 2π·0.2 rad/s)")
    damping_ratio: float = param(0.7, gt=0.0, doc="PID closed-loop damping ratio ζ", estimate=True,
                                 source="EST: hst-parameters.md §2.2")
    integral_ratio: float = param(0.1, ge=0.0, doc="K_i / ω_n³", estimate=True,
                                  source="EST: hst-parameters.md §2.2 (K_i ≈ ω_n³/10)")
    rolloff_hz: float = param(5.0, unit="Hz", ge=0.0, doc="second-order roll-off filter frequency "
                              "[Hz] (0: none)", estimate=True,
                              source="EST: well above the 0.1-0.7 Hz array band, below the ≥10 Hz "
                              "telescope/isolator modes it has to gain-stabilise")
    rolloff_damping: float = param(0.7, gt=0.0, doc="roll-off damping ratio", estimate=True,
                                   source="EST: Butterworth")
    filters: tuple[FilterConfig, ...] = param((), doc="gain-augmentation filters")
    description: str = param("", doc="one line shown in listings")
    kind: str = param("pid", choices=("pid", "lti"),
                      doc="'pid': the PID + filters above; 'lti': the user's own LTI compensator given by "
                          "transfer_functions or matrices (the PID keys are then unused)")
    transfer_functions: dict[str, TransferFunctionConfig] = dataclasses.field(
        default_factory=lambda: types.MappingProxyType({}),
        metadata={"doc": "kind 'lti': K per axis, keys V1, V2, V3 or 'all' (θ_i -> τ_i)", "unit": None})
    matrices: str = param("", doc="kind 'lti': a .npz (no pickle) or .json file with A, B, C, D of a MIMO "
                              "K (3 outputs τ_V1..3 [N·m]; 3 inputs θ_V1..3 [rad] or 6 with ω_V1..3 "
                              "[rad/s]), relative to the scenario file's folder")
    domain: str = param("s", choices=("s", "z"), doc="kind 'lti': 's' = continuous, discretised at the "
                        "control rate with `discretization`; 'z' = discrete at the control rate")
    discretization: str = param("tustin", choices=("tustin", "zoh", "foh", "matched", "backward_diff", "euler"),
                                doc="kind 'lti', domain 's': continuous-to-discrete method")
    prewarp_hz: float | None = param(None, unit="Hz", gt=0.0, doc="kind 'lti': Tustin prewarping frequency [Hz]")

    def __post_init__(self):
        if self.kind == "lti":
            if bool(self.transfer_functions) == bool(self.matrices):
                raise InputError("kind 'lti': expected exactly one of transfer_functions or matrices")
            if self.filters:
                raise InputError("kind 'lti': filters apply to the PID only; put them into the LTI compensator")
            keys = set(self.transfer_functions)
            if keys and not (keys == {"all"} or keys == set(AXES)):
                raise InputError(f"transfer_functions: expected the keys V1, V2, V3 or the one key 'all', "
                                 f"got {', '.join(sorted(keys))}")
        elif self.transfer_functions or self.matrices:
            raise InputError("transfer_functions / matrices: only with kind = 'lti'")


@dataclasses.dataclass(frozen=True)
class GyroConfig:
    """One rate-gyro input axis (unit vector in V1-V2-V3; normalised on use)."""

    direction: tuple[float, ...] = param(doc="input axis in V1, V2, V3 (any length)")
    name: str = param("", doc="gyro name, e.g. 'g5'")

    def __post_init__(self):
        if len(self.direction) != 3 or sum(x * x for x in self.direction) == 0.0:
            raise InputError("direction: expected three components, not all zero")


@dataclasses.dataclass(frozen=True)
class SensorConfig:
    """Gyro and FGS sensor models (all EST: hst-parameters.md §2.4 and §7)."""

    gyro_arw: float = param(1e-5 * 0.0174532925199 / 60.0, unit="rad/s**0.5", ge=0.0,
                            doc="gyro angle random walk [rad/√s]", estimate=True,
                            source="EST: hst-parameters.md §2.4, 1e-5 deg/√h class")
    gyro_lsb: float = param(0.0, unit="rad/s", ge=0.0, doc="gyro rate quantisation step [rad/s] (0: none)",
                            estimate=True, source="EST: not found; off by default")
    fgs_noise: float = param(1.5e-3 * 4.84813681109536e-6, unit="rad", ge=0.0,
                             doc="FGS attitude noise, rms per 25 ms sample [rad]", estimate=True,
                             source="EST: hst-parameters.md §7, FGS-limited 1-2 mas rms at 40 Hz")
    fgs_lsb: float = param(0.0, unit="rad", ge=0.0, doc="FGS attitude quantisation step [rad] (0: none)",
                           estimate=True, source="EST: not found; off by default")
    gyros: tuple[GyroConfig, ...] = param((), doc="gyro input axes for the gyro-rate outputs "
                                          "(default: none beyond the body rates)")
    seed: int = param(0, ge=0, doc="random seed of the sensor noise")


#: At most this many reaction wheels in a user-given wheel set (checked when the scenario is read).
MAX_WHEELS = 16

#: Elevation of each HST spin axis from the V2-V3 plane [deg] (EST, see `hst_wheel_axes`).
HST_SKEW_ANGLE_DEG = 20.0


def hst_wheel_axes(skew_angle_deg: float = HST_SKEW_ANGLE_DEG):
    """Spin axes of an HST-style skewed four-wheel assembly (4, 3), unit vectors in V1-V2-V3.

    EST: HST flies four reaction wheel assemblies (PUB, hst-parameters.md §2.4) whose
    orientation was not found; the sheet's estimate is a skewed pyramid with each wheel
    ≈20-30° from a body plane. Here the pyramid is about V1 (the telescope's axis): each spin
    axis is `skew_angle_deg` out of the V2-V3 plane, the four at azimuths 45°, 135°, 225°,
    315° from V2 (any three span the body; any one may fail). Reasoning for the 20° default:
    with equal wheels the all-wheel torque capacity is 4 τ sin β about V1 and 2√2 τ cos β about
    V2 and V3; equal angular acceleration on HST's inertia (J_V1 ≈ 3.6e4, J_V2,V3 ≈ 8.7-9.4e4
    kg·m²) asks for tan β ≈ 0.28 (β ≈ 16°), and 20° is the low end of the sheet's range,
    the nearest to that rule.
    """
    b = math.radians(skew_angle_deg)
    return tuple((math.sin(b), math.cos(b) * math.cos(math.radians(a)), math.cos(b) * math.sin(math.radians(a)))
                 for a in (45.0, 135.0, 225.0, 315.0))


@dataclasses.dataclass(frozen=True)
class WheelConfig:
    """One reaction wheel of a user-given wheel set (``wheel_set = "custom"``)."""

    spin_axis: tuple[float, ...] = param(doc="spin axis in V1, V2, V3: a unit vector (length 1 within 1e-3)")
    torque_limit: float | None = param(None, unit="N*m", gt=0.0,
                                       doc="this wheel's torque limit [N·m] (unset: the set's torque_limit)")
    name: str = param("", doc="wheel name (default W1, W2, ...)")

    def __post_init__(self):
        if len(self.spin_axis) != 3 or not all(math.isfinite(x) for x in self.spin_axis):
            raise InputError("spin_axis: expected three finite components")
        norm = math.sqrt(sum(x * x for x in self.spin_axis))
        if abs(norm - 1.0) > 1e-3:
            raise InputError(f"spin_axis: expected a unit vector (length 1 within 1e-3), got length {norm:.6g}")


@dataclasses.dataclass(frozen=True)
class ActuatorConfig:
    """Reaction-wheel assembly: geometry, per-wheel torque limit, quantisation, friction (EST, §2.4).

    ``wheel_set`` gives the spin axes: ``"per-axis"`` one wheel on each body axis (V1, V2, V3),
    ``"hst-skewed"`` HST's four-wheel pyramid (`hst_wheel_axes`, EST) and ``"custom"`` the
    ``wheels`` list (N ≤ `MAX_WHEELS` unit vectors spanning the body, rank 3). The body torque
    command is shared among the wheels by the pseudo-inverse (minimum-norm wheel torques); when
    any wheel would exceed its limit the whole wheel command is scaled down so the body torque
    keeps its direction (see `jitterlab.control.simulate`).
    """

    torque_limit: float = param(0.8, unit="N*m", gt=0.0, doc="torque saturation of each wheel [N·m]",
                                estimate=True, source="EST: hst-parameters.md §2.4 (≈0.8 N·m per wheel)")
    wheel_set: str = param("per-axis", choices=("per-axis", "hst-skewed", "custom"),
                           doc="wheel geometry: one wheel per body axis, HST's skewed four-wheel pyramid, "
                               "or the `wheels` list")
    skew_angle_deg: float = param(HST_SKEW_ANGLE_DEG, unit="deg", gt=0.0, lt=90.0,
                                  doc="wheel_set 'hst-skewed': elevation of each spin axis from the V2-V3 "
                                      "plane [deg]", estimate=True,
                                  source="EST: hst-parameters.md §2.4 (skewed pyramid, 20-30 deg); low end, "
                                         "nearest the equal-acceleration rule (16 deg)")
    wheels: tuple[WheelConfig, ...] = param((), doc="wheel_set 'custom': the wheels (spin axis, optional "
                                            "torque limit), at most 16 (MAX_WHEELS)")
    bandwidth_hz: float = param(0.0, unit="Hz", ge=0.0, doc="wheel torque-loop bandwidth [Hz] "
                                "(0: ideal wheel)", estimate=True,
                                source="EST: not found; ideal by default")
    torque_lsb: float = param(0.0, unit="N*m", ge=0.0, doc="wheel torque command quantisation [N·m] (0: none)",
                              estimate=True, source="EST: not found")
    friction_torque: float = param(0.0, unit="N*m", ge=0.0, doc="wheel bearing Coulomb friction [N·m]",
                                   estimate=True, source="EST: not found; off by default")
    wheel_inertia: float = param(0.8, unit="kg*m**2", gt=0.0, doc="wheel inertia about its spin axis [kg·m²]",
                                 estimate=True, source="EST: hst-parameters.md §2.4 (≈0.8 kg·m²)")
    wheel_bias_speed: float = param(0.0, unit="rad/s", doc="initial speed of every wheel [rad/s]",
                                    estimate=True, source="EST: a zero-crossing wheel, worst case for friction")

    def __post_init__(self):
        if self.wheel_set == "custom":
            if not self.wheels:
                raise InputError("wheels: wheel_set 'custom' needs at least three wheels")
            if len(self.wheels) > MAX_WHEELS:
                raise InputError(f"wheels: at most {MAX_WHEELS} wheels, got {len(self.wheels)}")
            A = np.array([w.spin_axis for w in self.wheels], dtype=float)
            sv = np.linalg.svd(A, compute_uv=False)
            if A.shape[0] < 3 or sv[2] < 1e-3 * sv[0]:
                raise InputError("wheels: the spin axes must span the three body axes (rank 3, "
                                 "smallest/largest singular value >= 1e-3)")
        elif self.wheels:
            raise InputError(f"wheels: only with wheel_set = 'custom' (got wheel_set {self.wheel_set!r})")

    def spin_axes(self):
        """Wheel spin axes (N, 3) [unit vectors in V1-V2-V3], one row per wheel."""
        if self.wheel_set == "per-axis":
            return np.eye(3)
        if self.wheel_set == "hst-skewed":
            return np.array(hst_wheel_axes(self.skew_angle_deg))
        A = np.array([w.spin_axis for w in self.wheels], dtype=float)
        return A / np.linalg.norm(A, axis=1, keepdims=True)

    def wheel_torque_limits(self):
        """Per-wheel torque limits (N,) [N·m]."""
        if self.wheel_set == "custom":
            return np.array([self.torque_limit if w.torque_limit is None else w.torque_limit for w in self.wheels])
        return np.full(self.spin_axes().shape[0], float(self.torque_limit))

    def wheel_names(self) -> tuple[str, ...]:
        """W1..WN (V1..V3 for 'per-axis'; custom names where given)."""
        if self.wheel_set == "per-axis":
            return AXES
        if self.wheel_set == "custom":
            return tuple(w.name or f"W{i + 1}" for i, w in enumerate(self.wheels))
        return tuple(f"W{i + 1}" for i in range(self.spin_axes().shape[0]))


@dataclasses.dataclass(frozen=True)
class ReferenceModeConfig:
    """One flexible mode of the reference plant, coupled to one body axis."""

    frequency_hz: float = param(unit="Hz", gt=0.0, doc="natural frequency [Hz]")
    axis: str = param(choices=AXES, doc="body axis the mode rotates")
    inertia_fraction: float = param(gt=0.0, lt=10.0, doc="modal inertia / axis inertia (σ): the mode's "
                                    "c.g. rotation per unit modal coordinate is √(σ/J_axis)")
    damping_ratio: float = param(0.01, ge=0.0, lt=1.0, doc="modal damping ratio", estimate=True,
                                 source="EST: hst-parameters.md §7 (ζ = 0.01)")
    label: str = param("", doc="label")


@dataclasses.dataclass(frozen=True)
class ReferencePlantConfig:
    """Rigid telescope + a few flexible modes: the control stage's stand-in for the structure stage.

    Used only when no coupled modal model is available (no ``[structure]`` table, or the
    structure stage not installed); then the result says ``plant_source = "reference"``.
    """

    inertia: tuple[float, ...] = param((36046.0, -706.0, 1491.0, -706.0, 86868.0, 449.0, 1491.0, 449.0, 93848.0),
                                       unit="kg*m**2", doc="inertia about the c.g. in V1-V2-V3, row-major 3×3",
                                       source="SEC: hst-parameters.md §1")
    modes: tuple[ReferenceModeConfig, ...] = param((), doc="flexible modes")

    def __post_init__(self):
        if len(self.inertia) != 9:
            raise InputError(f"inertia: expected 9 values (3×3 row-major), got {len(self.inertia)}")


#: Bounds on the closed-loop simulation, checked when the scenario is read: one day of flight
#: (about 15 HST orbits), and 1e7 control samples (a day at 115 Hz; the history of one
#: simulation then stays within a few GB).
MAX_SIMULATION_DURATION_S = 86_400.0
MAX_SIMULATION_STEPS = 10_000_000


@dataclasses.dataclass(frozen=True)
class ControlConfig:
    """The ``[control]`` table: what the control stage needs.

    ``controllers`` is a table of named controllers (users add their own); ``active`` names the
    one flown in the closed-loop simulation. ``disturbance_frequencies_hz`` are where the
    sensitivities of ``jitterlab control`` are reported.
    """

    active: str = param("baseline", doc="name of the controller flown in the closed-loop simulation")
    controllers: dict[str, ControllerConfig] = dataclasses.field(
        default_factory=lambda: types.MappingProxyType({"baseline": ControllerConfig()}),
        metadata={"doc": "named controllers", "unit": None})
    sample_rate_hz: float = param(40.0, unit="Hz", gt=0.0, doc="control-law rate [Hz]",
                                  source="PUB: hst-parameters.md §2.1 (25 ms)")
    delay_samples: int = param(1, ge=0, le=10, doc="computation delay [samples]",
                               source="EST: one-sample computation delay (DF-224)")
    disturbance_frequencies_hz: tuple[float, ...] = param((), unit="Hz", gt=0.0,
                                                          doc="frequencies where |S| is reported [Hz]; empty: "
                                                          "the four lowest flexible modes of the plant")
    requirement_gain_margin_db: float = param(6.0, ge=0.0, doc="required gain margin [dB]",
                                              estimate=True, source="EST: hst-parameters.md §2.2")
    requirement_phase_margin_deg: float = param(30.0, ge=0.0, le=90.0,
                                                doc="required phase margin [deg] (a plain number)",
                                                estimate=True, source="EST: hst-parameters.md §2.2")
    f_min_hz: float = param(1e-3, unit="Hz", gt=0.0, doc="lowest frequency of the analysis grid [Hz]")
    n_frequencies: int = param(4000, ge=50, le=200000, doc="points of the log frequency grid")
    max_flexible_modes: int = param(200, ge=0, doc="flexible modes kept from the modal model (lowest first)")
    simulate: bool = param(True, doc="run the closed-loop simulation of the active controller in the chain")
    simulation_duration: float = param(0.0, unit="s", ge=0.0, le=MAX_SIMULATION_DURATION_S,
                                       doc="closed-loop simulation length [s] "
                                       "(0: the loads' span, else one orbit, else 600 s); at most one day, "
                                       "and at most MAX_SIMULATION_STEPS control samples")
    nonlinear: bool = param(False, doc="always fly the step-by-step nonlinear path; false: the nonlinear path "
                            "only when a nonlinear element is on or the linear run's wheel torques come within "
                            "5 % of a wheel's limit (jitterlab.control.simulate, nonlinear='auto')")
    mechanisms_in_loop: bool = param(False, doc="fly the array mechanisms (drums, spreader bars) inside the closed "
                                     "loop (jitterlab.control.mechanism_loop) instead of the loads stage's "
                                     "open-loop load history; needs a structure model and wings with mechanisms")
    initial_state: str = param("equilibrium", choices=("equilibrium", "rest"),
                               doc="closed-loop simulation start: 'equilibrium' = the loop's fixed point "
                                   "under the first sample's loads (no start-up transient), 'rest' = from zero")
    transition_duration: float = param(300.0, unit="s", gt=0.0,
                                       doc="time after a terminator crossing labelled 'transition' [s]",
                                       source="PUB: paper, transition events lasted 3-5 min")
    sensors: SensorConfig = param(SensorConfig(), doc="sensor models")
    actuators: ActuatorConfig = param(ActuatorConfig(), doc="actuator models")
    reference_plant: ReferencePlantConfig = param(ReferencePlantConfig(), doc="stand-in plant")

    def __post_init__(self):
        if not self.controllers:
            raise InputError("controllers: expected at least one named controller")
        if self.active not in self.controllers:
            raise InputError(f"active: expected one of the controllers ({', '.join(self.controllers)}), "
                             f"got {self.active!r}")
        steps = self.simulation_duration * self.sample_rate_hz
        if steps > MAX_SIMULATION_STEPS:
            raise InputError(f"simulation_duration: {self.simulation_duration:g} s at {self.sample_rate_hz:g} Hz is "
                             f"{steps:.3g} control samples; at most {MAX_SIMULATION_STEPS:.3g}")
        nyq = self.sample_rate_hz / 2.0
        for name, c in self.controllers.items():
            for i, f in enumerate(c.filters):
                if f.frequency_hz >= nyq:
                    raise InputError(f"controllers.{name}.filters[{i}] frequency_hz: expected below the "
                                     f"Nyquist frequency {nyq:g} Hz, got {f.frequency_hz:g} Hz")
            if c.rolloff_hz >= nyq:
                raise InputError(f"controllers.{name} rolloff_hz: expected below the Nyquist frequency "
                                 f"{nyq:g} Hz (or 0), got {c.rolloff_hz:g} Hz")
        for f in self.disturbance_frequencies_hz:
            if f >= nyq:
                raise InputError(f"disturbance_frequencies_hz: expected below the Nyquist frequency "
                                 f"{nyq:g} Hz, got {f:g} Hz")


def flies_mechanisms(scenario) -> bool:
    """Whether the control stage's loop flies the array mechanisms itself
    (`jitterlab.control.mechanism_loop`): ``[control] mechanisms_in_loop`` and a spacecraft with
    BI-STEM wings and a ``[loads]`` table (whose structure model is then the plant)."""
    cfg = getattr(scenario, "control", None)
    sc = getattr(scenario, "spacecraft", None)
    if cfg is None or not cfg.mechanisms_in_loop or sc is None or getattr(scenario, "loads", None) is None:
        return False
    from jitterlab.spacecraft import wings

    return bool(wings(sc))
