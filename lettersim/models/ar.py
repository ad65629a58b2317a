"""AR: an autoregressive bilateral-control imitation model, a documented approximation of Sasagawa et al. 2021.

Sasagawa, Sakaino, Tsuji 2021, "Motion Generation Using Bilateral Control-Based Imitation
Learning With Autoregressive Learning", IEEE Access 9 (doi 10.1109/ACCESS.2021.3054960). What
its abstract says: the one-step models of bilateral-control imitation accumulate prediction
errors, so the model is trained autoregressively (its own predictions are its inputs) with a
new network for it. A follow-up abstract ("A New Autoregressive Neural Network Model with
Command Compensation for Imitation Learning Based on Bilateral Control") names that network
SM2SM: it takes the master's and the slave's states, "the master states are obtained from the
previous outputs", and outputs both at the next step. The layer sizes, window lengths and how
the gradient treats the fed-back outputs are not in what we could read; so, here:

- inputs (18): the slave's measured (theta, dtheta, tau_res) at step s and the model's own
  prediction of the master at step s (made at s - 1), both min-max normalised (eq. 8);
  output (9): the master at s + 1. SM2SM also predicts the slave; the closed loop measures the
  slave every step, so this model predicts only what the Policy returns (an approximation);
- network: Table III's two-layer LSTM (50 units) and linear read-out, so AR differs from CONV
  only in its fed-back input and its training (not Sasagawa's sizes: those are not public);
- training: every 6 s window (Sec. IV-C's mini-batches) is run in closed loop, each step's
  prediction fed to the next, and the gradient flows back through the fed-back predictions
  (backpropagation through time over the loop); the first step of a window and of the closed
  loop feeds back the slave copied as a master (theta_s, dtheta_s, -tau_res_s), which is what
  four-channel bilateral control keeps the master near (``evaluate``'s copy error).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from lettersim.checks import check_range, check_size
from lettersim.data.preprocess import MinMax
from lettersim.data.windows import gather
from lettersim.models.net import (
    GROUPS,
    N_FEATURES,
    CellNet,
    SeqModel,
    check_step_input,
    to_float32,
    to_tensor,
    with_seed,
)
from lettersim.params import MODEL_PERIOD_S

__all__ = ["ARConfig", "ARModel", "ARNet", "ARStepper", "copy_slave"]


@dataclass(frozen=True)
class ARConfig:
    """The AR network. Sasagawa et al. 2021's sizes are not public; Table III's are used (module doc)."""

    hidden_size: int = 50  # Table III's 50 units per LSTM layer (Sasagawa's size not public)
    num_layers: int = 2  # Table III's two layers
    model_period_s: float = MODEL_PERIOD_S  # Sec. IV-A: 20 ms

    def __post_init__(self) -> None:
        check_size("hidden_size", self.hidden_size, 1, 1024)
        check_size("num_layers", self.num_layers, 1, 8)
        check_range("model_period_s", self.model_period_s, 1e-3, 1.0, "s")


def copy_slave(x: np.ndarray) -> np.ndarray:
    """The slave (..., 9) copied as a master: theta and dtheta as they are, tau_res negated."""
    out = np.array(x, dtype=float)
    out[..., GROUPS["tau"]] *= -1.0
    return out


class ARNet(nn.Module):
    """LSTM(18 -> H) x L and Linear(H -> 9): slave (9) and fed-back master (9) in, master out.

    Stacked ``nn.LSTMCell``: the unroll must go one step at a time (each input holds the last
    output), and two cells per step ran twice as fast as a one-step fused ``nn.LSTM`` here
    (fwd + bwd of 50 windows x 300 steps, one thread: 160 ms against 300 ms).
    """

    def __init__(self, hidden_size: int = 50, num_layers: int = 2) -> None:
        super().__init__()
        sizes = [2 * N_FEATURES] + [hidden_size] * (num_layers - 1)
        self.cells = nn.ModuleList(nn.LSTMCell(n, hidden_size) for n in sizes)
        self.head = nn.Linear(hidden_size, N_FEATURES)

    def forward(self, x: torch.Tensor, m0: torch.Tensor) -> torch.Tensor:
        """Closed-loop unroll: x (B, L, 9) slave, m0 (B, 9) first feedback -> (B, L, 9), all normalised."""
        b, h = x.shape[0], self.head.in_features
        states = [(x.new_zeros(b, h), x.new_zeros(b, h)) for _ in self.cells]
        fb, outs = m0, []
        for k in range(x.shape[1]):
            inp = torch.cat([x[:, k], fb], dim=-1)  # (B, 18)
            for i, cell in enumerate(self.cells):
                states[i] = cell(inp, states[i])
                inp = states[i][0]
            fb = self.head(inp)  # (B, 9): the prediction of the master at k + 1, the next input
            outs.append(fb)
        return torch.stack(outs, dim=1)

    def as_lstm(self) -> SimpleNamespace:
        """The cells' weights under ``nn.LSTM``'s names (``lstm``, ``head``), as ``CellNet`` reads them."""
        lstm = SimpleNamespace(
            hidden_size=self.head.in_features, num_layers=len(self.cells), input_size=self.cells[0].input_size
        )
        for i, cell in enumerate(self.cells):
            for name in ("weight_ih", "weight_hh", "bias_ih", "bias_hh"):
                setattr(lstm, f"{name}_l{i}", getattr(cell, name))
        return SimpleNamespace(lstm=lstm, head=self.head)


class ARModel(SeqModel):
    """The autoregressive model of the module doc; ``net`` is an ``ARNet``."""

    kind = "ar"

    def __init__(self, config: ARConfig = ARConfig(), seed: int = 0) -> None:
        super().__init__()
        self.config = config
        self.net = with_seed(seed, lambda: ARNet(config.hidden_size, config.num_layers))

    @property
    def name(self) -> str:
        return "AR"

    def train_config_changes(self) -> dict:
        """800 updates, not the paper's 2000: the step-by-step unroll costs about three times a fused
        LSTM's step (``bench train``: 360 ms against PLT's 122 ms on a shared 2-core machine), and a
        training must fit 5 min on 2 cores (800 x 360 ms = 288 s there)."""
        return {"epochs": 800}

    def fit_normaliser(self, x: np.ndarray, y: np.ndarray) -> dict[str, MinMax]:
        return {"x": MinMax.fit(x), "y": MinMax.fit(y)}

    def prepare(self, x: np.ndarray, y: np.ndarray) -> dict[str, torch.Tensor]:
        """Streams x (slave at s), y (master at s + 1), m0 (the slave at s copied as a master), normalised."""
        norm = self.require_normaliser()
        return {
            "x": to_tensor(norm["x"](x)[:, :-1]),
            "y": to_tensor(norm["y"](y)[:, 1:]),
            "m0": to_tensor(norm["y"](copy_slave(x))[:, :-1]),
        }

    def window_loss(
        self, streams: dict, trial: torch.Tensor, start: torch.Tensor, length: int, burn_in: int = 0
    ) -> torch.Tensor:
        """Mean squared error of the closed-loop unroll over each window, after ``burn_in`` steps."""
        xb = gather(streams["x"], trial, start, length)  # (B, L, 9)
        yb = gather(streams["y"], trial, start, length)
        m0 = streams["m0"][trial, start]  # (B, 9)
        return F.mse_loss(self.net(xb, m0)[:, burn_in:], yb[:, burn_in:])

    def predict(self, x: np.ndarray) -> np.ndarray:
        """The closed-loop unroll over whole trials from their first sample: (N, T, 9) raw -> raw master."""
        norm = self.require_normaliser()
        x = np.asarray(x, dtype=float)
        with torch.inference_mode():
            out = self.net(to_tensor(norm["x"](x)), to_tensor(norm["y"](copy_slave(x[:, 0])))).numpy()
        return norm["y"].inverse(out)

    def stepper(self) -> ARStepper:
        return ARStepper(self)


class ARStepper:
    """AR in the closed loop: its last output fed back beside the slave; batch-invariant (``CellNet``).

    ``reset(n)``; ``step(theta_s, dtheta_s, tau_s)`` -> the master's (theta, dtheta, tau_res)
    20 ms ahead, (n, 9) [rad, rad/s, N m].
    """

    def __init__(self, model: ARModel) -> None:
        norm = model.require_normaliser()
        self.x_mm, self.y_mm = norm["x"], norm["y"]
        self.net = CellNet(model.net.as_lstm())
        self.n = 0
        self.fb: np.ndarray | None = None

    def reset(self, n: int) -> None:
        check_size("n", n, 1, 1_000_000)
        self.n, self.fb = n, None
        self.net.reset(n)

    def cell_step(self, x: np.ndarray) -> np.ndarray:
        x = check_step_input(x, self.n)
        if self.fb is None:
            self.fb = to_float32(self.y_mm(copy_slave(x)))
        out = self.net.step(np.concatenate([to_float32(self.x_mm(x)), self.fb], axis=1))
        self.fb = out
        return self.y_mm.inverse(out)

    def step(self, theta_s: np.ndarray, dtheta_s: np.ndarray, tau_s: np.ndarray) -> np.ndarray:
        return self.cell_step(np.concatenate([theta_s, dtheta_s, tau_s], axis=1))
