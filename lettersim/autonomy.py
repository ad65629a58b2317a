"""Autonomous writing: a policy replaces the master (the bottom half of the paper's Fig. 7).

Every ``model_period_s`` (20 ms) the policy reads the slave's theta, dtheta and tau_res and
returns the master's theta, dtheta and tau_res predicted 20 ms ahead; the slave's half of the
four-channel law (``control.SlaveController``) follows that reference at 1 kHz, holding it
between updates. Batched over worlds (models, heights, seeds).

``ReplayPolicy`` replays recorded master streams open loop (motion copying): the tool to check
the closed loop itself before a learned model is blamed.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
from tqdm.auto import tqdm

from lettersim._io import atomic_write
from lettersim.checks import check_range
from lettersim.control import ControlDiverged
from lettersim.control.bilateral import SlaveController, common_inertia
from lettersim.control.fused import FusedSlaveLoop, jit_enabled
from lettersim.control.observers import friction_gravity
from lettersim.identified import identified_or_nominal
from lettersim.operator.letters import LETTER_A
from lettersim.operator.teleop import start_pose
from lettersim.params import INK_THRESHOLD_N, DeviceConfig, EncoderConfig, Gains, Timing
from lettersim.sim import SimulationDiverged
from lettersim.sim.world import TouchPairWorld

__all__ = ["WARMUP_S", "Policy", "ReplayPolicy", "Trial", "run_autonomous", "run_without_diverged"]

WARMUP_S = 0.4  # s the slave holds its pose at a letter's start while the LSTM settles (not in the paper)


class Policy(Protocol):
    """What the autonomous loop needs from a model (batched over N worlds)."""

    def reset(self, n: int) -> None: ...

    def step(self, theta_s: np.ndarray, dtheta_s: np.ndarray, tau_s: np.ndarray) -> np.ndarray:
        """Slave state (N, 3) each -> the master's (theta, dtheta, tau_res) 20 ms ahead, (N, 9)."""
        ...


class ReplayPolicy:
    """Replays recorded master streams (N demos at the model period): open-loop motion copy."""

    def __init__(self, demos) -> None:
        self.streams = np.stack([np.concatenate([d.theta_m, d.dtheta_m, d.tau_res_m], axis=1) for d in demos])
        self.k = 0

    def reset(self, n: int) -> None:
        if n != len(self.streams):
            raise ValueError(f"ReplayPolicy holds {len(self.streams)} streams, the loop has {n} worlds")
        self.k = 0

    def step(self, theta_s, dtheta_s, tau_s) -> np.ndarray:
        self.k += 1
        return self.streams[:, min(self.k, self.streams.shape[1] - 1)]


@dataclass(frozen=True, eq=False)
class Trial:
    """One autonomous run: the ink on the paper and the 20 ms logs. Arrays (T, ...) per world."""

    paper_height_mm: float
    ink_xy_mm: np.ndarray  # (K, 2) paper coordinates
    ink_force_n: np.ndarray  # (K,)
    ink_t_s: np.ndarray  # (K,) when each ink sample was laid [s]
    reference_strokes_mm: np.ndarray  # (S, 2, 2) what the letter should be
    t_s: np.ndarray  # (T,) model ticks
    slave: np.ndarray  # (T, 9) theta, dtheta, tau_res the policy read
    reference: np.ndarray  # (T, 9) what the policy returned
    contact_force_n: np.ndarray  # (T,) true pen force at the ticks

    def save(self, path: str | Path) -> Path:
        """Write an ``.npz`` atomically (ink_xy_mm, ink_force_n, paper_height_mm, reference_strokes_mm, logs)."""
        arrays = {k: np.asarray(v) for k, v in self.__dict__.items()}

        def write(tmp: str) -> None:
            with open(tmp, "wb") as f:
                np.savez_compressed(f, **arrays)

        return atomic_write(Path(path).with_suffix(".npz"), write)


