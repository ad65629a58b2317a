"""Configuration dataclasses with the paper's values and their sources.

Every config is frozen and validates itself in ``__post_init__``; a bad value raises
``ValueError`` naming the field, its unit and the allowed range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from lettersim.checks import check_range, from_preset

__all__ = [
    "ArmParams",
    "DEVICE_PRESETS",
    "DeviceConfig",
    "EncoderConfig",
    "Gains",
    "Timing",
    "PAPER_MASTER",
    "PAPER_SLAVE",
    "TRUE_MASTER",
    "TRUE_SLAVE",
    "TRAINED_HEIGHTS_MM",
    "INTERPOLATED_MM",
    "ABOVE_MM",
    "TOUCH_DEVICE",
    "as_device",
    "CONTROL_PERIOD_S",
    "MODEL_PERIOD_S",
    "MODEL_PERIOD_MS",
    "LONG_PERIOD_S",
    "LETTER_S",
    "INK_THRESHOLD_N",
    "PEN_RADIUS_M",
    "SHOULDER_HEIGHT_M",
    "height_at_tip_mm",
    "tip_z_m",
    "SUCCESS_F1",
    "check_range",
]

GRAVITY_M_S2 = 9.81
CONTROL_PERIOD_S = 1e-3  # Sec. II-B: "the control period was 1 msec"
MODEL_PERIOD_S = 20e-3  # Sec. IV-A: the LSTM runs every 20 msec; hold periods are whole multiples of it
MODEL_PERIOD_MS = 20  # the same, in whole milliseconds (the widgets' sliders)
LONG_PERIOD_S = 400e-3  # Sec. IV-D: st_d of the low band / PLT's angle hold
LETTER_S = 15.0  # one demonstration is one letter of 15 s; the closed loop starts a new letter as often
INK_THRESHOLD_N = 0.05  # a ballpoint leaves a trace above about 5 gf
SHOULDER_HEIGHT_M = 0.12  # the arms' shoulder axis above the table
PEN_RADIUS_M = 1.5e-3  # the ball of the pen at the stylus tip
TRAINED_HEIGHTS_MM = (10.0, 40.0, 70.0)  # the demonstrations' paper heights (Sec. V-A)
INTERPOLATED_MM = (25.0, 55.0, 85.0)  # Sec. V-B: the unlearned heights, between the trained ones and above them
ABOVE_MM = 100.0  # Sec. V-B: "at a height of 100 mm, it was impossible to write the letter clearly"
SUCCESS_F1 = 0.8  # a letter's F1 that counts as written (one of metrics.Criteria; the 45 human letters: >= 0.96)


def tip_z_m(height_mm):
    """The tip's z [m] in an arm's base frame (shoulder axis) when the pen touches paper at ``height_mm``.

    Works on floats and arrays alike; add a hover to ``height_mm`` for a tip above the paper.
    """
    return height_mm * 1e-3 + PEN_RADIUS_M - SHOULDER_HEIGHT_M


def height_at_tip_mm(tip_z_m):
    """The paper height [mm] at which a tip at ``tip_z_m`` [m] (base frame) would touch it: ``tip_z_m``'s inverse."""
    return (tip_z_m - PEN_RADIUS_M + SHOULDER_HEIGHT_M) * 1e3


def _positive(name: str, value: float, unit: str) -> None:
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r} {unit} must be positive and finite; allowed: (0, inf) {unit}")


@dataclass(frozen=True)
class Gains:
    """Controller gains of the paper's Table I."""

    kp: float = 121.0  # Table I: position feedback gain [1/s^2]
    kd: float = 22.0  # Table I: velocity feedback gain [1/s]
    kf: float = 1.0  # Table I: force feedback gain [-]
    g_pd_rad_s: float = 40.0  # Table I: pseudo-derivative cut-off g [rad/s]
    g_dob_rad_s: float = 40.0  # Table I: DOB cut-off [rad/s]
    g_rfob_rad_s: float = 40.0  # Table I: RFOB cut-off [rad/s]

    def __post_init__(self) -> None:
        _positive("kp", self.kp, "1/s^2")
        _positive("kd", self.kd, "1/s")
        if not (np.isfinite(self.kf) and self.kf >= 0):
            raise ValueError(f"kf = {self.kf!r} (dimensionless) must be >= 0 and finite; allowed: [0, inf)")
        for name in ("g_pd_rad_s", "g_dob_rad_s", "g_rfob_rad_s"):
            _positive(name, getattr(self, name), "rad/s")


