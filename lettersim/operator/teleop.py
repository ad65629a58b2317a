"""Teleoperation: the operator writes through the master while the slave writes on paper."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from tqdm.auto import tqdm

from lettersim.checks import check_range
from lettersim.control.bilateral import BilateralController
from lettersim.control.observers import friction_gravity
from lettersim.data.demo import Demo
from lettersim.identified import identified_or_nominal
from lettersim.operator.human import HumanConfig, Operator, human_config
from lettersim.operator.letters import LETTER_A, Letter
from lettersim.params import (
    INK_THRESHOLD_N,
    TRUE_MASTER,
    TRUE_SLAVE,
    DeviceConfig,
    EncoderConfig,
    Gains,
    Timing,
    tip_z_m,
)
from lettersim.sim.kinematics import inverse_kinematics
from lettersim.sim.touch import PairLayout
from lettersim.sim.world import TouchPairWorld

__all__ = [
    "START_ABOVE_MM",
    "Disturbance",
    "Teleop",
    "demo_from_log",
    "start_pose",
    "teleoperate",
]

START_ABOVE_MM = 15.0  # the stylus starts this far above the paper, over the first stroke


def start_pose(heights_mm, letter: Letter = LETTER_A, above_mm: float = START_ABOVE_MM, jitter_mm=None) -> np.ndarray:
    """Slave angles (N, 3) [rad] hovering ``above_mm`` over the letter's first stroke, as in training."""
    h = np.atleast_1d(np.asarray(heights_mm, dtype=float))
    apex = letter.home_mm
    tip = np.zeros((len(h), 3))
    tip[:, 0] = PairLayout().paper_forward_m + apex[1] * 1e-3
    tip[:, 1] = -apex[0] * 1e-3
    tip[:, 2] = tip_z_m(h + above_mm)
    if jitter_mm is not None:
        tip += np.asarray(jitter_mm, dtype=float) * 1e-3
    return inverse_kinematics(tip, TRUE_SLAVE)


@dataclass(frozen=True)
class Disturbance:
    """A torque pushed onto the slave's joints while the person writes (DART, Laskey et al., CoRL 2017).

    The demonstrations then hold the person's corrections from states off the clean path: the
    bilateral law reflects the push to the master, the operator feels it there and sees the pen
    wander, and corrects as it always does (its model is not changed). Piecewise constant: a fresh
    Gaussian torque per joint every ``hold_s``, one stream per trial (``seed`` and the trial's id),
    so a trial's push is the same in any batch. Not in the paper: its demonstrations are clean.
    """

    std_nm: tuple = (0.015, 0.015, 0.015)  # per slave joint [N m]: about a tenth of the writing torque
    hold_s: float = 0.2  # each push lasts this long [s]
    seed: int = 0

    def __post_init__(self) -> None:
        std = tuple(float(v) for v in self.std_nm) if isinstance(self.std_nm, tuple | list) else ()
        if len(std) != 3 or not all(math.isfinite(v) and 0 <= v <= 1 for v in std):
            raise ValueError(f"std_nm = {self.std_nm!r}: give three torques in [0, 1] N m, one per slave joint")
        check_range("hold_s", self.hold_s, 1e-3, 15.0, "s")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed = {self.seed!r} must be a whole number >= 0")
        object.__setattr__(self, "std_nm", std)


class _Pushes:
    """The disturbance's torques (N, 3) [N m] step by step: one generator per trial."""

    def __init__(self, d: Disturbance, trial_ids, dt_s: float) -> None:
        self.std = np.asarray(d.std_nm)
        self.every = max(1, int(round(d.hold_s / dt_s)))
        self.rngs = [np.random.default_rng([d.seed, int(t), 7]) for t in trial_ids]
        self.k = 0
        self.now = np.zeros((len(self.rngs), 3))

    def next(self) -> np.ndarray:
        if self.k % self.every == 0:
            self.now = np.stack([r.normal(0.0, 1.0, 3) for r in self.rngs]) * self.std
        self.k += 1
        return self.now


