"""The network of Table III, its one-step (NumPy) twin for the closed loop, and what every model shares.

Table III: LSTM(9 -> 50, tanh) -> LSTM(50 -> 50, tanh) -> Linear(50 -> 9, identity). Inputs are
the slave's theta, dtheta, tau_res of the three joints (9), outputs the master's (9) one model
period (20 ms) later. ``LSTMNet`` runs it over whole sequences with one fused two-layer
``nn.LSTM`` (oneDNN on CPU); ``CellNet`` runs the same weights one step at a time, for the
closed loop.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from lettersim.checks import check_size
from lettersim.data.preprocess import MinMax
from lettersim.models.clock import StepClock, with_clock  # re-exported: the models' clock input

__all__ = [
    "CellNet",
    "LSTMNet",
    "N_FEATURES",
    "SeqModel",
    "StepClock",
    "check_net_config",
    "check_size",
    "check_step_input",
    "slave_master_arrays",
    "with_clock",
]

N_JOINTS = 3
N_FEATURES = 3 * N_JOINTS  # theta, dtheta, tau for each joint
GROUPS = {"theta": slice(0, 3), "dtheta": slice(3, 6), "tau": slice(6, 9)}  # columns of the 9 features
UNITS = {"theta": "rad", "dtheta": "rad/s", "tau": "N m"}


def slave_master_arrays(dataset) -> tuple[np.ndarray, np.ndarray]:
    """Model inputs and targets of a Dataset: the slave's and the master's (theta, dtheta, tau_res).

    Returns x, y of shape (N, T, 9) [rad, rad/s, N m]; row k of y is the master at time k, so
    the model's output at step k is compared with y[:, k + 1].
    """
    x = np.concatenate([dataset.stack(n) for n in ("theta_s", "dtheta_s", "tau_res_s")], axis=-1)
    y = np.concatenate([dataset.stack(n) for n in ("theta_m", "dtheta_m", "tau_res_m")], axis=-1)
    return x, y


def check_net_config(clock, letter_s, model_period_s) -> None:
    """The fields every network config shares: ``ValueError`` naming the field and its allowed range."""
    if not isinstance(clock, bool):
        raise ValueError(f"clock = {clock!r} must be True or False")
    if not (isinstance(letter_s, int | float) and math.isfinite(letter_s) and letter_s > 0):
        raise ValueError(f"letter_s = {letter_s!r} s is out of range; allowed: (0, inf) s")
    if not (isinstance(model_period_s, int | float) and math.isfinite(model_period_s) and 1e-3 <= model_period_s <= 1):
        raise ValueError(f"model_period_s = {model_period_s!r} s is out of range; allowed: [0.001, 1] s")


def check_step_input(x, n: int) -> np.ndarray:
    """One closed-loop step's input as floats, shape (n, 9); ``ValueError`` before reset or on a wrong shape."""
    if n == 0:
        raise ValueError("call reset(n) before the first step")
    x = np.asarray(x, dtype=float)
    if x.shape != (n, N_FEATURES):
        raise ValueError(f"step input has shape {x.shape}; expected ({n}, {N_FEATURES}) after reset({n})")
    return x


class LSTMNet(nn.Module):
    """Table III: a two-layer LSTM (hidden 50, tanh) and a linear read-out, batch first."""

    def __init__(self, hidden_size: int = 50, num_layers: int = 2, n_inputs: int = N_FEATURES) -> None:
        super().__init__()
        self.lstm = nn.LSTM(n_inputs, hidden_size, num_layers, batch_first=True)
        self.head = nn.Linear(hidden_size, N_FEATURES)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """x (B, T, n_inputs) normalised -> (B, T, 9) normalised; states start at zero."""
        h, _ = self.lstm(x)  # (B, T, H)
        return self.head(h)


