"""Training: ``fit(model, dataset, cfg) -> History``, with the paper's mini-batches (Sec. IV-C).

- Normalisation: eq. 8, min-max per channel, fitted on the training trials only.
- An epoch is one mini-batch update: 100 windows of 300 consecutive samples (6 s at 20 ms),
  each from a trial drawn at random (Sec. IV-C; for MD's 400 ms stream, the same 6 s: 15
  samples). The paper trains 2000 epochs; so does ``TrainConfig()``.
- Adam on the mean squared error in normalised units (MD: the sum of its two RNNs' errors).
- Validation on held-out trials (one per paper height by default, drawn by the seed): the same
  loss on a fixed grid of windows, every ``val_every`` epochs.
- Determinism: the model's seed fixes its initial weights, ``cfg.seed`` the split and every
  mini-batch (a ``torch.Generator``); the same seeds give the same weights, bit for bit.

Speed (measure it with ``python -m lettersim bench train``). Three things make a step fast on
a 2-core CPU: (1) glibc's malloc keeps freed memory (``keep_freed_memory``): by default every
step gave oneDNN's LSTM workspaces back to the OS and faulted them in again, a third of its CPU
time; (2) the mini-batch is cut into ``cfg.chunks`` equal parts whose losses and gradients are
computed on that many threads at once, each single-threaded, then summed in a fixed order (so
the result does not depend on how many cores there are); (3) whole trials are normalised, held
or band-split once, as tensors, and windows are cut by indexing. One fused two-layer
``nn.LSTM`` (oneDNN) per network, float32 throughout.
"""

from __future__ import annotations

import ctypes
import math
import time
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import asdict, dataclass

import numpy as np
import torch
from tqdm.auto import tqdm

from lettersim.checks import check_size
from lettersim.data.windows import fixed_windows, sample_windows
from lettersim.machine import available_cpus
from lettersim.models.act import ACTConfig, ACTModel
from lettersim.models.ar import ARConfig, ARModel
from lettersim.models.md import MDConfig, MDModel
from lettersim.models.multirate import MultiRateConfig, MultiRateLSTM
from lettersim.models.net import GROUPS, N_FEATURES, UNITS, SeqModel, slave_master_arrays

__all__ = [
    "LR_SCHEDULES",
    "CLOCK_MODELS",
    "MODELS",
    "PAPER_MODELS",
    "History",
    "TrainConfig",
    "build_model",
    "config_key",
    "evaluate",
    "fit",
    "split_trials",
]

LR_SCHEDULES = ("constant", "cosine")
# Fields added to TrainConfig after results were shipped, with the value that gives the behaviour
# from before them: config_key leaves them out while they hold it, so older records still match.
LATER_FIELDS = {"lr_schedule": "constant", "warmup": 0}
PAPER_MODELS = ("conv", "md", "plt", "act", "ar")  # the paper's three, then its successors (models/act.py, ar.py)
# Not in the paper: its three with a tenth input, the time since the letter began (net.with_clock).
CLOCK_MODELS = ("conv-t", "md-t", "plt-t")
MODELS = PAPER_MODELS + CLOCK_MODELS


def build_model(name: str, seed: int = 0) -> SeqModel:
    """A fresh CONV, MD, PLT (the paper's settings), ACT or AR model, or CONV-T, MD-T, PLT-T (the paper's
    three with the clock input); ``seed`` fixes the initial weights."""
    key = str(name).lower()
    clock = key.endswith("-t")
    if key in CLOCK_MODELS:
        key = key[:-2]
    if key == "conv":
        return MultiRateLSTM(MultiRateConfig.conv(clock=clock), seed=seed)
    if key == "plt":
        return MultiRateLSTM(MultiRateConfig(clock=clock), seed=seed)
    if key == "md":
        return MDModel(MDConfig(clock=clock), seed=seed)
    if key == "act":
        return ACTModel(ACTConfig(), seed=seed)
    if key == "ar":
        return ARModel(ARConfig(), seed=seed)
    raise ValueError(f"model = {name!r}; allowed: {', '.join(MODELS)}")