class Teleop:
    """One batched teleoperation session: N worlds, N operators, N bilateral controllers."""

    def __init__(
        self,
        heights_mm,
        *,
        seed: int = 0,
        trial_ids=None,
        gains: Gains = Gains(),
        timing: Timing = Timing(),
        control_master=None,
        control_slave=None,
        true_master=TRUE_MASTER,
        true_slave=TRUE_SLAVE,
        encoder: EncoderConfig = EncoderConfig(),
        human: HumanConfig | str = HumanConfig(),
        letter: Letter = LETTER_A,
        device: DeviceConfig | str = DeviceConfig(),
        disturbance: Disturbance | None = None,
    ) -> None:
        """``human``: the operator, a ``HumanConfig`` or a preset's name (``HUMAN_PRESETS``);
        ``disturbance``: torques pushed onto the slave while it writes (None: the paper's clean demonstrations)."""
        human = human_config(human)
        heights = np.atleast_1d(np.asarray(heights_mm, dtype=float))
        n = len(heights)
        if control_master is None or control_slave is None:
            # the DOB/RFOB use the identified parameters, as on the real device
            control_master, control_slave = identified_or_nominal()
        trial_ids = list(range(n)) if trial_ids is None else list(trial_ids)
        self.world = TouchPairWorld(
            n,
            heights,
            master=true_master,
            slave=true_slave,
            encoder=encoder,
            seed=seed,
            world_ids=trial_ids,
            device=device,
        )
        w = self.world
        self.operator = Operator(n, w.layout.paper_forward_m, letter, human, seed=seed, trial_ids=trial_ids)
        start = self.operator.start_tip_m(tip_z_m(heights + START_ABOVE_MM))
        theta0 = inverse_kinematics(start, true_slave)
        w.reset(heights, theta0=theta0)
        self.operator.begin(start)
        self.ctl = BilateralController(control_master, control_slave, gains, timing, n)
        theta = w.encoders()
        zero = np.zeros((n, 3))
        self.ctl.reset(
            theta[:, :3],
            theta[:, 3:],
            friction_gravity(theta[:, :3], zero, control_master),
            friction_gravity(theta[:, 3:], zero, control_slave),
        )
        self._theta = theta
        self._base_m = np.asarray(w.layout.master_base)
        self._base_s = np.asarray(w.layout.slave_base)
        self.heights, self.seed, self.trial_ids, self.gains = heights, seed, trial_ids, gains
        self.dt = timing.control_period_s
        self.pushes = None if disturbance is None else _Pushes(disturbance, trial_ids, self.dt)

    def step(self):
        """One control period for all worlds; returns (tau_cmd (N, 6), both arms' state, hand force)."""
        w = self.world
        tau, st = self.ctl.step6(self._theta)
        sensor = w.sensordata  # the hand feels the stylus, the eye sees the pen (last step's state)
        ink = sensor[:, 0] > INK_THRESHOLD_N  # the trace appears under the pen (contact_by="sight" watches it)
        f = self.operator.force(
            w.time_s, sensor[:, 4:7] - self._base_m, sensor[:, 7:10], sensor[:, 1:4] - self._base_s, ink
        )
        if self.pushes is None:
            w.step6(tau, f)
        else:  # the recorded command stays the controller's: the push comes from outside
            pushed = tau.copy()
            pushed[:, 3:] += self.pushes.next()
            w.step6(pushed, f)
        self._theta = w.encoders()
        return tau, st, f


def teleoperate(
    heights_mm,
    duration_s: float = 15.0,
    *,
    seed: int = 0,
    trial_ids=None,
    progress: bool = True,
    **kwargs,
) -> list[Demo]:
    """Write one letter per world at ``heights_mm`` (N,) [mm]; return N demonstrations (1 kHz).

    Keyword arguments go to ``Teleop`` (gains, controller parameters, human, letter, device...).
    """
    check_range("duration_s", duration_s, 0.01, 120.0, "s")
    tele = Teleop(heights_mm, seed=seed, trial_ids=trial_ids, **kwargs)
    w, n = tele.world, tele.world.n
    steps = int(round(duration_s / tele.dt))
    buf = np.empty((steps, n, 27))
    for k in tqdm(range(steps), desc=f"teleoperating {n} worlds", disable=not progress, mininterval=0.5):
        tau, st, f = tele.step()
        row = buf[k]
        row[:, 0:3], row[:, 3:6], row[:, 6:9] = st.theta[:, :3], st.dtheta[:, :3], st.tau_res[:, :3]
        row[:, 9:12], row[:, 12:15], row[:, 15:18] = st.theta[:, 3:], st.dtheta[:, 3:], st.tau_res[:, 3:]
        row[:, 18:24], row[:, 24:27] = tau, f
    demos = []
    for i in range(n):
        meta = {"seed": seed, "trial_id": int(tele.trial_ids[i]), "letter": tele.operator.letter.name}
        demos.append(demo_from_log(buf[:, i], tele.dt, tele.heights[i], w, i, tele.operator.strokes_mm[i], meta))
    return demos


def demo_from_log(
    b: np.ndarray, period_s: float, paper_height_mm: float, world, i: int, strokes_mm: np.ndarray, meta: dict
) -> Demo:
    """One world's demonstration from its (steps, 27) log of control periods and world ``i``'s pen log.

    Columns of ``b``: the master's theta, dtheta, tau_res (0-8), the slave's (9-17), the motor
    commands of both (18-23) and the hand's force (24-26); ``world.pen_log(i)`` row k holds the
    true pen force and position during step k.
    """
    log = world.pen_log(i)
    return Demo(
        period_s=period_s,
        paper_height_mm=float(paper_height_mm),
        theta_m=b[:, 0:3],
        dtheta_m=b[:, 3:6],
        tau_res_m=b[:, 6:9],
        theta_s=b[:, 9:12],
        dtheta_s=b[:, 12:15],
        tau_res_s=b[:, 15:18],
        tau_cmd_m=b[:, 18:21],
        tau_cmd_s=b[:, 21:24],
        f_hand_m=b[:, 24:27],
        f_contact_n=log[:, 0],
        pen_xy_mm=world.paper_xy_mm(log[:, 1:4]),
        reference_strokes_mm=strokes_mm,
        meta=meta,
    )
