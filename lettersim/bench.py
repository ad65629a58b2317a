"""Benchmarks, printed as one JSON line each by ``python -m lettersim bench NAME --json``.

Every figure is a ratio against a baseline run in the same process, interleaved block by
block with the measured code, so that a noisy shared machine slows both alike.

- ``sim``: the batched worlds with their sensors; ``teleop``: plus controllers and operators.
- ``rollout``: a trained policy writing alone (``autonomy.run_autonomous``), with an estimate of
  the height sweep's wall time.
- ``train``: one training step of CONV, MD, PLT, ACT and AR against a plain ``nn.LSTM``, and
  each one's whole default training (``training_s``: its epochs x its step).
- ``score``: the letter registration's nearest-ink search (a KD-tree) against the full distance
  matrix (the brute-force baseline), and its ink-to-strokes distance compiled against NumPy, on the
  shipped letters, with a check that every distance is the same.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np
import torch

from lettersim.autonomy import run_autonomous
from lettersim.checks import check_range
from lettersim.control.observers import friction_gravity
from lettersim.data import Dataset
from lettersim.data.windows import fixed_windows, sample_windows
from lettersim.experiments import evaluate_model, start_pose
from lettersim.metrics.letter import (
    point_to_segments_mm,
    point_to_segments_numpy,
    registered_letter_score,
    stroke_samples,
)
from lettersim.models import (
    CLOCK_MODELS,
    MODELS,
    QUICK_RECIPE_WINDOWS,
    RECIPE_MEMBER_EPOCHS,
    RECIPE_MEMBERS,
    TrainConfig,
    build_model,
    load_checkpoint,
)
from lettersim.models import train as training
from lettersim.operator import LETTER_A
from lettersim.operator.teleop import Teleop
from lettersim.params import INK_THRESHOLD_N, TRAINED_HEIGHTS_MM, Timing
from lettersim.paths import data_path
from lettersim.sim.kinematics import tip_jacobian
from lettersim.sim.world import TouchPairWorld, batch_threads

__all__ = ["bench_rollout", "bench_score", "bench_sim", "bench_teleop", "bench_train", "BENCHES"]

SWEEP_HEIGHTS_MM = (10.0, 25.0, 40.0, 55.0, 70.0, 85.0, 100.0)  # the height sweep (Figs. 8 and 10)
SWEEP_MODELS = ("conv", "md", "plt")
SWEEP_SEEDS = 5  # 7 heights x 5 seeds: one batch of 35 worlds per model
SWEEP_DURATION_S = 45.0  # three letters


def _interleaved(a: Callable[[], None], b: Callable[[], None], repeats: int) -> tuple[float, float, float]:
    """Median seconds of one call of ``a`` and of ``b``, measured alternately, and the median
    of the per-pair ratios t_b / t_a (adjacent blocks share the machine's load of the moment)."""
    ta, tb = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        a()
        t1 = time.perf_counter()
        b()
        t2 = time.perf_counter()
        ta.append(t1 - t0)
        tb.append(t2 - t1)
    ta, tb = np.array(ta), np.array(tb)
    return float(np.median(ta)), float(np.median(tb)), float(np.median(tb / ta))


def writing_torques(world: TouchPairWorld) -> tuple[np.ndarray, np.ndarray]:
    """Constant torques that make the workload look like writing, (N, 3) each [N m].

    Both arms get their gravity torques (eqs. 6-7, true parameters) at the start pose, so the
    master hovers in free space; the slave also pushes its pen down with 1 N, so it sits on
    the paper in sliding-friction contact, as it does for most of a letter.
    """
    theta_m, theta_s = world.theta_true()
    zero = np.zeros_like(theta_m)
    tau_m = friction_gravity(theta_m, zero, world.master)
    tau_s = friction_gravity(theta_s, zero, world.slave)
    push = np.einsum("nij,i->nj", tip_jacobian(theta_s, world.slave), np.array([0.0, 0.0, -1.0]))
    push[:, 1] += push[:, 2]  # motor 3 drives the elbow: see TouchPairWorld.step
    return tau_m, tau_s + push


def _against_raw(name: str, world: TouchPairWorld, run: Callable[[], None], steps: int, repeats: int) -> dict:
    """Time ``run`` (``steps`` 1 ms steps of all worlds) against plain ``mj_step`` on one pair."""
    raw = raw_pair_stepper(world, steps, world.ctrl()[0])
    raw()  # warm up both
    run()
    t_run, t_raw, pair_ratio = _interleaved(run, raw, repeats)
    return {
        "bench": name,
        "worlds": world.n,
        "steps": steps,
        "world_steps_per_s": round(world.n * steps / t_run),
        "raw_mj_step_per_s": round(steps / t_raw),
        "ratio_to_raw": round(world.n * pair_ratio, 3),  # median over interleaved pairs
    }


def raw_pair_stepper(world: TouchPairWorld, steps: int, ctrl: np.ndarray) -> Callable[[], None]:
    """Plain ``mj_step`` on one pair from world 0's state with controls ``ctrl`` (nu,)."""
    model = world.model
    data = world.mjdata(0)
    start = mujoco.MjData(model)
    mujoco.mj_copyData(start, model, data)

    def run() -> None:
        mujoco.mj_copyData(data, model, start)
        data.ctrl[:] = ctrl
        for _ in range(steps):
            mujoco.mj_step(model, data)

    return run


def bench_sim(n_worlds: int = 45, steps: int = 250, repeats: int = 15) -> dict:
    """World-steps per second of the batched sim with its sensors, against raw ``mj_step``."""
    if n_worlds < 1 or steps < 1 or repeats < 1:
        raise ValueError(f"n_worlds, steps, repeats = {n_worlds}, {steps}, {repeats}; each must be >= 1")
    heights = np.linspace(10.0, 100.0, n_worlds)
    world = TouchPairWorld(n_worlds, heights)
    tau_m, tau_s = writing_torques(world)
    for _ in range(500):  # let the pens settle onto the paper: measure the writing state
        world.step(tau_m, tau_s)
    snapshot = world.get_state()

    def batched() -> None:
        world.set_state(snapshot)
        for _ in range(steps):
            world.read_encoders()
            world.step(tau_m, tau_s)

    result = _against_raw("sim", world, batched, steps, repeats)
    result["pen_force_n"] = round(float(world.contact_force_n().mean()), 3)
    return result


def bench_teleop(n_worlds: int = 45, steps: int = 250, repeats: int = 15) -> dict:
    """Teleoperation (sim + sensors + bilateral controllers + operators) vs raw ``mj_step``."""
    if n_worlds < 1 or steps < 1 or repeats < 1:
        raise ValueError(f"n_worlds, steps, repeats = {n_worlds}, {steps}, {repeats}; each must be >= 1")
    heights = np.resize(TRAINED_HEIGHTS_MM, n_worlds)
    tele = Teleop(heights, seed=0)
    for _ in range(2500):  # into the first stroke: pens on the paper, writing
        tele.step()
    if (repeats + 1) * steps > 9000:
        raise ValueError(f"steps * (repeats + 1) = {(repeats + 1) * steps} must stay within one 15 s letter (9000)")

    def teleop() -> None:  # the letter goes on block after block: every block is writing
        for _ in range(steps):
            tele.step()

    return _against_raw("teleop", tele.world, teleop, steps, repeats)


def bench_train(steps: int = 5, repeats: int = 5, n_worlds: int | None = None) -> dict:
    """Milliseconds per training step of every model of ``MODELS``, against a plain two-layer ``nn.LSTM``.

    A step is one mini-batch update as ``fit`` runs it: 100 windows of 300 samples cut from 45
    trials of 750 (ACT: of H + k - 1, one sample each; ``windows``), forward, loss, backward,
    Adam. The baseline is the same step of
    ``nn.LSTM(9, 50, num_layers=2, batch_first=True)`` + ``nn.Linear(50, 9)`` on ready-made
    batch tensors with ``torch.set_num_threads(2)``. Blocks of ``steps`` steps alternate
    between the baseline and each model ``repeats`` times; ``ratio_to_plain_lstm`` is the
    median of the per-block time ratios (below 1: faster than the baseline).

    ``fit`` tunes glibc's malloc (``models.train.keep_freed_memory``), process-wide, so the
    interleaved baseline runs with it too; ``plain_lstm_default_malloc_ms`` is the baseline
    measured first, before the tuning (null if this process was tuned already), and
    ``ratio_to_plain_lstm_default_malloc`` compares with it. The data are random numbers
    shaped like the shipped dataset (the cost does not depend on the values). ``n_worlds``
    (the CLI's ``--worlds``) is ignored: training has no worlds.
    """
    if steps < 1 or repeats < 1:
        raise ValueError(f"steps, repeats = {steps}, {repeats}; each must be >= 1")
    cfg = TrainConfig()
    torch.manual_seed(0)
    lstm, head = torch.nn.LSTM(9, 50, num_layers=2, batch_first=True), torch.nn.Linear(50, 9)
    opt = torch.optim.Adam([*lstm.parameters(), *head.parameters()], lr=cfg.lr)
    xb, yb = torch.rand(cfg.batch_windows, cfg.window_len, 9), torch.rand(cfg.batch_windows, cfg.window_len, 9)

    def plain() -> float:
        threads = torch.get_num_threads()
        torch.set_num_threads(2)
        t0 = time.perf_counter()
        for _ in range(steps):
            opt.zero_grad()
            torch.nn.functional.mse_loss(head(lstm(xb)[0]), yb).backward()
            opt.step()
        t = time.perf_counter() - t0
        torch.set_num_threads(threads)
        return t / steps

    t_default = None
    if training.malloc_tuned() is None:  # this process has not trained yet: the baseline as users run it
        plain()
        t_default = float(np.median([plain() for _ in range(repeats)]))

    rng = np.random.default_rng(0)
    x, y = rng.standard_normal((2, 45, 750, 9))
    trainers = {}
    # the clock models under the quick recipe too: RECIPE_MEMBER_EPOCHS updates of QUICK_RECIPE_WINDOWS windows
    quick = {f"{name} quick": name for name in CLOCK_MODELS}
    for key in (*MODELS, *quick):
        model = build_model(quick.get(key, key))
        model.normaliser = model.fit_normaliser(x, y)
        streams = model.prepare(x, y)
        changes = model.train_config_changes()  # ACT: one sample per window; AR: 800 updates
        if key in quick:
            changes |= {"epochs": RECIPE_MEMBER_EPOCHS, "batch_windows": QUICK_RECIPE_WINDOWS}
        cfg_m = TrainConfig(**changes)
        with training.training_threads():
            trainers[key] = (training.Trainer(model, streams, cfg_m), model.stream_steps(streams), cfg_m)
    gen = torch.Generator().manual_seed(0)

    def ours(name: str) -> float:
        trainer, n_steps, cfg_m = trainers[name]
        with training.training_threads():
            t0 = time.perf_counter()
            for _ in range(steps):
                trainer.step(*sample_windows(gen, 45, n_steps, cfg_m.batch_windows, cfg_m.window_len))
            return (time.perf_counter() - t0) / steps

    plain()  # warm up
    for name in trainers:
        ours(name)
    t_plain, t_model = [], {name: [] for name in trainers}
    for _ in range(repeats):
        t_plain.append(plain())
        for name in trainers:
            t_model[name].append(ours(name))
    val_ms = {}  # one validation pass (3 held-out trials, as fit's default split holds out), per model
    for name, (trainer, n_steps, cfg_m) in trainers.items():
        windows = fixed_windows(3, n_steps, cfg_m.window_len)
        with training.training_threads():
            trainer.loss(trainer.streams, *windows)  # warm up
            t0 = time.perf_counter()
            trainer.loss(trainer.streams, *windows)
            val_ms[name] = 1e3 * (time.perf_counter() - t0)
    for trainer, _, _ in trainers.values():
        trainer.close()
    ms = {name: 1e3 * float(np.median(t)) for name, t in t_model.items()}
    quick_ms = {name: ms.pop(key) for key, name in quick.items()}

    def recipe_end_s(key: str, step_ms: float | None = None) -> float:
        cfg_m = trainers[key][2]
        passes = cfg_m.epochs // cfg_m.val_every + 1 if cfg_m.val_per_height else 0
        return (cfg_m.epochs * (ms[key] if step_ms is None else step_ms) + passes * val_ms[key]) / 1e3

    ratio = {name: float(np.median(np.asarray(t_model[name]) / np.asarray(t_plain))) for name in MODELS}
    # the quick recipe's RECIPE_MEMBERS trainings to their end: updates and validation passes
    quick_s = {name: RECIPE_MEMBERS * recipe_end_s(key, quick_ms[name]) for key, name in quick.items()}
    return {
        "bench": "train",
        "steps": steps,
        "repeats": repeats,
        "batch": f"{cfg.batch_windows}x{cfg.window_len}",
        "chunks": cfg.chunks,
        "malloc_tuned": bool(training.malloc_tuned()),
        "plain_lstm_ms": round(1e3 * float(np.median(t_plain)), 1),
        "plain_lstm_default_malloc_ms": None if t_default is None else round(1e3 * t_default, 1),
        **{f"{name}_ms": round(v, 1) for name, v in ms.items()},
        "ratio_to_plain_lstm": {name: round(v, 3) for name, v in ratio.items()},
        "ratio_to_plain_lstm_default_malloc": None
        if t_default is None
        else {name: round(v / 1e3 / t_default, 3) for name, v in ms.items()},
        "plt_2000_epochs_s": round(2000 * ms["plt"] / 1e3, 1),
        # each model's whole default training (its epochs x its step), data preparation left out
        "training_s": {name: round(trainers[name][2].epochs * v / 1e3, 1) for name, v in ms.items()},
        "windows": {name: f"{t[2].batch_windows}x{t[2].window_len}" for name, t in trainers.items()},
        # seconds to the recipe's end: its updates and its validation passes (data preparation left out)
        "recipe_end_s": {name: round(recipe_end_s(name), 1) for name in MODELS},
        "epochs": {name: t[2].epochs for name, t in trainers.items()},
        # the recipe where every seed writes (docs/every_seed.md): RECIPE_MEMBERS clock trainings of
        # RECIPE_MEMBER_EPOCHS updates, one after the other; its ratio to PLT's 2000 updates in this process
        "ensemble_recipe": f"{RECIPE_MEMBERS} x {RECIPE_MEMBER_EPOCHS} updates",
        "ensemble_recipe_s": {
            name: round(RECIPE_MEMBERS * RECIPE_MEMBER_EPOCHS * ms[name] / 1e3, 1) for name in CLOCK_MODELS
        },
        "ensemble_recipe_to_plt_2000": {
            name: round(RECIPE_MEMBERS * RECIPE_MEMBER_EPOCHS * ms[name] / (2000 * ms["plt"]), 3)
            for name in CLOCK_MODELS
        },
        # the same with QUICK_RECIPE_WINDOWS windows an update, to the trainings' end (validation included)
        "quick_recipe": f"{RECIPE_MEMBERS} x {RECIPE_MEMBER_EPOCHS} updates of {QUICK_RECIPE_WINDOWS}x{cfg.window_len}",
        **{f"{name}_quick_ms": round(v, 1) for name, v in quick_ms.items()},
        "quick_windows": {
            name: f"{trainers[k][2].batch_windows}x{trainers[k][2].window_len}" for k, name in quick.items()
        },
        "quick_recipe_s": {name: round(v, 1) for name, v in quick_s.items()},
        "quick_step_to_recipe_step": {name: round(quick_ms[name] / ms[name], 3) for name in CLOCK_MODELS},
    }


class _TickClock:
    """A Policy that forwards to ``policy`` and notes the time of its calls ``first`` and ``last``.

    ``run_autonomous`` calls the policy once every 20 ms of simulated time, so the interval
    between the two calls is exactly (last - first) model periods of the loop: policy, slave
    control and sim at 1 kHz, and nothing of the set-up before or the Trials built after.
    Calls are counted from ``arm()``, not from ``reset`` (the loop resets at every new letter).
    """

    def __init__(self, policy, first: int, last: int) -> None:
        self.policy, self.first, self.last = policy, first, last
        self.arm()

    def arm(self) -> None:
        self.k = 0
        self.t: dict[int, float] = {}

    def reset(self, n: int) -> None:
        self.policy.reset(n)

    def step(self, theta_s: np.ndarray, dtheta_s: np.ndarray, tau_s: np.ndarray) -> np.ndarray:
        if self.k in (self.first, self.last):
            self.t[self.k] = time.perf_counter()
        self.k += 1
        return self.policy.step(theta_s, dtheta_s, tau_s)

    def seconds(self) -> float:
        return self.t[self.last] - self.t[self.first]


def _jittered_start(heights_mm: np.ndarray, unjittered: int) -> np.ndarray:
    """Start angles (N, 3) [rad]: the first ``unjittered`` worlds as in training, the rest moved <= 2 mm."""
    jitter = np.random.default_rng(0).uniform(-2.0, 2.0, (len(heights_mm), 3)) * [1.0, 1.0, 0.0]  # [mm]
    jitter[:unjittered] = 0.0
    return start_pose(heights_mm, jitter_mm=jitter)


def _clocked_rollout(clock: _TickClock, heights_mm: np.ndarray, theta0: np.ndarray, nthread: int | None = None) -> list:
    """``run_autonomous`` just long enough to reach the clock's last tick; the Trials."""
    clock.arm()
    duration_s = (clock.last + 1) * Timing().model_period_s
    return run_autonomous(
        clock,
        heights_mm,
        duration_s,
        theta0=theta0,
        reference_strokes_mm=LETTER_A.strokes_mm,
        progress=False,
        nthread=nthread,
    )


def bench_rollout(
    n_worlds: int = 21,
    steps: int = 1000,
    repeats: int = 5,
    model_path: str | Path | None = None,
    start_s: float = 1.0,
    sweep_sim_s: float = 3.0,
    sweep_repeats: int = 2,
) -> dict:
    """A checkpoint writing alone in ``n_worlds`` worlds in lockstep, against raw ``mj_step``.

    The measured code is ``autonomy.run_autonomous`` itself (policy every 20 ms, slave control
    at 1 kHz) on the sweep's 7 heights, the second and later seeds with the start pose
    jittered by up to 2 mm. The clock runs from the policy call at ``start_s`` (by 1 s the pens
    are on the paper) for ``steps`` 1 ms steps (rounded up to whole 20 ms ticks), so the set-up
    and the Trials are not timed. Each repeat is one such run, then ``steps`` raw ``mj_step``
    of one pair in the writing state (the baseline of ``bench_sim``); ``ratio_to_raw`` is the
    median over repeats of n_worlds * t_raw / t_rollout, the loop stepping its worlds on
    ``batch_threads`` threads as it does in use (the CPUs not busy now: 2 on an idle 2-core
    machine), and ``ratio_to_raw_one_thread`` the same with the loop held to one thread, like
    the raw baseline. ``model_path``: the checkpoint
    (default: the shipped PLT).

    ``sweep_estimate_s``: the wall time of the whole height sweep (CONV, MD, PLT x 7 heights x 5
    seeds x 45 s, one ``experiments.evaluate_model`` batch of 35 worlds per model). For each
    shipped model, its batch runs ``sweep_sim_s`` through ``evaluate_model`` (set-up, loop,
    scoring), and the same 35 worlds run as long again with the loop clocked as above; the
    loop's time is scaled linearly to 45 s, the rest is kept as measured (median of
    ``sweep_repeats``). Scoring 3 s of ink costs somewhat less than scoring 45 s (the score
    subsamples the ink to at most 4000 points), which this leaves out.
    """
    if n_worlds < 1 or steps < 1 or repeats < 1 or sweep_repeats < 1:
        raise ValueError(
            f"n_worlds, steps, repeats, sweep_repeats = {n_worlds}, {steps}, {repeats}, {sweep_repeats}; "
            "each must be >= 1"
        )
    check_range("start_s", start_s, 0.0, 60.0, "s")
    check_range("steps", steps, 1, 60_000, "1 ms steps")
    # evaluate_model's writing force needs more than 2 x 0.1 s of log: shorter batches fail in metrics
    check_range("sweep_sim_s", sweep_sim_s, 0.5, SWEEP_DURATION_S, "s")
    timing = Timing()
    period_s = timing.model_period_s
    every = int(round(period_s / timing.control_period_s))  # 1 ms steps per tick
    first = int(round(start_s / period_s))
    last = first + -(-steps // every)
    steps = (last - first) * every

    path = Path(model_path) if model_path is not None else data_path("models", "plt.pt")
    ckpt = load_checkpoint(path)
    clock = _TickClock(ckpt.model.stepper(), first, last)
    heights = np.resize(SWEEP_HEIGHTS_MM, n_worlds).astype(float)
    theta0 = _jittered_start(heights, len(SWEEP_HEIGHTS_MM))

    pair = TouchPairWorld(1, [40.0])  # the baseline of bench_sim: one pair, pen settled on the paper
    tau_m, tau_s = writing_torques(pair)
    for _ in range(500):
        pair.step(tau_m, tau_s)
    raw = raw_pair_stepper(pair, steps, pair.ctrl()[0])
    threads = batch_threads(n_worlds)  # what the loop picks now (the CPUs not busy): raw mj_step has one
    trials = _clocked_rollout(clock, heights, theta0)  # warm up both
    raw()
    t_run, t_one, t_raw = [], [], []
    for _ in range(repeats):
        _clocked_rollout(clock, heights, theta0, nthread=threads)
        t_run.append(clock.seconds())
        _clocked_rollout(clock, heights, theta0, nthread=1)  # the same loop on one thread, like raw mj_step
        t_one.append(clock.seconds())
        t0 = time.perf_counter()
        raw()
        t_raw.append(time.perf_counter() - t0)
    t_run, t_one, t_raw = np.array(t_run), np.array(t_one), np.array(t_raw)
    force = np.stack([tr.contact_force_n[first:last] for tr in trials])  # (N, ticks) [N], the timed ticks

    grid = np.repeat(SWEEP_HEIGHTS_MM, SWEEP_SEEDS)  # (35,) as evaluate_model lays out its batch
    grid_theta0 = _jittered_start(grid, 0)
    sweep_ticks = int(round(sweep_sim_s / period_s))
    batch_s = {}
    for name in SWEEP_MODELS:
        sweep_path = data_path("models", f"{name}.pt")  # the shipped checkpoints
        sweep_clock = _TickClock(load_checkpoint(sweep_path).model.stepper(), 0, sweep_ticks)
        runs = []
        for _ in range(sweep_repeats):
            t0 = time.perf_counter()
            evaluate_model(sweep_path, SWEEP_HEIGHTS_MM, SWEEP_SEEDS, sweep_sim_s, progress=False)
            t_eval = time.perf_counter() - t0
            _clocked_rollout(sweep_clock, grid, grid_theta0)
            t_loop = sweep_clock.seconds()
            runs.append(t_eval + t_loop * (SWEEP_DURATION_S / sweep_sim_s - 1.0))
        batch_s[name] = float(np.median(runs))
    return {
        "bench": "rollout",
        "model": str(getattr(ckpt.model, "name", path.stem)),
        "worlds": n_worlds,
        "steps": steps,
        "start_s": round(first * period_s, 3),
        "world_steps_per_s": round(n_worlds * steps / float(np.median(t_run))),
        "raw_mj_step_per_s": round(steps / float(np.median(t_raw))),
        "ratio_to_raw": round(n_worlds * float(np.median(t_raw / t_run)), 3),  # median over interleaved repeats
        "batch_threads": threads,
        "ratio_to_raw_one_thread": round(n_worlds * float(np.median(t_raw / t_one)), 3),
        "pen_on_paper_share": round(float((force > INK_THRESHOLD_N).mean()), 3),
        "sweep_estimate_s": round(sum(batch_s.values()), 1),
        "sweep_estimate_basis": (
            f"{len(SWEEP_MODELS)} models x {len(SWEEP_HEIGHTS_MM)} heights x {SWEEP_SEEDS} seeds x "
            f"{SWEEP_DURATION_S:g} s as {len(SWEEP_MODELS)} evaluate_model batches of {len(grid)} worlds: "
            f"each batch run for {sweep_sim_s:g} s simulated, its clocked loop scaled linearly to "
            f"{SWEEP_DURATION_S:g} s, set-up and scoring as measured (median of {sweep_repeats})"
        ),
        "sweep_batch_s": {name: round(t, 2) for name, t in batch_s.items()},
    }


def bench_score(steps: int = 45, repeats: int = 5, n_worlds: int | None = None, transforms: int = 100) -> dict:
    """The nearest-ink distances of ``register_letter``'s chamfer cost, from the strokes' 1 mm samples
    under ``transforms`` random shifts, scales and rotations to each of the first ``steps`` shipped
    letters' ink: a ``cKDTree`` built per letter (as the registration does) against the full
    (samples x ink) distance matrix (the brute-force baseline). ``identical``: every distance equal to the bit (the
    scores cannot move). The ink-to-strokes distances under as many random placements of the strokes:
    ``point_to_segments_mm`` (compiled) against ``point_to_segments_numpy`` (``ratio_kernel_to_numpy``,
    ``segments_identical``). ``registered_letter_score_ms``: the whole registration and score per letter.
    ``n_worlds`` is ignored."""
    from scipy.spatial import cKDTree

    if steps < 1 or repeats < 1 or transforms < 1:
        raise ValueError(f"steps, repeats, transforms = {steps}, {repeats}, {transforms}; each must be >= 1")
    ds = Dataset.load(data_path("demos") / "demos_20ms")
    inks = [d.pen_xy_mm[d.f_contact_n > INK_THRESHOLD_N] for d in list(ds)[:steps]]
    inks = [ink[:: max(1, int(np.ceil(len(ink) / 600)))] for ink in inks]  # as register_letter thins it
    samples = stroke_samples(np.asarray(LETTER_A.strokes_mm, dtype=float), 1.0)
    rng = np.random.default_rng(0)
    moved = []
    for _ in range(transforms):
        (dx, dy), k, r = rng.uniform(-6, 6, 2), rng.uniform(0.85, 1.15), rng.uniform(-0.1, 0.1)
        moved.append(samples * k @ np.array([[np.cos(r), np.sin(r)], [-np.sin(r), np.cos(r)]]) + (dx, dy))
    got = {}

    def matrix() -> None:
        got["matrix"] = [[np.sqrt(((m[:, None] - ink[None]) ** 2).sum(-1)).min(axis=1) for m in moved] for ink in inks]

    def tree() -> None:
        got["tree"] = []
        for ink in inks:
            t = cKDTree(ink)
            got["tree"].append([t.query(m)[0] for m in moved])

    t_matrix, t_tree, ratio = _interleaved(matrix, tree, repeats)
    same = all(
        np.array_equal(a, b)
        for la, lb in zip(got["matrix"], got["tree"], strict=True)
        for a, b in zip(la, lb, strict=True)
    )
    strokes = np.asarray(LETTER_A.strokes_mm, dtype=float)
    placed = [
        strokes * k @ np.array([[np.cos(r), np.sin(r)], [-np.sin(r), np.cos(r)]]) + (dx, dy)
        for (dx, dy), k, r in (
            (rng.uniform(-6, 6, 2), rng.uniform(0.85, 1.15), rng.uniform(-0.1, 0.1)) for _ in range(transforms)
        )
    ]
    point_to_segments_mm(inks[0], placed[0])  # compiled before the clock starts

    def segments_numpy() -> None:
        got["numpy"] = [[point_to_segments_numpy(ink, s) for s in placed] for ink in inks]

    def segments_kernel() -> None:
        got["kernel"] = [[point_to_segments_mm(ink, s) for s in placed] for ink in inks]

    t_numpy, t_kernel, ratio_kernel = _interleaved(segments_numpy, segments_kernel, repeats)
    same_segments = all(
        np.array_equal(a, b)
        for la, lb in zip(got["numpy"], got["kernel"], strict=True)
        for a, b in zip(la, lb, strict=True)
    )
    t0 = time.perf_counter()
    for d in list(ds)[:steps]:
        registered_letter_score(d.pen_xy_mm[d.f_contact_n > INK_THRESHOLD_N], LETTER_A.strokes_mm)
    return {
        "bench": "score",
        "letters": len(inks),
        "transforms": transforms,
        "matrix_ms_per_letter": round(1e3 * t_matrix / len(inks), 3),
        "tree_ms_per_letter": round(1e3 * t_tree / len(inks), 3),
        "ratio_tree_to_matrix": round(ratio, 4),
        "identical": bool(same),
        "segments_numpy_ms_per_letter": round(1e3 * t_numpy / len(inks), 3),
        "segments_kernel_ms_per_letter": round(1e3 * t_kernel / len(inks), 3),
        "ratio_kernel_to_numpy": round(ratio_kernel, 4),
        "segments_identical": bool(same_segments),
        "registered_letter_score_ms": round(1e3 * (time.perf_counter() - t0) / len(inks), 2),
    }


BENCHES: dict[str, Callable[..., dict]] = {
    "rollout": bench_rollout,
    "score": bench_score,
    "sim": bench_sim,
    "teleop": bench_teleop,
    "train": bench_train,
}
