"""CONV and PLT: one LSTM run every 20 ms whose input groups are sampled and held at their own periods.

The nine inputs form three groups: theta (columns 0-2), dtheta (3-5) and tau_res (6-8) of the
slave. Each group has a hold period, a whole multiple of the 20 ms model period: the network
sees, at step k, the group's sample at the latest boundary k_b <= k with k_b a multiple of the
group's period in steps, counted from the start of the trial (absolute time). The closed loop
starts at the trial's start, so ``MultiRateStepper`` reproduces the same holds online.

- CONV (Sec. V-B, the paper's ref. [adachi]): every group every 20 ms.
- PLT (Sec. IV-D-2): "position information was updated every 400 msec, whereas force
  information was updated every 20 msec". The nine inputs are angle, velocity and torque, and
  the text sorts them into position and force information only; in the authors' bilateral
  control the position channel is theta and dtheta together (the position controller acts on
  both, Sec. II-B), so the default holds dtheta with theta at 400 ms. Our spectra (notebook 04)
  show dtheta is the fastest of the three signals; ``dtheta_period_s`` is a parameter to try.

The holds are a gather on the input side, done once per trial before training: no gradient
flows through them and they cost nothing per training step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

from lettersim.checks import period_steps
from lettersim.data.preprocess import MinMax
from lettersim.data.windows import gather, hold_index
from lettersim.models.clock import StepClock, with_clock
from lettersim.models.net import (
    GROUPS,
    N_FEATURES,
    CellNet,
    LSTMNet,
    SeqModel,
    check_net_config,
    check_size,
    check_step_input,
    to_float32,
    to_tensor,
    with_seed,
)
from lettersim.params import LETTER_S, LONG_PERIOD_S, MODEL_PERIOD_S

__all__ = ["MultiRateConfig", "MultiRateLSTM", "MultiRateStepper", "period_steps"]


@dataclass(frozen=True)
class MultiRateConfig:
    """Hold periods of the three input groups and the network size. Defaults: the PLT model."""

    theta_period_s: float = LONG_PERIOD_S  # Sec. IV-D-2: "position information was updated every 400 msec"
    dtheta_period_s: float = LONG_PERIOD_S  # Sec. IV-D-2: velocity counted as position information (module doc)
    tau_period_s: float = MODEL_PERIOD_S  # Sec. IV-D-2: "force information was updated every 20 msec"
    model_period_s: float = MODEL_PERIOD_S  # Sec. IV-A: the outputs infer the states 20 msec after the inputs
    hidden_size: int = 50  # Table III: 50 units per LSTM layer
    num_layers: int = 2  # Table III: two LSTM layers
    clock: bool = False  # not in the paper: a tenth input, the time since the letter began (net.with_clock)
    letter_s: float = LETTER_S  # the clock's scale [s]: one demonstration's letter

    def __post_init__(self) -> None:
        check_net_config(self.clock, self.letter_s, self.model_period_s)
        for name in ("theta_period_s", "dtheta_period_s", "tau_period_s"):
            period_steps(name, getattr(self, name), self.model_period_s)
        check_size("hidden_size", self.hidden_size, 1, 1024)
        check_size("num_layers", self.num_layers, 1, 8)

    @classmethod
    def conv(cls, **changes) -> MultiRateConfig:
        """The CONV model: every input group every model period (20 ms)."""
        p = changes.pop("model_period_s", MODEL_PERIOD_S)
        return cls(theta_period_s=p, dtheta_period_s=p, tau_period_s=p, model_period_s=p, **changes)

    @property
    def periods_steps(self) -> tuple[int, int, int]:
        """Hold periods of (theta, dtheta, tau) in model steps, e.g. (20, 20, 1) for PLT."""
        return tuple(
            period_steps(n, getattr(self, n), self.model_period_s)
            for n in ("theta_period_s", "dtheta_period_s", "tau_period_s")
        )


class MultiRateLSTM(SeqModel):
    """Table III's network behind per-group sample-and-hold inputs (CONV, PLT and anything between).

    ``forward`` takes held, normalised inputs (B, T, 9) and returns normalised predictions
    (B, T, 9) of the master one step later; ``predict`` does the whole path from raw trials.
    """

    kind = "multirate"

    def __init__(self, config: MultiRateConfig = MultiRateConfig(), seed: int = 0) -> None:
        super().__init__()
        self.config = config
        n_in = N_FEATURES + int(config.clock)
        self.net = with_seed(seed, lambda: LSTMNet(config.hidden_size, config.num_layers, n_in))

    @property
    def name(self) -> str:
        clock = "-T" if self.config.clock else ""
        steps = self.config.periods_steps
        if steps == (1, 1, 1):
            return "CONV" + clock
        if self.config == MultiRateConfig(clock=self.config.clock, letter_s=self.config.letter_s):
            return "PLT" + clock
        ms = [round(s * self.config.model_period_s * 1e3) for s in steps]
        return f"multi-rate (theta {ms[0]} ms, dtheta {ms[1]} ms, tau {ms[2]} ms{', clock' if clock else ''})"

    def inputs(self, x_norm: np.ndarray) -> np.ndarray:
        """The network's input from normalised trials (N, T, 9) from their start: held, and the clock if any."""
        xn = self.hold(x_norm)
        if self.config.clock:
            xn = with_clock(xn, self.config.model_period_s, self.config.letter_s)
        return xn

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """x (B, T, 9) held, normalised -> (B, T, 9) normalised."""
        return self.net(x)

    def hold(self, x: np.ndarray) -> np.ndarray:
        """Sample-and-hold each group of x (N, T, 9), counting from row 0 = the trial's start."""
        x = np.asarray(x)
        out = np.empty_like(x)
        for cols, p in zip(GROUPS.values(), self.config.periods_steps, strict=True):
            out[:, :, cols] = x[:, hold_index(x.shape[1], p), cols]
        return out

    def fit_normaliser(self, x: np.ndarray, y: np.ndarray) -> dict[str, MinMax]:
        return {"x": MinMax.fit(x), "y": MinMax.fit(y)}

    def prepare(self, x: np.ndarray, y: np.ndarray) -> dict[str, torch.Tensor]:
        """Streams x (N, T-1, 9 or 10): held inputs at k; y (N, T-1, 9): master at k + 1 (normalised)."""
        norm = self.require_normaliser()
        xn = self.inputs(norm["x"](x))
        return {"x": to_tensor(xn[:, :-1]), "y": to_tensor(norm["y"](y)[:, 1:])}

    def window_loss(
        self, streams: dict, trial: torch.Tensor, start: torch.Tensor, length: int, burn_in: int = 0
    ) -> torch.Tensor:
        """Mean squared error over windows, leaving out each window's first ``burn_in`` steps."""
        xb = gather(streams["x"], trial, start, length)  # (B, L, 9)
        yb = gather(streams["y"], trial, start, length)  # (B, L, 9)
        return F.mse_loss(self.net(xb)[:, burn_in:], yb[:, burn_in:])

    def predict(self, x: np.ndarray) -> np.ndarray:
        norm = self.require_normaliser()
        xn = self.inputs(norm["x"](np.asarray(x, dtype=float)))
        with torch.inference_mode():
            out = self.net(to_tensor(xn)).numpy()  # (N, T, 9)
        return norm["y"].inverse(out)

    def stepper(self) -> MultiRateStepper:
        return MultiRateStepper(self)


