"""Peer check: fit the same recordings with MuJoCo's own toolbox, ``mujoco.sysid``.

``mujoco.sysid`` identifies a MuJoCo model by simulation error: it replays the recorded
torque commands open-loop on a candidate model and adjusts the model's parameters until
the simulated joint angles match the encoders. It needs a MuJoCo model of the robot, so
this peer starts from our MJCF builder with the *guessed* parameters (SYSID_GUESS) and
frees, per arm: the three joints' armature, joint 1's damping and the centres of mass of
the upper arm and the forearm (masses and lengths as on the data sheet). Table II's
quantities are then read off the fitted model (``effective_params`` on the *fitted* model:
J at the nominal pose, D, gc by eqs. 6-7).

Two differences from our least squares, so read the comparison with them in mind: the
peer knows the arm's structure (it fits a model of the same form as the simulated one), and
it fits angles by simulation, not torques by regression. Open-loop replay drifts (the upper
arm above horizontal is unstable), so the recordings are cut into short chunks, each
started from the state that our pre-processing estimates from the encoders.

Needs ``mujoco[sysid]`` (absl-py, pyyaml, tabulate, ...); ``available()`` tells.
"""

from __future__ import annotations

import io
import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from lettersim.params import ArmParams
from lettersim.sim.touch import PairLayout, build_pair_model, device_to_joint, effective_params, pair_xml
from lettersim.sysid.experiments import SYSID_GUESS, SYSID_PAPER_HEIGHT_MM, Recording
from lettersim.sysid.identify import derivatives, lowpass

__all__ = ["PeerConfig", "PeerResult", "available", "peer_identify"]

ARMS = ("master", "slave")
# (parameter, unit scale, lower, upper): values are optimised in these units so that all are O(1-100)
_FREE = (
    ("armature", 1e-3, (0.01, 0.01, 0.01), (5.0, 5.0, 5.0)),  # [1e-3 kg m^2] per joint
    ("damping", 1e-3, (0.0,), (50.0,)),  # joint 1 [1e-3 N m s/rad]
    ("c_upper", 1e-3, (0.0,), (80.0,)),  # upper arm's centre of mass from the shoulder [mm]
    ("c_fore", 1e-3, (60.0,), (160.0,)),  # forearm's centre of mass below the elbow [mm]
)


def available() -> bool:
    """True if ``mujoco.sysid`` and its extra dependencies import."""
    try:
        from mujoco import sysid

        return hasattr(sysid, "optimize")
    except ImportError:  # pragma: no cover - depends on the environment
        return False


@dataclass(frozen=True)
class PeerConfig:
    """How the recordings are cut and how long the optimiser may run."""

    chunk_s: float = 0.2  # open-loop replay per chunk: the upper arm falls with a ~0.3 s time constant
    max_chunks_per_window: int = 6
    residual_scale_rad: float = 1e-3  # angle error that counts as one unit of residual
    state_cutoff_rad_s: float = 200.0  # LPF for the chunks' initial angle and velocity (above the 60 rad/s lines)
    max_iters: int = 30

    def __post_init__(self) -> None:
        if not 0.02 <= self.chunk_s <= 2.0:
            raise ValueError(f"chunk_s = {self.chunk_s!r} s; allowed: [0.02, 2] s")
        if not 1 <= self.max_chunks_per_window <= 100:
            raise ValueError(f"max_chunks_per_window = {self.max_chunks_per_window!r}; allowed: [1, 100]")
        if not 1 <= self.max_iters <= 500:
            raise ValueError(f"max_iters = {self.max_iters!r}; allowed: [1, 500]")


@dataclass(frozen=True, eq=False)
class PeerResult:
    """The peer's Table II parameters per arm, and what it cost."""

    master: ArmParams
    slave: ArmParams
    n_chunks: int
    n_params: int
    seconds: float
    rms_angle_error_rad: tuple[float, float]  # before and after the fit, over all chunks
    log: str = ""  # the optimiser's iteration log

    def arm(self, arm: str) -> ArmParams:
        return self.master if arm == "master" else self.slave


def _guess_spec() -> tuple[mujoco.MjSpec, dict[str, np.ndarray]]:
    """The MJCF of the pair built from the guessed parameters, and its free values per arm."""
    model = build_pair_model(SYSID_GUESS, SYSID_GUESS, height_mm=SYSID_PAPER_HEIGHT_MM)
    arm = {}
    for a in ARMS:
        dofs = [model.joint(f"{a}_j{j + 1}").dofadr[0] for j in range(3)]
        arm[a] = model.dof_armature[dofs].copy()
    xml = pair_xml(SYSID_GUESS, SYSID_GUESS, arm["master"], arm["slave"], PairLayout(), SYSID_PAPER_HEIGHT_MM)
    spec = mujoco.MjSpec.from_string(xml)
    start = {}
    for a in ARMS:
        start[f"{a}_armature"] = arm[a]
        start[f"{a}_damping"] = np.array([spec.joint(f"{a}_j1").damping[0]])
        start[f"{a}_c_upper"] = np.array([spec.body(f"{a}_upper").ipos[0]])
        start[f"{a}_c_fore"] = np.array([-spec.body(f"{a}_fore").ipos[2]])
    return spec, start


