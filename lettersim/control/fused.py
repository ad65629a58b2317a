"""The autonomous loop's 1 ms of NumPy work fused into one compiled call (numba), bit for bit.

Per 1 ms step ``run_autonomous`` reads the encoders (``TouchPairWorld.encoders``), runs the
slave's pseudo-derivative, DOB and RFOB (``SlaveController.sense``), the slave law of eq. 3
(``SlaveController.act``), saturates the torques and checks the speeds (``TouchPairWorld.step6``):
about thirty small NumPy calls on (N, 3) arrays, several times MuJoCo's own time per world.
``FusedSlaveLoop`` does the same arithmetic, in the same order on the same float64 values,
in one numba kernel per step: the results are bit-identical to the NumPy path (no fastmath,
so no reassociation or FMA contraction; tests/test_fused.py runs a written letter both ways).

sin and cos: numba calls the C library's, NumPy may use its own SIMD versions. The angles
they take are encoder readings, whole multiples of the encoder's resolution, so
``trig_matches_numpy`` compares the two on every such angle in [-4 pi, 4 pi] (far beyond the
joints' ranges); where any differs, or the encoder does not quantise, the loop stays on NumPy.

Set ``LETTERSIM_NO_JIT=1`` for the NumPy path (the reference); without numba it is the only one.
"""

from __future__ import annotations

import math
import os
from functools import lru_cache

import numpy as np

from lettersim.control.bilateral import MAX_DTHETA_RAD_S, ArmState, SlaveController, _check_speed
from lettersim.sim.world import MAX_SPEED_RAD_S, KernelView, TouchPairWorld

try:
    import numba
except ImportError:  # numba is a requirement; without it the NumPy path runs
    numba = None

__all__ = ["FusedSlaveLoop", "jit_enabled", "trig_matches_numpy"]

# flags of one kernel call
POST = 1  # finish the MuJoCo step just taken (speed check, pen log) and read the encoders
LOG = 2  # log (force, pen position) of that step
SENSE = 4  # the slave's state from the encoders (pseudo-derivative, DOB, RFOB) and its speed check
ACT = 8  # the slave law on the held reference, saturated: the motor commands
# what the kernel found (0: all well)
SIM_DIVERGED, CONTROL_DIVERGED, BAD_COMMAND = 1, 2, 3

# columns of the (N, 45) state, 3 joints each; REF is the held (theta, dtheta, tau_res) reference
TH, DTH, PD_U, PD_Y, DOB_U, DOB_Y, TAU_DIS, RF_U, RF_Y, TAU_RES, TAU_CMD, TAU_M, REF = range(0, 37, 3)
N_STATE = REF + 9
# entries of the parameter vector
(P_PD, P_DOB, P_RF) = (0, 3, 6)  # (b0, b1, a1) of each first-order filter
P_KP, P_KD, P_HALF_KF, P_INV_RES, P_RES, P_MAX_QVEL, P_MAX_DTHETA, P_SHARED = range(9, 17)
P_JG_DOB, P_JG_RF, P_JS2, P_FG, P_TAU_MAX, P_HI, P_LO = 17, 20, 23, 26, 30, 33, 39
N_PARAMS = 45


def _min(a: float, b: float) -> float:
    """np.minimum on two floats: NaN in either gives NaN."""
    return a if (a <= b or a != a) else b


def _max(a: float, b: float) -> float:
    """np.maximum on two floats: NaN in either gives NaN."""
    return a if (a >= b or a != a) else b


def _first_order(p, k: int, u: float, u_prev: float, y_prev: float) -> float:
    """_FirstOrder.step: b0 u + b1 u[k-1] - a1 y[k-1], in NumPy's order."""
    return p[k] * u + p[k + 1] * u_prev - p[k + 2] * y_prev


def _observer(s, p, i: int, j: int, dth: float, jg: int, f: int, u_col: int, y_col: int) -> float:
    """DisturbanceObserver.step (DOB or RFOB) on joint j of world i: low-passed (tau_cmd + Jg dth) less Jg dth,
    in NumPy's order; ``jg`` and ``f`` index its gains and filter in ``p``, its filter's last input and
    output are kept in the state's columns ``u_col`` and ``y_col``."""
    jgd = p[jg + j] * dth
    u = s[i, TAU_CMD + j] + jgd
    y = _first_order(p, f, u, s[i, u_col + j], s[i, y_col + j])
    s[i, u_col + j], s[i, y_col + j] = u, y
    return y - jgd