def run_autonomous(
    policy: Policy,
    heights_mm,
    duration_s: float = 45.0,
    *,
    theta0: np.ndarray | None = None,
    reference_strokes_mm: np.ndarray | None = None,
    seed: int = 0,
    world_ids=None,
    control_slave=None,
    control_master=None,
    gains: Gains = Gains(),
    timing: Timing = Timing(),
    encoder: EncoderConfig = EncoderConfig(),
    height_change: tuple[float, float] | None = None,
    letter_s: float | None = 15.0,
    warmup_s: float = WARMUP_S,
    progress: bool = True,
    jit: bool | None = None,
    nthread: int | None = None,
    device: DeviceConfig | str = DeviceConfig(),
) -> list[Trial]:
    """Let ``policy`` write on paper at ``heights_mm`` (N,) for ``duration_s``; one Trial per world.

    theta0 (N, 3) or (3,): the slave's start pose [rad]; default ``start_pose(heights_mm)``, the
    demonstrations' start, hovering over the first stroke of A. reference_strokes_mm (S, 2, 2) or
    (N, S, 2, 2): the letter to score against; default the letter A (``LETTER_A.strokes_mm``).
    control_slave / control_master: the DOB/RFOB parameters (the inertia of the law is their mean,
    as in teleoperation); world_ids (N,): the worlds' encoder-noise streams (default 0..N-1; world i's
    noise depends on (seed, world_ids[i]) only). A world's run is bit for bit the same alone (with
    its id) as in any batch: the world, the slave control and the policy (``models.CellNet``) do
    no arithmetic across worlds. height_change: (time_s, new_height_mm) applied to every world.
    letter_s: every ``letter_s`` seconds the policy starts a new letter (``policy.reset``: its
    memory cleared, as at the start of a demonstration, which is one 15 s letter); None: never.
    warmup_s: for this long after every start the policy reads the slave but the slave holds the
    pose it started the letter in. A zeroed LSTM's first outputs are a transient (PLT's first
    theta3 is 0.17 rad off): applied, they kick the arm off the demonstrations' path at once.
    jit: run each 1 ms step's control and sensing as one compiled call (``control.fused``), or
    not (the NumPy reference); the Trials are bit-identical either way. Default: compiled unless
    ``LETTERSIM_NO_JIT=1`` (or numba is missing). device: the simulated hardware's imperfections
    (``DeviceConfig`` or a preset's name, ``TouchPairWorld``); a non-ideal one runs on NumPy.
    """
    check_range("duration_s", duration_s, timing.model_period_s, 600.0, "s")
    if letter_s is not None:
        check_range("letter_s", letter_s, timing.model_period_s, 600.0, "s")
    check_range("warmup_s", warmup_s, 0.0, 5.0, "s")
    heights = np.atleast_1d(np.asarray(heights_mm, dtype=float))
    n = len(heights)
    if control_slave is None or control_master is None:
        control_master, control_slave = identified_or_nominal()
    if theta0 is None:
        theta0 = start_pose(heights)
    if reference_strokes_mm is None:
        reference_strokes_mm = LETTER_A.strokes_mm
    world_ids = range(n) if world_ids is None else world_ids
    world = TouchPairWorld(n, heights, encoder=encoder, seed=seed, world_ids=world_ids, nthread=nthread, device=device)
    theta0 = np.broadcast_to(np.asarray(theta0, dtype=float), (n, 3)).copy()
    world.reset(heights, theta0=theta0)
    ctl = SlaveController(control_slave, gains, timing, n, j_nominal=common_inertia(control_master, control_slave))
    th = world.encoders()
    zero = np.zeros((n, 3))
    ctl.reset(th[:, 3:], friction_gravity(th[:, 3:], zero, control_slave))
    hold_m = friction_gravity(world.theta_true()[0], zero, world.master)  # the idle master stays put
    every = int(round(timing.model_period_s / timing.control_period_s))
    steps = int(round(duration_s / timing.control_period_s))
    ticks = -(-steps // every)
    letter_ticks = ticks + 1 if letter_s is None else int(round(letter_s / timing.model_period_s))
    warmup_ticks = int(round(warmup_s / timing.model_period_s))
    if warmup_ticks >= letter_ticks:
        raise ValueError(f"warmup_s = {warmup_s} s must be shorter than letter_s = {letter_s} s")
    log_s = np.empty((ticks, n, 9))
    log_r = np.empty((ticks, n, 9))
    log_f = np.empty((ticks, n))
    policy.reset(n)
    tau = np.zeros((n, 6))
    tau[:, :3] = hold_m
    changed = height_change is None
    ref = None
    # the fused loop (one compiled call per 1 ms) or the NumPy reference: the same bits
    use_jit = jit_enabled(encoder.resolution_rad, jit, device_ideal=world.device.ideal)
    fused = FusedSlaveLoop(world, ctl, th[:, 3:], hold_m) if use_jit else None
    for k in tqdm(range(steps), desc=f"writing alone in {n} worlds", disable=not progress, mininterval=0.5):
        on_tick = k % every == 0  # the policy runs every model period; its output is held in between
        if fused is None:
            st = ctl.sense(th[:, 3:])
        else:
            fused.sense(act=not on_tick)
        if on_tick:
            if fused is not None:
                st = fused.state()
            tick = k // every
            if tick and tick % letter_ticks == 0:
                policy.reset(n)
            if tick % letter_ticks == 0:
                hold = np.concatenate([st.theta, zero, zero], axis=1)
            ref = policy.step(st.theta, st.dtheta, st.tau_res)
            if tick % letter_ticks < warmup_ticks:
                ref = hold
            log_s[tick] = np.concatenate([st.theta, st.dtheta, st.tau_res], axis=1)
            log_r[tick] = ref
            log_f[tick] = world.contact_force_n()
            if fused is not None:
                fused.act(ref)
        if fused is None:
            tau[:, 3:] = ctl.act(st, ref)
            world.step6(tau)
            th = world.encoders()
        else:
            fused.step()
        if not changed and world.time_s >= height_change[0]:
            world.set_paper_height(height_change[1])
            changed = True
    if fused is not None:
        fused.finish()
    strokes = np.asarray(reference_strokes_mm, dtype=float)
    strokes = np.broadcast_to(strokes, (n,) + strokes.shape[-3:])
    trials = []
    for i in range(n):
        log = world.pen_log(i)
        ink = log[:, 0] > INK_THRESHOLD_N
        trials.append(
            Trial(
                paper_height_mm=float(heights[i]),
                ink_xy_mm=world.paper_xy_mm(log[ink, 1:4]),
                ink_force_n=log[ink, 0],
                ink_t_s=np.flatnonzero(ink) * timing.control_period_s,
                reference_strokes_mm=np.array(strokes[i]),
                t_s=np.arange(ticks) * timing.model_period_s,
                slave=log_s[:, i],
                reference=log_r[:, i],
                contact_force_n=log_f[:, i],
            )
        )
    return trials


def run_without_diverged(run: Callable[[list[int]], Sequence], n: int, on_diverged=None) -> tuple[dict, dict]:
    """``run(worlds)`` on worlds 0 .. n-1; where a world's loop diverges (``ControlDiverged``,
    ``SimulationDiverged`` naming it), that world stops and the batch runs again without it, as a
    world's run is the same in any batch. Returns ({world: what run gave it}, {world: t_s it diverged}).
    ``on_diverged(world, t_s)`` is called for each one lost (a warning, a record).
    """
    alive, diverged, got = list(range(n)), {}, []
    while alive:
        try:
            got = run(alive)
            break
        except (ControlDiverged, SimulationDiverged) as e:
            if e.world is None:
                raise
            i = alive.pop(e.world)
            diverged[i] = e.t_s
            if on_diverged is not None:
                on_diverged(i, e.t_s)
    return dict(zip(alive, got, strict=True)), diverged