@dataclass(frozen=True)
class Timing:
    """Sampling periods of the control loop and of the learned model."""

    control_period_s: float = CONTROL_PERIOD_S  # Sec. II-B: "the control period was 1 msec"
    model_period_s: float = MODEL_PERIOD_S  # Sec. IV-A: outputs 20 msec after the inputs
    long_period_s: float = LONG_PERIOD_S  # Sec. IV-D: st_d of the low band / PLT's angle hold

    def __post_init__(self) -> None:
        check_range("control_period_s", self.control_period_s, 1e-4, 1e-2, "s")
        check_range("model_period_s", self.model_period_s, self.control_period_s, 2.0, "s")
        check_range("long_period_s", self.long_period_s, self.model_period_s, 10.0, "s")
        for name in ("model_period_s", "long_period_s"):
            ratio = getattr(self, name) / self.control_period_s
            if abs(ratio - round(ratio)) > 1e-6:
                raise ValueError(
                    f"{name} = {getattr(self, name)!r} s must be a whole multiple of "
                    f"control_period_s = {self.control_period_s} s"
                )


@dataclass(frozen=True)
class EncoderConfig:
    """What the controller sees of the joint angles: quantised, noisy encoder readings."""

    resolution_rad: float = 2 * math.pi / 40000  # ~1.6e-4 rad per count (capstan-geared encoder)
    noise_std_rad: float = 5e-5  # white noise on top of quantisation; 0 turns it off

    def __post_init__(self) -> None:
        check_range("resolution_rad", self.resolution_rad, 0.0, 0.1, "rad")
        check_range("noise_std_rad", self.noise_std_rad, 0.0, 0.1, "rad")


def _vec3(value) -> tuple[float, float, float]:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (3,):
        raise ValueError(f"expected 3 values (one per joint), got shape {np.shape(value)}")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class ArmParams:
    """Dynamic parameters of one Touch arm in the paper's model (eqs. 3-7, Table II).

    Units: inertia J in kg m^2, viscous friction D of joint 1 in N m s/rad, gravity
    coefficients gc in N m. (Table II prints J in "mNm"; it means 1e-3 kg m^2.)
    """

    j_kg_m2: tuple[float, float, float]  # Table II: J1, J2, J3
    d_nms_rad: float  # Table II: D, viscous friction of joint 1 (eq. 5)
    gc1_nm: float  # Table II: gravity coefficient of cos(theta2) in tau2 (eq. 6)
    gc2_nm: float  # Table II: gravity coefficient of sin(theta3) in tau2 (eq. 6)
    gc3_nm: float  # Table II: gravity coefficient of sin(theta3) in tau3 (eq. 7)
    upper_arm_m: float = 0.134  # Phantom Omni / Touch upper arm length [m]
    forearm_m: float = 0.133  # forearm length, elbow to gimbal [m]
    stylus_m: float = 0.035  # stylus (pen) beyond the gimbal, along the forearm [m]
    theta_min_rad: tuple[float, float, float] = (-0.98, 0.0, -0.81)  # Touch joint ranges
    theta_max_rad: tuple[float, float, float] = (0.98, 1.75, 1.25)
    tau_max_nm: tuple[float, float, float] = (0.5, 0.6, 0.5)  # motor torque limits [N m]

    def __post_init__(self) -> None:
        for name in ("j_kg_m2", "theta_min_rad", "theta_max_rad", "tau_max_nm"):
            object.__setattr__(self, name, _vec3(getattr(self, name)))
        for i, j in enumerate(self.j_kg_m2):
            check_range(f"J{i + 1}", j, 1e-5, 1.0, "kg m^2")
        check_range("D", self.d_nms_rad, 0.0, 1.0, "N m s/rad")
        for name in ("gc1_nm", "gc2_nm", "gc3_nm"):
            check_range(name, getattr(self, name), 0.0, 5.0, "N m")
        for name in ("upper_arm_m", "forearm_m", "stylus_m"):
            check_range(name, getattr(self, name), 0.01, 1.0, "m")
        for i in range(3):
            if not self.theta_min_rad[i] < self.theta_max_rad[i]:
                raise ValueError(
                    f"joint {i + 1}: theta_min_rad = {self.theta_min_rad[i]} rad must be below "
                    f"theta_max_rad = {self.theta_max_rad[i]} rad"
                )
            check_range(f"tau_max_nm[{i}]", self.tau_max_nm[i], 1e-3, 10.0, "N m")

    @property
    def j(self) -> np.ndarray:
        """Inertias J1..J3 as an array, shape (3,) [kg m^2]."""
        return np.asarray(self.j_kg_m2)

    def with_(self, **changes) -> ArmParams:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def as_dict(self) -> dict:
        """Plain-JSON view (tuples become lists)."""
        return {f.name: (list(v) if isinstance((v := getattr(self, f.name)), tuple) else v) for f in fields(self)}

    @classmethod
    def from_dict(cls, d: dict) -> ArmParams:
        return cls(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items()})