@dataclass(frozen=True)
class TrainConfig:
    """How to train. Defaults: the paper's mini-batch scheme and epoch count (Sec. IV-C)."""

    epochs: int = 2000  # Sec. IV-C: "the epoch number was 2000"; an epoch = one mini-batch update
    batch_windows: int = 100  # Sec. IV-C, step 3: 100 windows make a mini-batch
    window_len: int = 300  # Sec. IV-C, step 2: 300 consecutive samples (6 s at 20 ms)
    lr: float = 1e-3  # not in the paper: Adam's default step size
    seed: int = 0  # the validation split and every mini-batch
    val_per_height: int = 1  # not in the paper: held-out trials per paper height (0: none)
    val_every: int = 20  # epochs between validations
    chunks: int = 2  # parts of a mini-batch run at once, one thread each (results depend on it, not on cores)
    input_noise: float = 0.3  # not in the paper: std of Gaussian noise on the normalised inputs (0: none)
    burn_in: int = 0  # not in the paper: steps at each window's start left out of the loss (the LSTM's warm-up)
    lr_schedule: str = "constant"  # not in the paper: "constant" (Adam at lr throughout) or "cosine" (see lr_at)
    warmup: int = 0  # not in the paper: "cosine" only: updates of linear warm-up from lr / warmup to lr

    def __post_init__(self) -> None:
        check_size("epochs", self.epochs, 1, 10_000_000)
        check_size("batch_windows", self.batch_windows, 1, 100_000)
        check_size("window_len", self.window_len, 1, 1_000_000)
        if not (isinstance(self.lr, int | float) and math.isfinite(self.lr) and 0 < self.lr <= 1):
            raise ValueError(f"lr = {self.lr!r} is out of range; allowed: (0, 1]")
        check_size("seed", self.seed, 0, 2**63 - 1)
        check_size("val_per_height", self.val_per_height, 0, 1000)
        check_size("val_every", self.val_every, 1, 10_000_000)
        check_size("chunks", self.chunks, 1, 64)
        check_size("burn_in", self.burn_in, 0, self.window_len - 1)
        if not (isinstance(self.input_noise, int | float) and math.isfinite(self.input_noise)):
            raise ValueError(f"input_noise = {self.input_noise!r} must be a number in [0, 2] (normalised units)")
        if not 0 <= self.input_noise <= 2:
            raise ValueError(f"input_noise = {self.input_noise!r} is out of range; allowed: [0, 2] (normalised units)")
        if self.chunks > self.batch_windows:
            raise ValueError(f"chunks = {self.chunks} must not exceed batch_windows = {self.batch_windows}")
        if self.lr_schedule not in LR_SCHEDULES:
            raise ValueError(f"lr_schedule = {self.lr_schedule!r} is not known; allowed: {', '.join(LR_SCHEDULES)}")
        check_size("warmup", self.warmup, 0, self.epochs - 1)
        if self.warmup and self.lr_schedule == "constant":
            raise ValueError(f"warmup = {self.warmup} updates needs lr_schedule 'cosine', not 'constant'")

    def lr_at(self, update: int) -> float:
        """Adam's step size for update ``update`` (0-based) of ``epochs``.

        "constant": ``lr``. "cosine": ``lr * (update + 1) / warmup`` for the first ``warmup``
        updates, then half a cosine from ``lr`` down to 0 at the last update (Loshchilov & Hutter
        2017, SGDR, one cycle without restarts): a larger early step with a small final one, so
        fewer updates can reach the same loss.
        """
        if self.lr_schedule == "constant":
            return self.lr
        if update < self.warmup:
            return self.lr * (update + 1) / self.warmup
        span = max(self.epochs - self.warmup, 1)
        return self.lr * 0.5 * (1.0 + math.cos(math.pi * (update - self.warmup) / span))


