"""The MD model (Sec. IV-D-1, Fig. 4): a low band at 400 ms into RNN_LOW, a high band at 20 ms into RNN_HIGH.

LPF_LOW (first order, cut-off g_LOW = pi / st_d, eq. 10: 7.85 rad/s for st_d = 400 ms) splits
every input and target signal into a low band and a high band (the rest; low + high is the
signal). The low band is resampled to st_d by keeping the samples at the 400 ms boundaries
(LPF_LOW is the anti-aliasing filter of that decimation). RNN_LOW runs once per 400 ms on the
slave's low band and predicts the master's low band one long period (400 ms) ahead; RNN_HIGH
runs every 20 ms on the slave's high band and predicts the master's high band 20 ms ahead;
the sum is the prediction. Both RNNs have Table III's shape; each is trained on its own band
(the paper: "the inputs and outputs of RNN_LOW were low frequency datasets from the slave and
master"); the training loss is the sum of the two mean squared errors.

Choices the paper leaves open:
- The split is causal (the first-order Tustin LPF run forward, ``band_split(zero_phase=False)``):
  the closed loop can only filter what it has already measured, so training uses the same
  filter that ``MDStepper`` runs sample by sample. A zero-phase split would feed the network
  during training a low band that is earlier (by the filter's lag) than any it can see online.
- RNN_LOW's 400 ms output meets the 20 ms sum by causal linear interpolation (``combine="interp"``,
  default): at step k in the long period j (k // 20 = j), RNN_LOW has already produced p[j-1]
  (its prediction of the low band at 400 ms boundary j) and p[j] (at boundary j + 1), so the
  output goes linearly from one to the other. The low band holds almost no energy above its
  stream's Nyquist frequency, so between two of its samples it is nearly a straight line;
  a hold (``combine="hold"``: p[j] for the whole period) is a staircase whose error grows
  with the slope, up to one long period's worth of motion. Notebook 05 measures both on the
  true low band. Before the second output exists (the first 400 ms), p[0] is used alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

from lettersim.checks import check_cutoff, check_size, period_steps
from lettersim.control.filters import LowPass
from lettersim.data.preprocess import MinMax, band_split
from lettersim.data.windows import gather
from lettersim.models.clock import StepClock, with_clock
from lettersim.models.net import (
    N_FEATURES,
    CellNet,
    LSTMNet,
    SeqModel,
    check_net_config,
    check_step_input,
    to_float32,
    to_tensor,
    with_seed,
)
from lettersim.params import LETTER_S, LONG_PERIOD_S, MODEL_PERIOD_S

__all__ = ["COMBINE_MODES", "MDConfig", "MDModel", "MDStepper", "combine_low"]

COMBINE_MODES = ("interp", "hold")


@dataclass(frozen=True)
class MDConfig:
    """The MD model's periods, cut-off and network size. Defaults: the paper's."""

    long_period_s: float = LONG_PERIOD_S  # Sec. IV-D-1: st_d, "set to 400 msec"; RNN_LOW runs every 400 msec
    cutoff_rad_s: float | None = None  # eq. 10: None means g_LOW = pi / st_d (7.85 rad/s)
    model_period_s: float = MODEL_PERIOD_S  # Sec. IV-D-1: RNN_HIGH runs every 20 msec
    combine: str = "interp"  # not in the paper: RNN_LOW's output at 20 ms, see the module doc
    hidden_size: int = 50  # Table III, for both RNNs
    num_layers: int = 2  # Table III
    clock: bool = False  # not in the paper: both RNNs take the time since the letter began (net.with_clock)
    letter_s: float = LETTER_S  # the clock's scale [s]: one demonstration's letter

    def __post_init__(self) -> None:
        check_net_config(self.clock, self.letter_s, self.model_period_s)
        period_steps("long_period_s", self.long_period_s, self.model_period_s)
        g, nyquist = self.g_low_rad_s, math.pi / self.long_period_s
        if not (isinstance(g, int | float) and math.isfinite(g) and 0 < g <= nyquist * (1 + 1e-12)):
            raise ValueError(
                f"cutoff_rad_s = {g!r} rad/s is out of range; allowed: (0, {nyquist:.4g}] rad/s (at most the "
                f"Nyquist frequency pi / st_d of the {self.long_period_s * 1e3:g} ms low-band stream, eq. 10)"
            )
        check_cutoff("cutoff_rad_s", g, self.model_period_s)  # LPF_LOW itself runs at the 20 ms period
        if self.combine not in COMBINE_MODES:
            raise ValueError(f"combine = {self.combine!r}; allowed: {', '.join(COMBINE_MODES)}")
        check_size("hidden_size", self.hidden_size, 1, 1024)
        check_size("num_layers", self.num_layers, 1, 8)

    @property
    def g_low_rad_s(self) -> float:
        """LPF_LOW's cut-off [rad/s]: eq. 10 unless ``cutoff_rad_s`` is given."""
        return math.pi / self.long_period_s if self.cutoff_rad_s is None else self.cutoff_rad_s

    @property
    def ratio(self) -> int:
        """Model steps per long period (20 for 400 ms / 20 ms)."""
        return period_steps("long_period_s", self.long_period_s, self.model_period_s)