def _modifier(arm: str, what: str, scale: float):
    def apply(spec: mujoco.MjSpec, p) -> None:
        v = np.asarray(p.value, dtype=float) * scale
        if what == "armature":
            for j in range(3):
                spec.joint(f"{arm}_j{j + 1}").armature = float(v[j])
        elif what == "damping":
            spec.joint(f"{arm}_j1").damping[0] = float(v[0])
        elif what == "c_upper":
            spec.body(f"{arm}_upper").ipos = [float(v[0]), 0.0, 0.0]
        else:
            spec.body(f"{arm}_fore").ipos = [0.0, 0.0, -float(v[0])]

    return apply


def _chunks(recs: Sequence[Recording], cfg: PeerConfig) -> tuple[list[tuple[Recording, int]], int]:
    """(recording, first sample) of every chunk, and the chunk length in samples."""
    n = round(cfg.chunk_s / recs[0].period_s)
    out = []
    for rec in recs:
        for a, b in rec.windows:
            starts = list(range(a, b - n, n))[: cfg.max_chunks_per_window]
            out += [(rec, s) for s in starts]
    if not out:
        raise ValueError(f"no window of the recordings is longer than chunk_s = {cfg.chunk_s} s: lower chunk_s")
    return out, n


def peer_identify(recs: Sequence[Recording], cfg: PeerConfig = PeerConfig()) -> PeerResult:
    """Fit both arms' MuJoCo parameters to the recordings with ``mujoco.sysid``; return Table II values."""
    if not available():
        raise ImportError("mujoco.sysid needs the mujoco[sysid] extra: pip install 'mujoco[sysid]==4.0.0'")
    from mujoco import sysid

    t0 = time.perf_counter()
    spec, start = _guess_spec()
    model0 = spec.compile()
    params = sysid.ParameterDict()
    for a in ARMS:
        for what, scale, lo, hi in _FREE:
            key = f"{a}_{what}"
            params.add(
                sysid.Parameter(key, start[key] / scale, np.array(lo), np.array(hi), modifier=_modifier(a, what, scale))
            )
    chunks, n = _chunks(recs, cfg)
    names = [f"{a}_j{j + 1}_qpos" for a in ARMS for j in range(3)]
    qadr = np.array([model0.joint(f"{a}_j{j + 1}").qposadr[0] for a in ARMS for j in range(3)])
    vadr = np.array([model0.joint(f"{a}_j{j + 1}").dofadr[0] for a in ARMS for j in range(3)])
    t = np.arange(n) * recs[0].period_s
    initial, controls, measured = [], [], []
    cache = {}
    for rec, s in chunks:
        if rec.name not in cache:
            q = np.concatenate([device_to_joint(rec.theta[:, :3]), device_to_joint(rec.theta[:, 3:])], axis=1)
            qf = lowpass(q, cfg.state_cutoff_rad_s, rec.period_s)
            cache[rec.name] = (q, qf, derivatives(qf, rec.period_s)[0])
        q, qf, dq = cache[rec.name]
        qpos, qvel = np.zeros(model0.nq), np.zeros(model0.nv)
        qpos[qadr], qvel[vadr] = qf[s], dq[s]
        initial.append(sysid.create_initial_state(model0, qpos, qvel))
        ctrl = np.zeros((n, model0.nu))
        ctrl[:, :6] = rec.tau_cmd[s : s + n]  # motors [master 1-3 | slave 1-3]; the hand (3 more) is idle
        controls.append(sysid.TimeSeries(t, ctrl))
        measured.append(sysid.TimeSeries.from_names(t, q[s : s + n], model0, names))
    absl = logging.getLogger("absl")
    level = absl.level
    absl.setLevel(logging.ERROR)  # it warns, per chunk, that angles are not among the model's sensors
    try:
        seqs = sysid.ModelSequences(
            "touch_pair",
            spec,
            [f"c{i}" for i in range(len(chunks))],
            initial,
            controls,
            measured,
            allow_missing_sensors=True,
        )
    finally:
        absl.setLevel(level)
    scale = cfg.residual_scale_rad

    def residual(params_, pred, meas, model, return_pred_all, state=None, **_):
        # predicted row k is the state after step k; measured row k + 1 is the encoder reading then
        pred_q = state[: n - 1, 1 + qadr]
        meas_q = meas.data[1:]
        mapping = meas.signal_mapping
        res = (meas_q - pred_q) / scale
        return res, sysid.TimeSeries(t[1:], pred_q, mapping), sysid.TimeSeries(t[1:], meas_q, mapping)

    residual_fn = sysid.build_residual_fn(models_sequences=[seqs], modify_residual=residual)
    x0 = params.as_vector()

    def rms(x):
        r, _, _ = residual_fn(x, params)
        return float(np.sqrt(np.mean(np.concatenate(r) ** 2)) * scale)

    before = rms(x0)
    log = io.StringIO()  # the optimiser's iteration log, kept in the result
    opt, _ = sysid.optimize(params, residual_fn, optimizer="mujoco", verbose=False, max_iters=cfg.max_iters, output=log)
    after = rms(opt.as_vector())
    fitted = sysid.apply_param_modifiers(opt, spec)
    out = {a: effective_params(fitted, a).params for a in ARMS}
    return PeerResult(
        out["master"],
        out["slave"],
        len(chunks),
        int(x0.size),
        time.perf_counter() - t0,
        (before, after),
        log.getvalue(),
    )