@dataclass(frozen=True, eq=False)
class History:
    """Losses of a training run (normalised mean squared error; MD: the sum over its two RNNs)."""

    model: str
    train_loss: np.ndarray  # (E,) the loss of each epoch's mini-batch, before its update
    val_epochs: np.ndarray  # (V,) epochs done when validation ran (0: before training)
    val_loss: np.ndarray  # (V,) the loss on the held-out trials' fixed windows
    wall_s: float  # training time, data preparation included
    train_trials: tuple[int, ...]
    val_trials: tuple[int, ...]

    @property
    def epochs(self) -> np.ndarray:
        return np.arange(1, len(self.train_loss) + 1)

    @property
    def final_train_loss(self) -> float:
        """Mean of the last 20 mini-batch losses (one mini-batch alone is noisy)."""
        return float(np.mean(self.train_loss[-20:]))

    @property
    def final_val_loss(self) -> float:
        return float(self.val_loss[-1]) if len(self.val_loss) else float("nan")

    def plot(self, ax=None, label: str | None = None):
        from lettersim import plotting

        return plotting.loss_curves(self, ax=ax, label=label)

    def to_dict(self) -> dict:
        return {
            "model": self.model,
            "train_loss": self.train_loss.tolist(),
            "val_epochs": self.val_epochs.tolist(),
            "val_loss": self.val_loss.tolist(),
            "wall_s": self.wall_s,
            "train_trials": list(self.train_trials),
            "val_trials": list(self.val_trials),
        }

    @classmethod
    def from_dict(cls, d: dict) -> History:
        return cls(
            model=d["model"],
            train_loss=np.asarray(d["train_loss"], dtype=float),
            val_epochs=np.asarray(d["val_epochs"], dtype=int),
            val_loss=np.asarray(d["val_loss"], dtype=float),
            wall_s=float(d["wall_s"]),
            train_trials=tuple(d["train_trials"]),
            val_trials=tuple(d["val_trials"]),
        )