def combine_low(p: np.ndarray, n_steps: int, ratio: int, mode: str = "interp") -> np.ndarray:
    """RNN_LOW's outputs p (N, J, 9) at the 20 ms rows k = 0..n_steps-1 -> (N, n_steps, 9).

    p[:, j] is made at step ratio * j and predicts the low band at step ratio * (j + 1). Row k
    (the prediction for step k + 1) uses j = k // ratio: "hold" gives p[j]; "interp" goes from
    p[j - 1] to p[j], reaching p[j] at step ratio * (j + 1) (p[-1] := p[0]).
    """
    if mode not in COMBINE_MODES:
        raise ValueError(f"mode = {mode!r}; allowed: {', '.join(COMBINE_MODES)}")
    k = np.arange(n_steps)
    j = k // ratio
    if j[-1] >= p.shape[1]:
        raise ValueError(f"{n_steps} steps need {j[-1] + 1} low-rate outputs, got {p.shape[1]}")
    new = p[:, j]
    if mode == "hold":
        return new
    old = p[:, np.maximum(j - 1, 0)]
    frac = ((k % ratio + 1) / ratio)[None, :, None]  # (1, T, 1)
    return old + frac * (new - old)


class MDModel(SeqModel):
    """Fig. 4: RNN_LOW on the 400 ms low band plus RNN_HIGH on the 20 ms high band."""

    kind = "md"
    main_stream = "x_high"
    normaliser_keys = ("x_low", "x_high", "y_low", "y_high")

    def __init__(self, config: MDConfig = MDConfig(), seed: int = 0) -> None:
        super().__init__()
        self.config = config
        n_in = N_FEATURES + int(config.clock)
        self.rnn_low, self.rnn_high = with_seed(
            seed,
            lambda: (
                LSTMNet(config.hidden_size, config.num_layers, n_in),
                LSTMNet(config.hidden_size, config.num_layers, n_in),
            ),
        )

    @property
    def name(self) -> str:
        return "MD-T" if self.config.clock else "MD"

    def _clocked(self, x: np.ndarray, step_s: float) -> np.ndarray:
        """A normalised stream from the trial's start, with the clock column if the config has one."""
        return with_clock(x, step_s, self.config.letter_s) if self.config.clock else x

    def forward(self, x_high: torch.Tensor, x_low: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Normalised bands x_high (B, T, 9) at 20 ms, x_low (B, J, 9) at 400 ms -> the two outputs."""
        return self.rnn_high(x_high), self.rnn_low(x_low)

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) bands of whole trials x (N, T, 9), causal LPF_LOW; low + high == x."""
        cfg = self.config
        return band_split(np.asarray(x, dtype=float), cfg.model_period_s, cfg.g_low_rad_s, zero_phase=False, axis=1)

    def low_stream(self, low: np.ndarray) -> np.ndarray:
        """The low band at the 400 ms boundaries: (N, T, 9) -> (N, ceil(T / 20), 9)."""
        return low[:, :: self.config.ratio]

    def fit_normaliser(self, x: np.ndarray, y: np.ndarray) -> dict[str, MinMax]:
        (xl, xh), (yl, yh) = self.split(x), self.split(y)
        return {
            "x_low": MinMax.fit(self.low_stream(xl)),
            "x_high": MinMax.fit(xh),
            "y_low": MinMax.fit(self.low_stream(yl)),
            "y_high": MinMax.fit(yh),
        }

    def prepare(self, x: np.ndarray, y: np.ndarray) -> dict[str, torch.Tensor]:
        """Streams x_high, y_high (N, T-1, 9) at 20 ms; x_low, y_low (N, J-1, 9) at 400 ms (normalised)."""
        norm = self.require_normaliser()
        (xl, xh), (yl, yh) = self.split(x), self.split(y)
        xl, yl = self.low_stream(xl), self.low_stream(yl)
        cfg = self.config
        return {
            "x_high": to_tensor(self._clocked(norm["x_high"](xh), cfg.model_period_s)[:, :-1]),
            "y_high": to_tensor(norm["y_high"](yh)[:, 1:]),
            "x_low": to_tensor(self._clocked(norm["x_low"](xl), cfg.long_period_s)[:, :-1]),
            "y_low": to_tensor(norm["y_low"](yl)[:, 1:]),
        }

    def low_window(self, streams: dict, start: torch.Tensor, length: int) -> tuple[torch.Tensor, int]:
        """RNN_LOW's window for a 20 ms window: the same duration (length / 20 long steps), from the
        first 400 ms boundary at or after ``start`` (moved earlier where the trial ends)."""
        r = self.config.ratio
        n_low = max(1, length // r)
        pairs = streams["x_low"].shape[1]
        if n_low > pairs:
            raise ValueError(f"a {length}-step window needs {n_low} low-rate steps; the trials hold {pairs}")
        j0 = torch.clamp(torch.div(start + r - 1, r, rounding_mode="floor"), max=pairs - n_low)
        return j0, n_low

    def window_loss(
        self, streams: dict, trial: torch.Tensor, start: torch.Tensor, length: int, burn_in: int = 0
    ) -> torch.Tensor:
        """Sum of both RNNs' mean squared errors, leaving out the first ``burn_in`` 20 ms steps
        (RNN_LOW: the 400 ms steps that start within them, at most all but one)."""
        j0, n_low = self.low_window(streams, start, length)
        high = self.rnn_high(gather(streams["x_high"], trial, start, length))  # (B, L, 9)
        low = self.rnn_low(gather(streams["x_low"], trial, j0, n_low))  # (B, L / 20, 9)
        b_low = min(-(-burn_in // self.config.ratio), n_low - 1)
        return F.mse_loss(high[:, burn_in:], gather(streams["y_high"], trial, start, length)[:, burn_in:]) + (
            F.mse_loss(low[:, b_low:], gather(streams["y_low"], trial, j0, n_low)[:, b_low:])
        )

    def predict_bands(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Raw trials x (N, T, 9) -> (RNN_HIGH's output (N, T, 9), RNN_LOW's outputs (N, J, 9)), raw units."""
        norm = self.require_normaliser()
        xl, xh = self.split(x)
        with torch.inference_mode():
            cfg = self.config
            yh = self.rnn_high(to_tensor(self._clocked(norm["x_high"](xh), cfg.model_period_s))).numpy()
            p = self.rnn_low(to_tensor(self._clocked(norm["x_low"](self.low_stream(xl)), cfg.long_period_s))).numpy()
        return norm["y_high"].inverse(yh), norm["y_low"].inverse(p)

    def predict(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        yh, p = self.predict_bands(x)
        return yh + combine_low(p, x.shape[1], self.config.ratio, self.config.combine)

    def stepper(self) -> MDStepper:
        return MDStepper(self)

    def ideal_low(self, y: np.ndarray, mode: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """What the 20 ms sum gets from a perfect RNN_LOW: (combined, true) low band of y (N, T, 9).

        A perfect RNN_LOW's output j is the low band at boundary j + 1; the result covers rows
        k = 0..n-1 (predictions of steps 1..n, n = 20 * (boundaries - 1)), raw units.
        """
        low = self.low_stream(self.split(y)[0])[:, 1:]  # (N, J-1, 9)
        n = self.config.ratio * low.shape[1]
        combined = combine_low(low, n, self.config.ratio, mode or self.config.combine)
        return combined, self.split(y)[0][:, 1 : n + 1]


class MDStepper:
    """One 20 ms step at a time, for the closed loop: raw slave (N, 9) in, raw master (N, 9) out.

    Runs LPF_LOW on each sample (started at rest on the first one, as ``band_split`` is), RNN_HIGH
    every step on the high band, RNN_LOW on the low band at every 400 ms boundary (steps 0, 20,
    ...), and adds RNN_LOW's output held or interpolated as ``MDConfig.combine`` says.
    """

    def __init__(self, model: MDModel) -> None:
        self.norm = model.require_normaliser()
        self.cfg = model.config
        self.high, self.low = CellNet(model.rnn_high), CellNet(model.rnn_low)
        self.clock = StepClock(self.cfg)
        self.n = 0
        self.k = 0

    def reset(self, n: int) -> None:
        check_size("n", n, 1, 1_000_000)
        self.n, self.k = n, 0
        self.lpf = LowPass(self.cfg.g_low_rad_s, self.cfg.model_period_s, shape=(n, 9))
        self.high.reset(n)
        self.low.reset(n)
        self.p_old = self.p_new = np.zeros((n, 9))

    def cell_step(self, x: np.ndarray) -> np.ndarray:
        x = check_step_input(x, self.n)
        if self.k == 0:
            self.lpf.reset(x)
        low = self.lpf.step(x)
        y_high = self.norm["y_high"].inverse(self.high.step(self._input(self.norm["x_high"](x - low))))
        r, phase = self.cfg.ratio, self.k % self.cfg.ratio
        if phase == 0:
            p = self.norm["y_low"].inverse(self.low.step(self._input(self.norm["x_low"](low))))
            self.p_old, self.p_new = (p if self.k == 0 else self.p_new), p
        if self.cfg.combine == "hold":
            y_low = self.p_new
        else:
            y_low = self.p_old + (phase + 1) / r * (self.p_new - self.p_old)
        self.k += 1
        return y_high + y_low

    def _input(self, xn: np.ndarray) -> np.ndarray:
        """A normalised (n, 9) sample as the RNN's float32 input, with the clock of step k if any."""
        return to_float32(self.clock.append(xn, self.k))

    def step(self, theta_s: np.ndarray, dtheta_s: np.ndarray, tau_s: np.ndarray) -> np.ndarray:
        return self.cell_step(np.concatenate([theta_s, dtheta_s, tau_s], axis=1))