class CellNet:
    """The weights of an ``LSTMNet`` for one 20 ms step per call, in NumPy float32.

    ``reset(n)`` zeroes the hidden state of n parallel streams; ``step(x)`` maps (n, 9) normalised
    inputs to (n, 9) outputs. Fed a sequence row by row from a reset, it gives
    ``LSTMNet.forward`` of that sequence to float32 rounding. Why not ``nn.LSTMCell``: measured
    here, two ``nn.LSTMCell`` and a ``Linear`` take about 75 us per step for one stream, a fused
    torch cell 45 us, this NumPy cell under 30 us (a 1 kHz control loop calls it every 20 ms).

    Per layer the gates are one product [x, h] @ W + b with W = [W_ih | W_hh]^T (in + H, 4H), in
    torch's gate order (i, f, g, o). The sigmoid gates use sigmoid(z) = (1 + tanh(z / 2)) / 2
    with the halving folded into their weights (exact in binary floating point), so one tanh
    covers all four gates.

    Batch-invariant: stream i's outputs are bit for bit the same whatever else shares the batch
    (alone, or beside other heights and seeds). A plain (n, in + H) @ W lets BLAS pick its kernel
    and blocking by n (sgemv for one row, sgemm with size-dependent tiles for more), which rounds
    a row's sums differently; here every product is a stack of row vectors (n, 1, in + H) @ W,
    which NumPy's matmul runs as one sgemv per row: the same call on the same numbers for every
    n. Everything else in a step is elementwise. [x, h] lives in a buffer per layer (the layer's
    input written beside its own hidden state), so a step allocates no concatenation.
    """

    def __init__(self, net: LSTMNet) -> None:
        lstm = net.lstm
        h = lstm.hidden_size
        half = np.ones(4 * h, dtype=np.float32)
        half[: 2 * h] = 0.5  # i, f
        half[3 * h :] = 0.5  # o
        self.weights: list[tuple[np.ndarray, np.ndarray]] = []
        with torch.no_grad():
            for layer in range(lstm.num_layers):
                w = torch.cat([getattr(lstm, f"weight_ih_l{layer}"), getattr(lstm, f"weight_hh_l{layer}")], dim=1)
                b = getattr(lstm, f"bias_ih_l{layer}") + getattr(lstm, f"bias_hh_l{layer}")
                w_np = w.T.numpy().astype(np.float32) * half  # (in + H, 4H)
                self.weights.append((np.ascontiguousarray(w_np), b.numpy().astype(np.float32) * half))
            self.head_w = np.ascontiguousarray(net.head.weight.T.numpy(), dtype=np.float32)  # (H, 9)
            self.head_b = net.head.bias.numpy().astype(np.float32)  # (9,)
        self.hidden_size = h
        self.n_inputs = int(lstm.input_size)
        self._z: list[np.ndarray] = []  # per layer (n, 1, in + H): [input | own h], the gates' operand
        self._c: list[np.ndarray] = []  # per layer (n, H): the cell state

    @property
    def state(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """(h, c) of each layer, (n, H) each (copies)."""
        n_in = [self.n_inputs] + [self.hidden_size] * (len(self.weights) - 1)
        return [(z[:, 0, k:].copy(), c.copy()) for z, c, k in zip(self._z, self._c, n_in, strict=True)]

    def reset(self, n: int) -> None:
        self._z = [np.zeros((n, 1, w.shape[0]), dtype=np.float32) for w, _ in self.weights]
        self._c = [np.zeros((n, self.hidden_size), dtype=np.float32) for _ in self.weights]

    def step(self, x: np.ndarray) -> np.ndarray:
        """x (n, 9) float32 -> (n, 9) float32; advances the hidden state by one step."""
        h_size = self.hidden_size
        z = self._z[0]
        z[:, 0, : z.shape[2] - h_size] = x
        for i, (w, b) in enumerate(self.weights):
            z = self._z[i]
            t = z @ w  # (n, 1, 4H): one sgemv per row, whatever n is (see the class doc)
            t += b
            np.tanh(t, out=t)
            t = t[:, 0]
            sig_i, sig_f = 0.5 + 0.5 * t[:, :h_size], 0.5 + 0.5 * t[:, h_size : 2 * h_size]
            g, sig_o = t[:, 2 * h_size : 3 * h_size], 0.5 + 0.5 * t[:, 3 * h_size :]
            c = sig_f * self._c[i] + sig_i * g
            h = sig_o * np.tanh(c)
            self._c[i] = c
            z[:, 0, z.shape[2] - h_size :] = h  # this layer's own h, for the next step
            if i + 1 < len(self.weights):
                self._z[i + 1][:, 0, :h_size] = h  # the next layer's input
        return (h[:, None, :] @ self.head_w)[:, 0] + self.head_b


class SeqModel(nn.Module):
    """What ``fit``, checkpoints and the closed loop need from a model (CONV, PLT or MD).

    A subclass sets ``kind`` and ``config`` and implements ``fit_normaliser``, ``prepare``,
    ``window_loss``, ``predict`` and ``stepper``. ``normaliser`` (dict of MinMax, eq. 8)
    is set by ``fit`` from the training trials and travels with the checkpoint.
    """

    kind: str = ""
    config = None
    normaliser_keys: tuple[str, ...] = ("x", "y")  # the MinMax entries of ``normaliser``
    main_stream: str = "x"  # the 20 ms input stream of ``prepare`` whose length bounds the windows

    def __init__(self) -> None:
        super().__init__()
        self.normaliser: dict[str, MinMax] | None = None

    @property
    def name(self) -> str:
        raise NotImplementedError

    def fit_normaliser(self, x: np.ndarray, y: np.ndarray) -> dict[str, MinMax]:
        """Eq. 8's d_min, d_max from training trials x, y (N, T, 9) [raw units]."""
        raise NotImplementedError

    def prepare(self, x: np.ndarray, y: np.ndarray) -> dict[str, torch.Tensor]:
        """Whole trials x, y (N, T, 9) raw -> normalised float32 streams for ``window_loss``."""
        raise NotImplementedError

    def stream_steps(self, streams: dict) -> int:
        """How many 20 ms steps each prepared trial holds (T - 1: the last sample is only a target)."""
        return int(streams[self.main_stream].shape[1])

    def window_loss(self, streams: dict, trial: torch.Tensor, start: torch.Tensor, length: int) -> torch.Tensor:
        """Mean squared error (normalised units) over the windows (trial, start) of ``length`` steps."""
        raise NotImplementedError

    def predict(self, x: np.ndarray) -> np.ndarray:
        """One-step predictions over whole trials: x (N, T, 9) raw slave -> (N, T, 9) raw master.

        Row k is the prediction of the master at step k + 1, from the slave's samples 0..k only.
        """
        raise NotImplementedError

    def train_config_changes(self) -> dict:
        """``TrainConfig`` fields this model trains with unlike the paper's defaults (ACT: its window)."""
        return {}

    def stepper(self):
        """A stateful one-step model for the closed loop (see ``MultiRateStepper``, ``MDStepper``)."""
        raise NotImplementedError

    def require_normaliser(self) -> dict[str, MinMax]:
        """The fitted min-max normalisers per group; ``ValueError`` if the model was never trained."""
        if self.normaliser is None:
            raise ValueError(f"{self.name}: no normaliser yet; train the model with fit() or load a checkpoint")
        return self.normaliser


def to_float32(x: np.ndarray) -> np.ndarray:
    """A float32 copy of an array (normalised data are float64)."""
    return np.asarray(x, dtype=np.float32)


def to_tensor(x: np.ndarray) -> torch.Tensor:
    """float32 tensor of an array (a copy; the array is float64 after normalisation)."""
    return torch.from_numpy(np.ascontiguousarray(x, dtype=np.float32))


def with_seed(seed: int, build):
    """Call ``build()`` with torch's global RNG seeded by ``seed``, then restore the RNG."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        return build()