def split_trials(heights_mm: np.ndarray, per_height: int = 1, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(train, val) trial indices: ``per_height`` trials of every paper height held out at random."""
    heights = np.asarray(heights_mm, dtype=float)
    rng = np.random.default_rng(seed)
    val = []
    for h in np.unique(heights):
        idx = np.flatnonzero(heights == h)
        if per_height >= len(idx):
            raise ValueError(f"val_per_height = {per_height} leaves no training trial at {h:g} mm ({len(idx)} trials)")
        val.extend(rng.choice(idx, size=per_height, replace=False).tolist())
    val = np.sort(np.asarray(val, dtype=int))
    return np.setdiff1d(np.arange(len(heights)), val), val


def keep_freed_memory() -> bool:
    """Ask glibc's malloc to keep freed memory for reuse instead of giving it back to the OS.

    Every training step allocates and frees tens of MB (oneDNN's LSTM workspaces). By default
    glibc returns such blocks to the OS at once and takes them back as fresh zeroed pages on
    the next step: about 30 000 page faults and a third of the CPU time per step, measured
    here. Raising the mmap and trim thresholds (``mallopt``) removes that; the cost is a process
    that keeps up to a few hundred MB it no longer uses. Process-wide and lasting; a no-op where
    the C library is not glibc. Returns whether it took effect.
    """
    global _MALLOC_TUNED
    if _MALLOC_TUNED is None:
        try:
            libc = ctypes.CDLL("libc.so.6")
            m_trim_threshold, m_mmap_threshold = -1, -3  # from glibc's malloc.h
            _MALLOC_TUNED = bool(libc.mallopt(m_mmap_threshold, 1 << 30) and libc.mallopt(m_trim_threshold, 1 << 30))
        except (OSError, AttributeError):
            _MALLOC_TUNED = False
    return _MALLOC_TUNED


_MALLOC_TUNED: bool | None = None


def malloc_tuned() -> bool | None:
    """Whether ``keep_freed_memory`` took effect in this process; None while it has not been called."""
    return _MALLOC_TUNED


@contextmanager
def training_threads():
    """One intra-op thread per chunk (the chunks are the parallelism); restores torch's settings.

    Deterministic algorithms are switched on (an op without a deterministic version raises),
    but not their filling of fresh memory with NaN, which costs a quarter of a step here. Also
    calls ``keep_freed_memory()``.
    """
    keep_freed_memory()
    det = torch.utils.deterministic
    saved = torch.get_num_threads(), torch.are_deterministic_algorithms_enabled(), det.fill_uninitialized_memory
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)
    det.fill_uninitialized_memory = False
    try:
        yield
    finally:
        torch.set_num_threads(saved[0])
        torch.use_deterministic_algorithms(saved[1])
        det.fill_uninitialized_memory = saved[2]


class Trainer:
    """One Adam update per ``step``: the mini-batch in ``chunks`` parts on parallel threads.

    Use inside ``training_threads()``; ``close()`` ends the worker threads.
    """

    def __init__(self, model: SeqModel, streams: dict, cfg: TrainConfig) -> None:
        self.model, self.streams, self.cfg = model, streams, cfg
        self.noise_gen = torch.Generator().manual_seed(cfg.seed + 1)  # apart from the windows' generator
        self.params = [p for p in model.parameters() if p.requires_grad]
        self.opt = torch.optim.Adam(self.params, lr=cfg.lr)
        self.updates = 0  # done so far: the step size of the next one is cfg.lr_at(updates)
        workers = min(cfg.chunks, available_cpus()) - 1
        self.pool = ThreadPoolExecutor(workers, initializer=torch.set_num_threads, initargs=(1,)) if workers else None

    def _chunks(self, fn, trial: torch.Tensor, start: torch.Tensor) -> list:
        parts = list(zip(trial.tensor_split(self.cfg.chunks), start.tensor_split(self.cfg.chunks), strict=True))
        futures = [self.pool.submit(fn, *p) for p in parts[1:]] if self.pool else []
        first = [fn(*parts[0])]
        return first + ([f.result() for f in futures] if self.pool else [fn(*p) for p in parts[1:]])

    def _grad(self, trial: torch.Tensor, start: torch.Tensor) -> tuple[torch.Tensor, tuple[torch.Tensor, ...]]:
        weight = len(trial) / self.cfg.batch_windows  # chunk means add up to the batch mean
        loss = self.model.window_loss(self._noisy, trial, start, self.cfg.window_len, self.cfg.burn_in) * weight
        return loss.detach(), torch.autograd.grad(loss, self.params)

    def noisy_streams(self) -> dict:
        """The training streams with fresh Gaussian noise on every input stream (keys ``x...``).

        Why: the simulated demonstrations are so clean that the slave's state at step k already
        tells the master's at k + 1 (copying it is nearly as good as the model); a network trained
        on them copies, and in the closed loop, where its own output becomes its next input, any
        error then stays or grows. Noisy inputs with clean targets make it lean on its memory of
        the letter and pull a perturbed state back towards the demonstrated one (notebook 06).
        """
        sigma = self.cfg.input_noise
        if sigma == 0:
            return self.streams
        return {k: v + self._noise(v, sigma) if k.startswith("x") else v for k, v in self.streams.items()}

    def _noise(self, v: torch.Tensor, sigma: float) -> torch.Tensor:
        """Noise for an input stream: on the slave's nine signals only, never on a clock column
        (``net.with_clock``: the time is known exactly online)."""
        noise = sigma * torch.randn(v.shape, generator=self.noise_gen)
        noise[..., N_FEATURES:] = 0
        return noise

    def step(self, trial: torch.Tensor, start: torch.Tensor) -> float:
        """Loss (before the update) of the mini-batch of windows (trial (B,), start (B,)); one Adam step."""
        self._noisy = self.noisy_streams()
        results = self._chunks(self._grad, trial, start)
        for i, p in enumerate(self.params):
            g = results[0][1][i]
            for r in results[1:]:
                g = g + r[1][i]
            p.grad = g
        if self.cfg.lr_schedule != "constant":
            for group in self.opt.param_groups:
                group["lr"] = self.cfg.lr_at(self.updates)
        self.opt.step()
        self.updates += 1
        return float(sum(r[0] for r in results))

    def loss(self, streams: dict, trial: torch.Tensor, start: torch.Tensor) -> float:
        """The loss of fixed windows without gradients (validation), chunked the same way."""
        n = len(trial)

        def part(t: torch.Tensor, s: torch.Tensor) -> torch.Tensor:
            with torch.inference_mode():
                return self.model.window_loss(streams, t, s, self.cfg.window_len, self.cfg.burn_in) * (len(t) / n)

        return float(sum(self._chunks(part, trial, start)))

    def close(self) -> None:
        if self.pool:
            self.pool.shutdown()


def fit(
    model: SeqModel,
    dataset,
    cfg: TrainConfig = TrainConfig(),
    progress: bool = True,
    snapshot_every: int = 0,
    on_snapshot=None,
) -> History:
    """Train ``model`` on ``dataset`` (a ``lettersim.data.Dataset`` at the model period) in place.

    Fits the normaliser (eq. 8) on the training trials and sets ``model.normaliser``; holds out
    ``cfg.val_per_height`` trials per height; runs ``cfg.epochs`` mini-batch updates (one update
    = one epoch, as in the paper). Returns the History of losses. With ``snapshot_every`` > 0,
    ``on_snapshot(updates, model)`` is called after every that many updates (the last included),
    e.g. to keep the weights for a choice by closed-loop rollouts; it does not change the training.
    """
    check_size("snapshot_every", snapshot_every, 0, cfg.epochs)
    period = model.config.model_period_s
    if abs(dataset.period_s - period) > 1e-9:
        raise ValueError(f"the dataset is sampled every {dataset.period_s} s; {model.name} runs every {period} s")
    t0 = time.perf_counter()
    x, y = slave_master_arrays(dataset)  # (N, T, 9) each
    train_idx, val_idx = split_trials(dataset.heights_mm, cfg.val_per_height, cfg.seed)
    model.normaliser = model.fit_normaliser(x[train_idx], y[train_idx])
    streams = model.prepare(x[train_idx], y[train_idx])
    n_steps = model.stream_steps(streams)
    if cfg.window_len > n_steps:
        raise ValueError(f"window_len = {cfg.window_len} samples is out of range; allowed: [1, {n_steps}] samples")
    gen = torch.Generator().manual_seed(cfg.seed)
    train_loss = np.empty(cfg.epochs)
    val_epochs, val_loss = [], []
    with training_threads():
        trainer = Trainer(model, streams, cfg)
        if len(val_idx):
            val_streams = model.prepare(x[val_idx], y[val_idx])
            val_windows = fixed_windows(len(val_idx), n_steps, cfg.window_len)
        try:
            bar = tqdm(range(cfg.epochs), desc=f"training {model.name}", disable=not progress, mininterval=0.5)
            for e in bar:
                if len(val_idx) and e % cfg.val_every == 0:
                    val_epochs.append(e)
                    val_loss.append(trainer.loss(val_streams, *val_windows))
                    bar.set_postfix(val=f"{val_loss[-1]:.2e}", refresh=False)
                trial, start = sample_windows(gen, len(train_idx), n_steps, cfg.batch_windows, cfg.window_len)
                train_loss[e] = trainer.step(trial, start)
                if snapshot_every and (e + 1) % snapshot_every == 0 and on_snapshot is not None:
                    on_snapshot(e + 1, model)
            if len(val_idx):
                val_epochs.append(cfg.epochs)
                val_loss.append(trainer.loss(val_streams, *val_windows))
        finally:
            trainer.close()
    return History(
        model=model.name,
        train_loss=train_loss,
        val_epochs=np.asarray(val_epochs, dtype=int),
        val_loss=np.asarray(val_loss, dtype=float),
        wall_s=time.perf_counter() - t0,
        train_trials=tuple(int(i) for i in train_idx),
        val_trials=tuple(int(i) for i in val_idx),
    )


def evaluate(model: SeqModel, dataset, trials=None) -> dict:
    """One-step prediction errors on ``trials`` (default: all): RMS over trials, time and joints.

    Returns {"rmse": {group: float}, "copy_rmse": {group: float}, "units": {group: unit}} for
    the groups theta, dtheta, tau. ``copy_rmse`` is the error of copying the slave (theta_s,
    dtheta_s, -tau_s at step k as the master at k + 1): what bilateral control gives for free.
    """
    x, y = slave_master_arrays(dataset)
    idx = np.arange(len(x)) if trials is None else np.asarray(trials, dtype=int)
    x, y = x[idx], y[idx]
    pred = model.predict(x)[:, :-1]  # (N, T-1, 9): rows k = 0..T-2 predict y[:, k + 1]
    copy = x[:, :-1].copy()
    copy[..., GROUPS["tau"]] *= -1.0
    target = y[:, 1:]

    def rms(e: np.ndarray) -> dict:
        return {g: float(np.sqrt(np.mean(e[..., cols] ** 2))) for g, cols in GROUPS.items()}

    return {"rmse": rms(pred - target), "copy_rmse": rms(copy - target), "units": dict(UNITS)}


def config_dict(cfg) -> dict:
    """A dataclass config as a plain dict (for checkpoints and JSON summaries)."""
    return asdict(cfg)


def config_key(cfg: TrainConfig) -> dict:
    """``cfg`` as a dict for comparing with stored records: ``LATER_FIELDS`` left out while they
    hold the value from before they existed (a record made then matches the same recipe now)."""
    return {k: v for k, v in asdict(cfg).items() if not (k in LATER_FIELDS and v == LATER_FIELDS[k])}