class MultiRateStepper:
    """One 20 ms step at a time, for the closed loop: raw slave (N, 9) in, raw master (N, 9) out.

    ``reset(n)`` starts n streams at the trial's start (step 0 is a boundary of every group);
    ``cell_step(x)`` takes the slave's (theta, dtheta, tau_res) (N, 9) [rad, rad/s, N m], updates
    each group's held value where the step is a multiple of its period, and returns the master's
    (theta, dtheta, tau_res) predicted 20 ms ahead. ``step(theta_s, dtheta_s, tau_s)`` is the
    same call in the form of ``lettersim.autonomy.Policy``.
    """

    def __init__(self, model: MultiRateLSTM) -> None:
        norm = model.require_normaliser()
        self.x_mm, self.y_mm = norm["x"], norm["y"]
        self.periods = model.config.periods_steps
        self.clock = StepClock(model.config)
        self.net = CellNet(model.net)
        self.n = 0
        self.k = 0
        self.held = np.zeros((0, N_FEATURES))

    def reset(self, n: int) -> None:
        check_size("n", n, 1, 1_000_000)
        self.n, self.k = n, 0
        self.held = np.zeros((n, N_FEATURES))
        self.net.reset(n)

    def cell_step(self, x: np.ndarray) -> np.ndarray:
        x = check_step_input(x, self.n)
        for cols, p in zip(GROUPS.values(), self.periods, strict=True):
            if self.k % p == 0:
                self.held[:, cols] = x[:, cols]
        y = self.net.step(to_float32(self.clock.append(self.x_mm(self.held), self.k)))
        self.k += 1
        return self.y_mm.inverse(y)

    def step(self, theta_s: np.ndarray, dtheta_s: np.ndarray, tau_s: np.ndarray) -> np.ndarray:
        return self.cell_step(np.concatenate([theta_s, dtheta_s, tau_s], axis=1))
