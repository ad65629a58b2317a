"""N master/slave worlds stepped in lockstep, seen through the device's sensors.

A controller sees only what the real Touch gives: quantised, noisy encoder angles (theta3
as the forearm's own angle) and the time. It commands motor torques, which saturate at the
motor limits. The true contact force and pen position are kept for evaluation only.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import mujoco.batch
import numpy as np

from lettersim.checks import Diverged, check_range
from lettersim.machine import available_cpus
from lettersim.params import (
    INK_THRESHOLD_N,
    TRUE_MASTER,
    TRUE_SLAVE,
    ArmParams,
    DeviceConfig,
    EncoderConfig,
    as_device,
    tip_z_m,
)
from lettersim.sim.kinematics import inverse_kinematics
from lettersim.sim.touch import (
    NOMINAL_HEIGHT_MM,
    PAPER_HEIGHT_RANGE_MM,
    PairLayout,
    build_pair_model,
    device_to_joint,
    joint_to_device,
)

__all__ = ["Ink", "KernelView", "SimulationDiverged", "TouchPairWorld", "batch_threads"]

MAX_SPEED_RAD_S = 50.0  # far above anything a hand does with a Touch: beyond it, the sim diverged
_NOISE_BLOCK = 1000  # encoder-noise samples drawn per world at a time
_LOG_CHUNK = 4096  # steps of (force, pen position) kept per allocation


class SimulationDiverged(Diverged):
    """The state became non-finite or implausibly fast; names the world and the time (``world``, ``t_s``)."""


@dataclass(frozen=True)
class Ink:
    """What the pen left on one world's paper: paper coordinates [mm] and normal force [N]."""

    t_s: np.ndarray  # (k,)
    xy_mm: np.ndarray  # (k, 2): x to the right, y away from the slave's base, origin at the centre
    force_n: np.ndarray  # (k,)

    def __len__(self) -> int:
        return len(self.t_s)


def _heights(value, n: int) -> np.ndarray:
    h = np.broadcast_to(np.asarray(value, dtype=float), (n,)) if np.ndim(value) == 0 else np.asarray(value, float)
    if h.shape != (n,):
        raise ValueError(f"heights_mm must be a scalar or have shape ({n},), got shape {h.shape}")
    lo, hi = PAPER_HEIGHT_RANGE_MM
    for i, v in enumerate(h):
        check_range(f"heights_mm[{i}]", float(v), lo, hi, "mm")
    return h.copy()


def batch_threads(n_worlds: int) -> int:
    """Threads for a batch of ``n_worlds``: the CPUs not busy with other work now, at least 1.

    A batch thread that has to wait for a core costs more than it saves (the whole step waits
    for it): on 2 cores shared with other work (load average near 4), one thread stepped 21
    worlds 1.3-2x faster than two. Busy CPUs are the 1-minute load average less this process's
    own thread; the results are bit-identical at any thread count, only the speed changes.
    """
    cpus = available_cpus()
    try:
        busy = os.getloadavg()[0]
    except (AttributeError, OSError):  # no load average on this platform: assume idle
        busy = 0.0
    return max(1, min(int(n_worlds), cpus, round(cpus + 1 - busy)))