def _kernel(qpos, qvel, ctrl, sensor, noise, nk, chunk, kc, s, p, qs, flags):
    """One 1 ms step on (N, ...) arrays in place; returns 0, or what diverged (nothing after it is done)."""
    n = s.shape[0]
    if flags & POST:
        # TouchPairWorld.step6 after mj_step: NaN fails the comparison too
        for i in range(n):
            for j in range(qvel.shape[1]):
                if not abs(qvel[i, j]) <= p[P_MAX_QVEL]:
                    return SIM_DIVERGED
        if flags & LOG:
            for i in range(n):
                for c in range(4):
                    chunk[kc, i, c] = sensor[i, c]
        # TouchPairWorld.encoders, the slave's half: theta3 = shoulder + elbow, + noise, quantised
        inv, res = p[P_INV_RES], p[P_RES]
        for i in range(n):
            t1 = qpos[i, qs[1]]
            th0 = qpos[i, qs[0]] + noise[i, nk, 3]
            th1 = t1 + noise[i, nk, 4]
            th2 = (qpos[i, qs[2]] + t1) + noise[i, nk, 5]
            if inv != 0.0:
                th0 = np.rint(th0 * inv) * res
                th1 = np.rint(th1 * inv) * res
                th2 = np.rint(th2 * inv) * res
            s[i, TH], s[i, TH + 1], s[i, TH + 2] = th0, th1, th2
    if flags & SENSE and _sense(s, p):
        return CONTROL_DIVERGED
    if flags & ACT and not _act(ctrl, s, p):
        return BAD_COMMAND
    return 0


def _sense(s, p) -> bool:
    """ArmEstimator.sense: pseudo-derivative, DOB, (RFOB), less friction and gravity (eqs. 5-7); too fast?"""
    n = s.shape[0]
    too_fast = False
    for i in range(n):
        for j in range(3):
            th = s[i, TH + j]
            dth = _first_order(p, P_PD, th, s[i, PD_U + j], s[i, PD_Y + j])
            s[i, PD_U + j], s[i, PD_Y + j], s[i, DTH + j] = th, dth, dth
            dis = _observer(s, p, i, j, dth, P_JG_DOB, P_DOB, DOB_U, DOB_Y)
            s[i, TAU_DIS + j] = dis
            if p[P_SHARED] == 0.0:
                dis = _observer(s, p, i, j, dth, P_JG_RF, P_RF, RF_U, RF_Y)
            s[i, TAU_RES + j] = dis
            if not abs(dth) <= p[P_MAX_DTHETA]:  # NaN fails too
                too_fast = True
        s3 = np.sin(s[i, TH + 2])
        s[i, TAU_RES] -= p[P_FG] * s[i, DTH]
        s[i, TAU_RES + 1] -= p[P_FG + 1] * np.cos(s[i, TH + 1]) + p[P_FG + 2] * s3
        s[i, TAU_RES + 2] -= p[P_FG + 3] * s3
    return too_fast


def _act(ctrl, s, p) -> bool:
    """SlaveController.act and ArmEstimator.actuate, then TouchPairWorld.step6's saturation; all finite?"""
    n = s.shape[0]
    finite = True
    for i in range(n):
        for j in range(3):
            pos = p[P_KP] * (s[i, REF + j] - s[i, TH + j]) + p[P_KD] * (s[i, REF + 3 + j] - s[i, DTH + j])
            ref = p[P_JS2 + j] * pos - p[P_HALF_KF] * (s[i, REF + 6 + j] + s[i, TAU_RES + j])
            tau = ref + s[i, TAU_DIS + j]
            tau = _max(_min(tau, p[P_TAU_MAX + j]), -p[P_TAU_MAX + j])
            s[i, TAU_CMD + j] = tau
            ctrl[i, j] = _max(_min(s[i, TAU_M + j], p[P_HI + j]), p[P_LO + j])
            ctrl[i, 3 + j] = _max(_min(tau, p[P_HI + 3 + j]), p[P_LO + 3 + j])
        for c in range(ctrl.shape[1]):
            if not math.isfinite(ctrl[i, c]):
                finite = False
    return finite


def _trig(x, out):
    for i in range(x.shape[0]):
        out[0, i] = np.sin(x[i])
        out[1, i] = np.cos(x[i])