# Table II as printed: the paper's identified values of its real devices.
PAPER_MASTER = ArmParams(
    j_kg_m2=(4.20e-3, 5.58e-3, 1.51e-3), d_nms_rad=12.1e-3, gc1_nm=135e-3, gc2_nm=98e-3, gc3_nm=123e-3
)
PAPER_SLAVE = ArmParams(
    j_kg_m2=(4.45e-3, 5.26e-3, 1.63e-3), d_nms_rad=12.7e-3, gc1_nm=139e-3, gc2_nm=96e-3, gc3_nm=136e-3
)

# The simulated arms' design targets. They equal Table II except gc2 and gc3: in our arm the
# forearm's weight is the only source of both terms (theta3 is the forearm's own angle while
# motor 3 drives the elbow joint), so gc2 == gc3 by construction. The shared value lies within
# +-20% of both of Table II's entries (master: 98/123 -> 110, slave: 96/136 -> 112 mN m).
TRUE_MASTER = PAPER_MASTER.with_(gc2_nm=110e-3, gc3_nm=110e-3)
TRUE_SLAVE = PAPER_SLAVE.with_(gc2_nm=112e-3, gc3_nm=112e-3)


@dataclass(frozen=True)
class DeviceConfig:
    """What the real Touch has and the ideal simulated pair lacks (docs/device.md: values, sources).

    Per motor-driven joint (MuJoCo's j1, j2, j3; motor 3 drives the elbow): Coulomb (sliding)
    and static (breakaway) dry friction [N m]; the amplifier's torque step [N m] (0: continuous);
    ``delay_steps``: control periods between reading the encoders and the torque reaching the
    motors (0: the same step, 1: the next). All zero is the ideal device, today's behaviour.
    """

    tau_coulomb_nm: tuple[float, float, float] = (0.0, 0.0, 0.0)  # ideal: no dry friction
    tau_static_nm: tuple[float, float, float] = (0.0, 0.0, 0.0)  # ideal: no stiction
    torque_resolution_nm: tuple[float, float, float] = (0.0, 0.0, 0.0)  # ideal: continuous torque
    delay_steps: int = 0  # ideal: the torque of step k acts in step k
    stribeck_rad_s: float = 0.02  # engineering estimate: the speed over which stiction falls to Coulomb

    def __post_init__(self) -> None:
        for name in ("tau_coulomb_nm", "tau_static_nm", "torque_resolution_nm"):
            object.__setattr__(self, name, _vec3(getattr(self, name)))
        for j in range(3):
            check_range(f"tau_coulomb_nm[{j}]", self.tau_coulomb_nm[j], 0.0, 0.1, "N m")
            check_range(f"torque_resolution_nm[{j}]", self.torque_resolution_nm[j], 0.0, 0.05, "N m")
        for j in range(3):  # breakaway is never below sliding
            check_range(f"tau_static_nm[{j}]", self.tau_static_nm[j], self.tau_coulomb_nm[j], 0.2, "N m")
        if isinstance(self.delay_steps, bool) or self.delay_steps not in (0, 1):
            raise ValueError(f"delay_steps = {self.delay_steps!r} control periods is out of range; allowed: 0 or 1")
        check_range("stribeck_rad_s", self.stribeck_rad_s, 1e-4, 1.0, "rad/s")

    @property
    def ideal(self) -> bool:
        """Whether this device adds nothing to the ideal simulated pair (the bit-identical path)."""
        return self == DeviceConfig(stribeck_rad_s=self.stribeck_rad_s)


# The Touch's values, each with its source and conversion in docs/device.md. No published joint-level
# friction identification of the Phantom Omni / Touch was found (docs/device.md: what was searched), so
# the friction values are engineering estimates: a dry friction of ~0.07 N felt at the stylus over the
# ~0.14 m lever of each joint (0.01 N m), stiction 1.5x that (a usual breakaway / sliding ratio, not
# measured on a Touch). The motor torque limits stay ArmParams.tau_max_nm (cross-checked in docs/device.md).
TOUCH_DEVICE = DeviceConfig(
    tau_coulomb_nm=(0.010, 0.010, 0.010),  # engineering estimate (docs/device.md, "Dry friction")
    tau_static_nm=(0.015, 0.015, 0.015),  # engineering estimate: 1.5 x Coulomb (docs/device.md)
    # engineering estimate: a 12-bit amplifier command over the motor range +-tau_max (2 * 0.5 N m / 4096)
    torque_resolution_nm=(2.5e-4, 2.5e-4, 2.5e-4),
    delay_steps=1,  # engineering estimate: the 1 kHz loop's one sample from encoder read to amplifier output
)
DEVICE_PRESETS = {"ideal": DeviceConfig(), "touch": TOUCH_DEVICE}


def as_device(device: DeviceConfig | str) -> DeviceConfig:
    """A ``DeviceConfig`` as given, or the preset of that name (one of ``DEVICE_PRESETS``)."""
    return from_preset("device", device, DeviceConfig, DEVICE_PRESETS)