class TouchPairWorld:
    """``n_worlds`` independent master/slave/paper worlds advancing 1 ms per ``step``.

    World i of a batch behaves bit-for-bit as the same world run alone (same height, seed
    and ``world_ids=[i]``): ``mujoco.batch.Batch`` steps one MjData per world on a thread pool
    of ``nthread`` threads (default ``batch_threads(n_worlds)``; any count gives the same bits).

    ``device`` (a ``DeviceConfig`` or a preset's name): the real device's imperfections, the
    same on both arms. Dry friction lives in the model (``frictionloss`` at the static level)
    and here (a speed-dependent term that lowers the sliding level to Coulomb); the motors get
    the command quantised to the amplifier's step and, with ``delay_steps=1``, one step late.
    The default, ideal device takes none of these paths: its results are today's, bit for bit.
    """

    def __init__(
        self,
        n_worlds: int = 1,
        heights_mm: float | Sequence[float] = NOMINAL_HEIGHT_MM,
        *,
        master: ArmParams = TRUE_MASTER,
        slave: ArmParams = TRUE_SLAVE,
        encoder: EncoderConfig = EncoderConfig(),
        layout: PairLayout = PairLayout(),
        seed: int = 0,
        world_ids: Sequence[int] | None = None,
        nthread: int | None = None,
        record_ink: bool = True,
        device: DeviceConfig | str = DeviceConfig(),
    ) -> None:
        if not isinstance(n_worlds, (int, np.integer)) or n_worlds < 1:
            raise ValueError(f"n_worlds = {n_worlds!r} must be an integer >= 1")
        self.n = int(n_worlds)
        self.master, self.slave, self.encoder, self.layout = master, slave, encoder, layout
        self.device = as_device(device)
        self.model = build_pair_model(master, slave, layout, device=self.device)
        self.dt_s = float(self.model.opt.timestep)
        nthread = batch_threads(self.n) if nthread is None else nthread
        self._batch = mujoco.batch.Batch(self.model, self.n, nthread=nthread, persistent=True)
        b = self._batch
        self._qpos, self._qvel, self._ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
        self._qfrc, self._mocap, self._time = b.bind("qfrc_applied"), b.bind("mocap_pos"), b.bind("time")
        self._sensor = b.bind("sensordata")
        # mujoco.batch.Batch.step(...) checks and converts its arguments on every call, which costs more than a
        # 1 ms step of two small arms; its C method (``_b.step``, the same call without them) has no public
        # name. tests/test_world.py fails if a MuJoCo release drops it.
        self._step_raw = b._b.step
        self._qm = np.array([self.model.joint(f"master_j{j + 1}").qposadr[0] for j in range(3)])
        self._qs = np.array([self.model.joint(f"slave_j{j + 1}").qposadr[0] for j in range(3)])
        self._q6 = np.concatenate([self._qm, self._qs])
        res = encoder.resolution_rad
        self._inv_res = 1.0 / res if res > 0 else 0.0
        self._tau_max = np.concatenate([master.tau_max_nm, slave.tau_max_nm])
        self._tau_lo, self._tau_hi = -self._tau_max, self._tau_max.copy()
        self._tau6 = np.zeros((self.n, 6))
        self._device_on = not self.device.ideal
        dv = self.device
        self._d6 = np.array(
            [self.model.joint(f"{arm}_j{j + 1}").dofadr[0] for arm in ("master", "slave") for j in range(3)]
        )
        self._stiction6 = np.tile(np.subtract(dv.tau_static_nm, dv.tau_coulomb_nm), 2)  # static - Coulomb [N m]
        res6 = np.tile(dv.torque_resolution_nm, 2)
        self._res6 = np.where(res6 > 0, res6, 1.0)  # a step of 1 N m where none: those columns are not rounded
        self._rounds6 = res6 > 0
        # world i's noise depends on (seed, world id) only, so it replays alone or in any batch
        world_ids = range(self.n) if world_ids is None else list(world_ids)
        if len(world_ids) != self.n:
            raise ValueError(f"world_ids: {len(world_ids)} ids given for {self.n} worlds")
        self._rngs = [np.random.default_rng([int(seed), int(w)]) for w in world_ids]
        self._record_ink = record_ink
        self.reset(heights_mm)

    # ------------------------------------------------------------------ state
    def reset(self, heights_mm: float | Sequence[float] = NOMINAL_HEIGHT_MM, theta0: np.ndarray | None = None) -> None:
        """Start again: paper at ``heights_mm``; both arms at ``theta0`` (N, 3) [rad].

        By default both arms hover 15 mm above the centre of each world's paper, at rest.
        """
        h = _heights(heights_mm, self.n)
        self._batch.reset()
        self._mocap[:, 0, 2] = h * 1e-3
        if theta0 is None:
            tip = np.zeros((self.n, 3))
            tip[:, 0] = self.layout.paper_forward_m
            tip[:, 2] = tip_z_m(h + 15.0)
            theta0 = inverse_kinematics(tip, self.slave)
        theta0 = np.asarray(theta0, dtype=float)
        if theta0.shape != (self.n, 3):
            raise ValueError(f"theta0 must have shape ({self.n}, 3) in rad, got {theta0.shape}")
        lo, hi = np.array(self.slave.theta_min_rad), np.array(self.slave.theta_max_rad)
        if not ((theta0 >= lo) & (theta0 <= hi)).all():
            world, joint = np.argwhere((theta0 < lo) | (theta0 > hi))[0]
            raise ValueError(
                f"theta0[{world}, {joint}] = {theta0[world, joint]:.3f} rad is outside joint {joint + 1}'s range "
                f"[{lo[joint]}, {hi[joint]}] rad"
            )
        q = device_to_joint(theta0)
        self._qpos[:, self._qm] = q
        self._qpos[:, self._qs] = q
        self._qvel[:] = 0.0
        self._ctrl[:] = 0.0
        self._hand_on = False
        self._qfrc[:] = 0.0
        self._pending = np.zeros((self.n, 6))  # the command sent last step, applied this step (delay_steps=1)
        self._batch.forward()
        self.steps = 0
        self._noise = np.zeros((self.n, 0, 6))
        self._noise_k = 0
        # (force, pen x, y, z) of every world at every step, float32, in chunks
        self._log_chunks: list[np.ndarray] = [np.empty((_LOG_CHUNK, self.n, 4), dtype=np.float32)]

    def get_state(self) -> tuple[np.ndarray, int, np.ndarray]:
        """A snapshot of every world's full MuJoCo state, the step count and the command in flight."""
        return self._batch.state.copy(), self.steps, self._pending.copy()

    def set_state(self, snapshot: tuple[np.ndarray, int, np.ndarray]) -> None:
        """Return to a snapshot from ``get_state`` (the ink log restarts empty)."""
        state, steps, pending = snapshot
        self._pending = pending.copy()
        if state.shape != self._batch.state.shape:
            raise ValueError(f"snapshot state has shape {state.shape}, expected {self._batch.state.shape}")
        self._batch.state[:] = state
        self._hand_on = True  # the snapshot's controls may hold a hand force
        self._batch.forward()
        self.steps = steps
        self._log_chunks = [np.empty((_LOG_CHUNK, self.n, 4), dtype=np.float32)]

    @property
    def time_s(self) -> float:
        return self.steps * self.dt_s

    @property
    def heights_mm(self) -> np.ndarray:
        """Paper height of every world, shape (N,) [mm]."""
        return self._mocap[:, 0, 2] * 1e3

    def set_paper_height(self, heights_mm: float | Sequence[float], ids: Sequence[int] | None = None) -> None:
        """Move the paper of worlds ``ids`` (all by default) to ``heights_mm``, e.g. mid-run."""
        ids = np.arange(self.n) if ids is None else np.asarray(ids, dtype=int)
        if ids.size and (ids.min() < 0 or ids.max() >= self.n):
            raise ValueError(f"ids must lie in [0, {self.n - 1}], got {ids.tolist()}")
        self._mocap[ids, 0, 2] = _heights(heights_mm, len(ids)) * 1e-3

    def theta_true(self) -> tuple[np.ndarray, np.ndarray]:
        """True device angles (master, slave), each (N, 3) [rad]: for evaluation only."""
        return joint_to_device(self._qpos[:, self._qm]), joint_to_device(self._qpos[:, self._qs])

    def dtheta_true(self) -> tuple[np.ndarray, np.ndarray]:
        """True device angular velocities (master, slave), each (N, 3) [rad/s]."""
        return joint_to_device(self._qvel[:, self._qm]), joint_to_device(self._qvel[:, self._qs])

    def mjdata(self, world: int) -> mujoco.MjData:
        """A forwarded copy of world ``world``'s MjData (for rendering or inspection)."""
        if not 0 <= world < self.n:
            raise ValueError(f"world = {world} must lie in [0, {self.n - 1}]")
        data = self._batch.get_data(world)
        mujoco.mj_forward(self.model, data)
        return data

    @property
    def sensordata(self) -> np.ndarray:
        """All worlds' sensor readings, (N, n_sensors), one step behind: a live view, read it, never write.

        Columns: 0 pen force [N], 1:4 pen tip [m], 4:7 master tip [m], 7:10 master tip velocity [m/s]
        (the accessors below return copies of these).
        """
        return self._sensor

    def ctrl(self) -> np.ndarray:
        """The motor commands last applied, (N, n_actuators) [N m] (a copy; saturated at tau_max)."""
        return self._ctrl.copy()

    def qpos(self) -> np.ndarray:
        """MuJoCo's joint positions of every world, (N, nq) (a copy)."""
        return self._qpos.copy()

    def contact_force_n(self) -> np.ndarray:
        """True normal force of the pen on the paper, shape (N,) [N] (one step behind)."""
        return self._sensor[:, 0].copy()

    def pen_tip_m(self) -> np.ndarray:
        """Slave stylus-tip (pen-ball centre) position in the world frame, (N, 3) [m]."""
        return self._sensor[:, 1:4].copy()

    def master_tip_m(self) -> np.ndarray:
        """Master stylus-tip position in the world frame, (N, 3) [m] (one step behind)."""
        return self._sensor[:, 4:7].copy()

    def master_tip_vel_m_s(self) -> np.ndarray:
        """Master stylus-tip velocity in the world frame, (N, 3) [m/s] (one step behind)."""
        return self._sensor[:, 7:10].copy()

    # ---------------------------------------------------------------- sensors
    def read_encoders(self) -> tuple[np.ndarray, np.ndarray]:
        """Encoder angles (master, slave), each (N, 3) [rad]: true + noise, quantised."""
        theta = self.encoders()
        return theta[:, :3], theta[:, 3:]

    def encoders(self) -> np.ndarray:
        """Encoder angles of both arms as one (N, 6) array [master | slave] [rad]."""
        if self._noise_k >= self._noise.shape[1]:
            self._draw_noise()
        theta = self._qpos[:, self._q6]
        theta[:, 2::3] += theta[:, 1::3]  # theta3 = shoulder + elbow: the forearm's own angle
        theta += self._noise[:, self._noise_k]
        self._noise_k += 1
        if self._inv_res:
            theta *= self._inv_res
            np.rint(theta, out=theta)
            theta *= self.encoder.resolution_rad
        return theta

    def _draw_noise(self) -> None:
        """The next block of every world's encoder noise, (N, _NOISE_BLOCK, 6), from its own stream."""
        std = self.encoder.noise_std_rad
        self._noise = np.stack([r.normal(0.0, std, size=(_NOISE_BLOCK, 6)) for r in self._rngs])
        self._noise_k = 0

    # ------------------------------------------------------------------- step
    def step(self, tau_cmd_m: np.ndarray, tau_cmd_s: np.ndarray, f_hand_m: np.ndarray | None = None) -> None:
        """Advance every world by one control period (1 ms).

        tau_cmd_m, tau_cmd_s: motor torques (N, 3) [N m], saturated at the motor limits.
        f_hand_m: the operator's force on the master's stylus tip, (N, 3) [N], world frame.
        """
        if np.shape(tau_cmd_m) != (self.n, 3) or np.shape(tau_cmd_s) != (self.n, 3):
            raise ValueError(
                f"tau_cmd_m and tau_cmd_s must have shape ({self.n}, 3) in N m, "
                f"got {np.shape(tau_cmd_m)} and {np.shape(tau_cmd_s)}"
            )
        self._tau6[:, :3] = tau_cmd_m
        self._tau6[:, 3:] = tau_cmd_s
        self.step6(self._tau6, f_hand_m)

    def step6(self, tau_cmd: np.ndarray, f_hand_m: np.ndarray | None = None) -> None:
        """``step`` with both arms' torques in one (N, 6) array [master | slave] (the fast path)."""
        ctrl = self._ctrl
        if self._device_on:
            self._device_command(tau_cmd)
        else:
            np.minimum(tau_cmd, self._tau_hi, out=self._tau6)
            np.maximum(self._tau6, self._tau_lo, out=ctrl[:, :6])
        if f_hand_m is None:
            if self._hand_on:  # only step6 and reset write the hand force: zero it once
                ctrl[:, 6:] = 0.0
                self._hand_on = False
        else:
            if np.shape(f_hand_m) != (self.n, 3):
                raise ValueError(f"f_hand_m must have shape ({self.n}, 3) in N, got {np.shape(f_hand_m)}")
            ctrl[:, 6:] = f_hand_m
            self._hand_on = True
        if not math.isfinite(ctrl.sum()):  # one reduction: NaN or inf anywhere
            self._bad_command()
        if self._step_raw(None, 1, 0):  # the C call returns how many worlds failed
            self._batch._check(None, 1)  # raises mujoco.batch.SimulationError naming them
        self.steps += 1
        # NaN fails the comparison too, so one reduction catches both
        if not np.abs(self._qvel).max() <= MAX_SPEED_RAD_S:
            self._diverged()
        if self._record_ink:
            k = self._log_slot()  # first: it may start a new chunk
            self._log_chunks[-1][k] = self._sensor[:, :4]

    def _device_command(self, tau_cmd: np.ndarray) -> None:
        """The real device's path from a command (N, 6) [N m] to the motors and its friction (the ideal skips it).

        Saturation at the motor limits, the amplifier's step (round to the nearest), the loop's
        delay (this command reaches the motors next step), and the Stribeck term: MuJoCo's
        ``frictionloss`` resists at the static level, this term hands back (static - Coulomb)
        (1 - exp(-(v / v_s)^2)) along the motion, so a sliding joint feels Coulomb friction.
        """
        tau = np.clip(tau_cmd, self._tau_lo, self._tau_hi)
        if not math.isfinite(tau.sum()):  # before the delay hides it for a step
            self._ctrl[:, :6] = tau
            self._bad_command()
        if self._rounds6.any():
            tau = np.where(self._rounds6, np.rint(tau / self._res6) * self._res6, tau)
        if self.device.delay_steps:
            self._ctrl[:, :6] = self._pending
            self._pending = tau
        else:
            self._ctrl[:, :6] = tau
        if self._stiction6.any():
            v = self._qvel[:, self._d6]
            self._qfrc[:, self._d6] = self._stiction6 * np.sign(v) * -np.expm1(-((v / self.device.stribeck_rad_s) ** 2))

    def _log_slot(self) -> int:
        """The row of the last log chunk that this step's (force, pen position) goes to (a new chunk when full)."""
        k = self.steps % _LOG_CHUNK
        if k == 0:
            self._log_chunks.append(np.empty((_LOG_CHUNK, self.n, 4), dtype=np.float32))
        return k

    def _bad_command(self) -> None:
        world = int(np.flatnonzero(~np.isfinite(self._ctrl).all(axis=1))[0])
        raise ValueError(f"world {world}: non-finite torque command or hand force at t = {self.time_s:.3f} s (N m, N)")

    def _diverged(self) -> None:
        speed = np.where(np.isfinite(self._qvel), np.abs(self._qvel), np.inf).max(axis=1)
        world = int(np.argmax(speed))
        raise SimulationDiverged(
            f"world {world} diverged at t = {self.time_s:.3f} s: joint speed {speed[world]:.3g} rad/s "
            f"exceeds {MAX_SPEED_RAD_S} rad/s (check the gains and the torque commands)",
            world,
            float(self.time_s),
        )

    # -------------------------------------------------------------------- ink
    def ink(self, world: int) -> Ink:
        """Ink on world ``world``'s paper so far."""
        if not 0 <= world < self.n:
            raise ValueError(f"world = {world} must lie in [0, {self.n - 1}]")
        log = self.pen_log(world)
        hit = log[:, 0] > INK_THRESHOLD_N
        t = np.flatnonzero(hit) * self.dt_s
        return Ink(t_s=t, xy_mm=self.paper_xy_mm(log[hit, 1:4]), force_n=log[hit, 0].astype(float))

    def pen_log(self, world: int) -> np.ndarray:
        """(force [N], pen x, y, z [m]) of one world at every step so far, shape (steps, 4).

        Row k is the state at the start of step k (MuJoCo's sensors run inside the step).
        """
        rows = np.concatenate([c[:, world] for c in self._log_chunks])[1 : self.steps + 1]
        return rows.astype(float)

    def paper_xy_mm(self, tip_world_m: np.ndarray) -> np.ndarray:
        """World positions (..., 3) [m] -> paper coordinates (..., 2) [mm]."""
        cx, cy = self.layout.paper_center
        tip = np.asarray(tip_world_m)
        return np.stack([-(tip[..., 1] - cy), tip[..., 0] - cx], axis=-1) * 1e3