if numba is not None:
    try:  # compiled once, then loaded from __pycache__ (or numba's user cache folder)
        _jit = numba.njit(cache=True, fastmath=False, error_model="numpy")
        _jit(_trig)
    except RuntimeError:  # no writable cache folder: compile in every process
        _jit = numba.njit(cache=False, fastmath=False, error_model="numpy")
    _min, _max, _first_order, _observer = _jit(_min), _jit(_max), _jit(_first_order), _jit(_observer)
    _sense, _act, _kernel, _trig = _jit(_sense), _jit(_act), _jit(_kernel), _jit(_trig)


@lru_cache(maxsize=8)
def trig_matches_numpy(resolution_rad: float) -> bool:
    """Whether the kernel's sin and cos equal NumPy's on every encoder angle k * resolution in [-4 pi, 4 pi]."""
    if numba is None or not resolution_rad > 0:
        return False
    k = math.ceil(4 * math.pi / resolution_rad)
    theta = np.arange(-k, k + 1) * resolution_rad
    out = np.empty((2, len(theta)))
    _trig(theta, out)
    return bool(np.array_equal(out[0], np.sin(theta)) and np.array_equal(out[1], np.cos(theta)))


def jit_enabled(resolution_rad: float, jit: bool | None = None, device_ideal: bool = True) -> bool:
    """Whether the fused loop runs for an encoder of ``resolution_rad`` on a device (ideal or not).

    ``jit`` None: where it can (numba there, sin/cos as NumPy's, the ideal device) unless
    ``LETTERSIM_NO_JIT=1``; False: never; True: always (``RuntimeError`` where it cannot).
    A non-ideal device (``DeviceConfig``: torque step, delay, Stribeck friction) runs on NumPy:
    the kernel writes the motor commands itself and models none of those.
    """
    if jit is None and os.environ.get("LETTERSIM_NO_JIT", "0") not in ("", "0", "false", "False"):
        return False
    if jit is False:
        return False
    if not device_ideal:
        if jit:
            raise RuntimeError(
                "the fused loop cannot run: it models the ideal device only (no torque step, delay or "
                "Stribeck friction); use jit=None or False"
            )
        return False
    can = trig_matches_numpy(float(resolution_rad))
    if jit and not can:
        why = "numba is not installed" if numba is None else "its sin/cos differ from NumPy's here"
        if numba is not None and not resolution_rad > 0:
            why = "the encoder does not quantise (resolution_rad = 0)"
        raise RuntimeError(f"the fused loop cannot run: {why}; use jit=None or False")
    return can