class KernelView:
    """A ``TouchPairWorld``'s buffers and step hooks, for a compiled loop that steps it in place
    (``control.fused``), as ``mujoco.rollout`` takes explicit state arrays.

    Arrays are the world's own (writes go to MuJoCo): ``qpos``, ``qvel``, ``ctrl``, ``sensordata``
    (N, ...) bound to the batch; ``noise`` (N, K, 6) the encoder noise block and ``noise_k`` the next
    row of it; ``log_chunk`` the pen log's current chunk. Constants: ``slave_qpos`` (3,) the slave's
    qpos addresses, ``inv_resolution`` (1 / encoder step, 0: none), ``tau_lo``, ``tau_hi`` (6,)
    [N m], ``device_ideal``, ``records_ink``. Hooks do what ``step6`` does around MuJoCo's step.
    """

    def __init__(self, world: TouchPairWorld) -> None:
        self._w = world
        self.qpos, self.qvel, self.ctrl, self.sensordata = world._qpos, world._qvel, world._ctrl, world._sensor
        self.slave_qpos = world._qs
        self.inv_resolution = world._inv_res
        self.tau_lo, self.tau_hi = world._tau_lo, world._tau_hi
        self.device_ideal = not world._device_on
        self.records_ink = world._record_ink

    @property
    def noise(self) -> np.ndarray:
        return self._w._noise

    @property
    def noise_k(self) -> int:
        return self._w._noise_k

    @noise_k.setter
    def noise_k(self, k: int) -> None:
        self._w._noise_k = k

    @property
    def log_chunk(self) -> np.ndarray:
        return self._w._log_chunks[-1]

    def draw_noise(self) -> None:
        """The next block of encoder noise (``noise`` replaced, ``noise_k`` = 0)."""
        self._w._draw_noise()

    def log_slot(self) -> int:
        """This step's row of the pen log (a new ``log_chunk`` when the last is full)."""
        return self._w._log_slot()

    def clear_hand(self) -> None:
        """Zero the hand force once, as ``step6`` does for a step without one."""
        if self._w._hand_on:
            self._w._ctrl[:, 6:] = 0.0
            self._w._hand_on = False

    def mj_step(self) -> None:
        """MuJoCo's step of every world; ``mujoco.batch.SimulationError`` naming the worlds that failed."""
        w = self._w
        if w._step_raw(None, 1, 0):
            w._batch._check(None, 1)
        w.steps += 1

    def diverged(self) -> None:
        """Raise ``SimulationDiverged`` for the fastest world, as ``step6``'s speed check does."""
        self._w._diverged()

    def bad_command(self) -> None:
        """Raise the ``ValueError`` of ``step6`` for a non-finite command."""
        self._w._bad_command()