class FusedSlaveLoop:
    """``SlaveController`` on ``TouchPairWorld``'s slave, the master held by ``tau_master`` (N, 3).

    Takes over both objects' state from where they are (the controller reset, the encoders just
    read, the slave's reading ``theta_s``) and hands it back in ``finish``. Per 1 ms step:
    ``sense`` (with ``act=True`` the slave law on the held reference too); on policy ticks
    ``state`` and ``act(reference)`` instead; then ``step`` (MuJoCo). Raises what the NumPy path
    raises, with its messages, at the same point of the step.
    """

    def __init__(self, world: TouchPairWorld, ctl: SlaveController, theta_s: np.ndarray, tau_master: np.ndarray):
        est = ctl.s
        kv = KernelView(world)
        if not kv.device_ideal:
            raise ValueError(
                "FusedSlaveLoop models the ideal device only; this world's device is not (see jit_enabled)"
            )
        if len(est.params) != 1:
            raise ValueError(f"FusedSlaveLoop runs one slave arm per world, the controller has {len(est.params)}")
        self.world, self.ctl = world, ctl
        kv.clear_hand()  # as step6 without a hand force
        s = np.zeros((world.n, N_STATE))
        s[:, TH : TH + 3] = theta_s
        s[:, PD_U : PD_U + 3], s[:, PD_Y : PD_Y + 3] = est.pd.u, est.pd.y
        lpf = est.dob.lpf
        s[:, DOB_U : DOB_U + 3], s[:, DOB_Y : DOB_Y + 3] = lpf.u, lpf.y
        s[:, TAU_DIS : TAU_DIS + 3] = est.dob.tau_dis
        rf = est.dob if est.rfob is None else est.rfob
        s[:, RF_U : RF_U + 3], s[:, RF_Y : RF_Y + 3] = rf.lpf.u, rf.lpf.y
        s[:, TAU_CMD : TAU_CMD + 3] = est.tau_cmd
        s[:, TAU_M : TAU_M + 3] = tau_master
        self.s, self.ref = s, s[:, REF:]
        p = np.zeros(N_PARAMS)
        for k, f in ((P_PD, est.pd), (P_DOB, lpf), (P_RF, rf.lpf)):
            p[k : k + 3] = f.b0, f.b1, f.a1
        g = ctl.gains
        p[P_KP], p[P_KD], p[P_HALF_KF] = g.kp, g.kd, 0.5 * g.kf
        p[P_INV_RES], p[P_RES] = kv.inv_resolution, world.encoder.resolution_rad
        p[P_MAX_QVEL], p[P_MAX_DTHETA] = MAX_SPEED_RAD_S, MAX_DTHETA_RAD_S
        p[P_SHARED] = 1.0 if est.rfob is None else 0.0
        p[P_JG_DOB : P_JG_DOB + 3], p[P_JG_RF : P_JG_RF + 3] = est.dob.jg, rf.jg
        p[P_JS2 : P_JS2 + 3], p[P_FG : P_FG + 4] = ctl.js2, est.coeffs[0]
        p[P_TAU_MAX : P_TAU_MAX + 3] = est.tau_max
        p[P_HI : P_HI + 6], p[P_LO : P_LO + 6] = kv.tau_hi, kv.tau_lo
        self.p = p
        self.qs = np.asarray(kv.slave_qpos, dtype=np.int64)
        self._log = LOG if kv.records_ink else 0
        self._dt = ctl.timing.control_period_s
        self._stepped = False  # a MuJoCo step waits for its speed check, log and encoder read
        self._post = POST | self._log
        self.kv = kv
        self._args = [kv.qpos, kv.qvel, kv.ctrl, kv.sensordata, kv.noise, 0, kv.log_chunk, 0, s, self.p, self.qs, 0]

    def _run(self, flags: int) -> None:
        kv, args = self.kv, self._args
        if self._stepped:
            flags |= self._post
            if self._log:
                args[7] = kv.log_slot()
                args[6] = kv.log_chunk
            if kv.noise_k >= kv.noise.shape[1]:
                kv.draw_noise()
                args[4] = kv.noise
            args[5] = kv.noise_k
        args[11] = flags
        code = _kernel(*args)
        if self._stepped:
            kv.noise_k += 1
            self._stepped = False
        if flags & SENSE:
            self.ctl.steps += 1
        if code:
            self._raise(code)

    def _raise(self, code: int) -> None:
        """The NumPy path's exception for what the kernel found."""
        if code == SIM_DIVERGED:
            self.kv.diverged()
        if code == CONTROL_DIVERGED:
            _check_speed(self.s[:, DTH : DTH + 3], self.ctl.gains, self.ctl.steps * self._dt, "slave")
        if code == BAD_COMMAND:
            self.kv.bad_command()

    def sense(self, act: bool) -> None:
        """Finish the last step (speed check, pen log, encoders), then the slave's state; ``act``: and its command."""
        self._run(SENSE | ACT if act else SENSE)

    def state(self) -> ArmState:
        """The slave's (theta, dtheta, tau_res), (N, 3) each: copies, as the NumPy path's are fresh arrays."""
        s = self.s
        return ArmState(s[:, TH : TH + 3].copy(), s[:, DTH : DTH + 3].copy(), s[:, TAU_RES : TAU_RES + 3].copy())

    def act(self, reference: np.ndarray) -> None:
        """Hold ``reference`` (N, 9) from now on and apply the slave law to it."""
        self.ref[:] = reference
        self._run(ACT)

    def step(self) -> None:
        """MuJoCo's step of every world (``TouchPairWorld.step6`` after its checks)."""
        self.kv.mj_step()
        self._stepped = True

    def finish(self) -> None:
        """End the last step as the NumPy path does (speed check, pen log, encoders); hand the state back."""
        if self._stepped:
            self._run(0)
        est, s = self.ctl.s, self.s
        est.pd.u, est.pd.y = s[:, PD_U : PD_U + 3].copy(), s[:, PD_Y : PD_Y + 3].copy()
        est.dob.lpf.u, est.dob.lpf.y = s[:, DOB_U : DOB_U + 3].copy(), s[:, DOB_Y : DOB_Y + 3].copy()
        est.dob.tau_dis = s[:, TAU_DIS : TAU_DIS + 3].copy()
        if est.rfob is not None:
            est.rfob.lpf.u, est.rfob.lpf.y = s[:, RF_U : RF_U + 3].copy(), s[:, RF_Y : RF_Y + 3].copy()
        est.tau_cmd = s[:, TAU_CMD : TAU_CMD + 3].copy()
