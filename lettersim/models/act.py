"""ACT: an action-chunking transformer on the paper's nine inputs (Zhao et al. 2023; Bi-ACT 2024).

Zhao, Kumar, Levine, Finn 2023, "Learning Fine-Grained Bimanual Manipulation with Low-Cost
Hardware" (RSS; arXiv 2304.13705) predict a chunk of k future actions from the present
observation with a transformer encoder-decoder, trained as a conditional VAE, and execute it
with temporal ensembling. Buamanee, Kobayashi, Uranishi, Takemura 2024, "Bi-ACT: Bilateral
Control-Based Imitation Learning via Action Chunking with Transformer" (arXiv 2401.17698)
feed it the follower's joint angle, velocity and torque under four-channel bilateral control
and predict the leader's. Here, with no images, the same nine inputs as CONV, MD and PLT:

- encoder: tokens of the slave's last H samples (theta, dtheta, tau_res; 20 ms apart, min-max
  normalised, eq. 8) plus one latent token; decoder: k learned queries -> the master's
  (theta, dtheta, tau_res) at the next k model steps (20 ms ... 20 k ms ahead);
- CVAE (optional, ``use_vae``): a small transformer encodes [CLS, the slave now, the k target
  states] into z ~ N(mu, sigma); training decodes with the sampled z, inference with z = 0;
  loss = L1 + kl_weight * KL, as ACT;
- the closed loop (``ACTStepper``) predicts a chunk every 20 ms and returns the temporal
  ensemble of every chunk's prediction for the next step, weights w_i = exp(-m i), i = 0 the
  oldest chunk (ACT's code and LeRobot's ``ACTTemporalEnsembler``).

Deviations from ACT kept on purpose: positional embeddings are added once to the tokens, not
at every attention layer as in DETR/ACT, so torch's stock transformer layers can be used; the
``clock_token`` (on by default; the sweep in docs/act.md) adds one token, the time since the letter began
(t / letter_s): ACT reads the task's phase from its camera images, an LSTM from a state it
builds up from its reset, and a window of H samples of an arm standing still tells neither; and
``from_last_sample`` (on by default): the chunk is a learned skip from the slave's last sample (the
identity at the start) plus the decoder's output, trained with input noise 0.1, without which the
decoder under-fits the near steps and the letter's crossbar lands low (docs/act.md, five seeds).
The stepper runs the same weights in NumPy float32 (``TransformerNumpy``), batch-invariant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from lettersim.checks import check_range, check_size
from lettersim.data.preprocess import MinMax
from lettersim.data.windows import gather
from lettersim.models.act_numpy import TransformerNumpy
from lettersim.models.net import N_FEATURES, SeqModel, check_step_input, to_tensor, with_seed
from lettersim.params import LETTER_S, MODEL_PERIOD_S

__all__ = ["ACTConfig", "ACTModel", "ACTStepper", "ensemble_weights", "temporal_ensemble"]


@dataclass(frozen=True)
class ACTConfig:
    """The ACT network, its CVAE and its execution. ACT's own defaults are named where they differ."""

    history_steps: int = 10  # not in ACT (one observation step): H = 10 samples, 200 ms (the sweep, docs/act.md)
    chunk_steps: int = 50  # ACT: chunk 100 at 50 Hz (2 s); here k = 50 at 20 ms (1 s; the sweep, docs/act.md)
    model_period_s: float = MODEL_PERIOD_S  # Sec. IV-A: the model runs every 20 ms
    d_model: int = 64  # ACT/LeRobot: 512; small here so training fits 5 min on 2 CPU cores
    n_heads: int = 4  # ACT/LeRobot: 8; 16 dimensions per head as 512 / 8 would give 64
    dim_feedforward: int = 256  # ACT/LeRobot: 3200; 4 x d_model, the usual transformer ratio
    n_encoder_layers: int = 2  # ACT/LeRobot: 4; halved for CPU
    n_decoder_layers: int = 1  # LeRobot: 1 (ACT's code has 7 but uses only the first, tonyzhaozh/act#25)
    use_vae: bool = True  # ACT/LeRobot: True (the CVAE objective)
    latent_dim: int = 32  # ACT/LeRobot: 32
    n_vae_encoder_layers: int = 1  # ACT/LeRobot: 4; one layer for CPU
    kl_weight: float = 10.0  # ACT/LeRobot: 10 (loss = L1 + kl_weight * KL)
    dropout: float = 0.0  # ACT/LeRobot: 0.1; 0 here: the shared Trainer has no train/eval switch, and predict()
    # and validation must see the network the closed loop runs
    temporal_ensemble_coeff: float = 0.01  # ACT: m = 0.01 in w_i = exp(-m i) (LeRobot's note on ACT's value)
    clock_token: bool = True  # not in ACT: one more token, the time since the letter began (module doc, the sweep)
    letter_s: float = LETTER_S  # the clock's scale: a demonstration is one 15 s letter (run_autonomous's letter_s)
    from_last_sample: bool = True  # not in ACT: the chunk as a change from the slave's last sample (a linear
    # skip from it, identity at the start, plus the decoder's output), as relative actions in later ACT variants;
    # with input noise 0.1 (train_config_changes) five training seeds write 93 % at 10/40/70 mm (docs/act.md)

    def __post_init__(self) -> None:
        check_size("history_steps", self.history_steps, 1, 500)
        check_size("chunk_steps", self.chunk_steps, 1, 500)
        check_range("model_period_s", self.model_period_s, 1e-3, 1.0, "s")
        check_size("d_model", self.d_model, 4, 1024)
        check_size("n_heads", self.n_heads, 1, 64)
        if self.d_model % self.n_heads:
            raise ValueError(f"d_model = {self.d_model} must be a multiple of n_heads = {self.n_heads}")
        check_size("dim_feedforward", self.dim_feedforward, 1, 16384)
        check_size("n_encoder_layers", self.n_encoder_layers, 1, 16)
        check_size("n_decoder_layers", self.n_decoder_layers, 1, 16)
        if not isinstance(self.use_vae, bool):
            raise ValueError(f"use_vae = {self.use_vae!r} must be True or False")
        check_size("latent_dim", self.latent_dim, 1, 1024)
        check_size("n_vae_encoder_layers", self.n_vae_encoder_layers, 1, 16)
        check_range("kl_weight", self.kl_weight, 0.0, 1000.0, "(dimensionless)")
        check_range("dropout", self.dropout, 0.0, 0.9, "(probability)")
        check_range("temporal_ensemble_coeff", self.temporal_ensemble_coeff, 0.0, 10.0, "per chunk step")
        for name in ("clock_token", "from_last_sample"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} = {getattr(self, name)!r} must be True or False")
        check_range("letter_s", self.letter_s, 0.1, 600.0, "s")

    @property
    def n_tokens(self) -> int:
        """Encoder tokens: the latent, the clock (if any), the H slave samples."""
        return 1 + int(self.clock_token) + self.history_steps


def ensemble_weights(n: int, coeff: float) -> np.ndarray:
    """ACT's temporal-ensembling weights (n,), w_i = exp(-coeff i), i = 0 the oldest chunk (not normalised)."""
    return np.exp(-coeff * np.arange(n))


def temporal_ensemble(chunks: np.ndarray, coeff: float) -> np.ndarray:
    """Whole-trial temporal ensembling: chunks (N, T, k, F) -> (N, T, F).

    Row t is the weighted mean of chunk[t - j, j] over j = 0 .. min(t, k - 1) (every chunk that
    predicted step t + 1), the oldest (largest j) with weight 1, each newer one exp(-coeff) less.
    """
    n, t_len, k, f = chunks.shape
    num = np.zeros((n, t_len, f))
    den = np.zeros(t_len)
    for t in range(t_len):
        ages = np.arange(min(t, k - 1), -1, -1)  # j, oldest first
        w = ensemble_weights(len(ages), coeff)
        num[:, t] = np.einsum("j,njf->nf", w, chunks[:, t - ages, ages])
        den[t] = w.sum()
    return num / den[None, :, None]


def _encoder(d: int, heads: int, ff: int, layers: int, dropout: float) -> nn.TransformerEncoder:
    layer = nn.TransformerEncoderLayer(d, heads, ff, dropout, batch_first=True)  # post-norm, ReLU: ACT's pre_norm=False
    return nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)


class ACTModel(SeqModel):
    """The transformer of the module doc. ``forward(x_hist, z)``: (B, H, 9), (B, latent) -> (B, k, 9), normalised."""

    kind = "act"

    def __init__(self, config: ACTConfig = ACTConfig(), seed: int = 0) -> None:
        super().__init__()
        self.config = config
        with_seed(seed, self._build)

    def _build(self) -> None:
        c = self.config
        d = c.d_model
        self.in_proj = nn.Linear(N_FEATURES, d)
        self.latent_proj = nn.Linear(c.latent_dim, d)
        self.enc_pos = nn.Parameter(0.02 * torch.randn(c.n_tokens, d))  # latent, clock, slave tokens
        if c.clock_token:
            self.clock_proj = nn.Linear(1, d)
        self.encoder = _encoder(d, c.n_heads, c.dim_feedforward, c.n_encoder_layers, c.dropout)
        self.queries = nn.Parameter(0.02 * torch.randn(c.chunk_steps, d))
        dec_layer = nn.TransformerDecoderLayer(d, c.n_heads, c.dim_feedforward, c.dropout, batch_first=True)
        self.decoder = nn.TransformerDecoder(dec_layer, c.n_decoder_layers, norm=nn.LayerNorm(d))
        self.head = nn.Linear(d, N_FEATURES)
        if c.from_last_sample:  # the master's chunk starts where the slave stands: identity, then learned
            self.skip = nn.Linear(N_FEATURES, N_FEATURES)
            with torch.no_grad():
                self.skip.weight.copy_(torch.eye(N_FEATURES))
                self.skip.bias.zero_()
        if c.use_vae:  # the CVAE's encoder: [CLS, slave now, k targets] -> mu, log sigma^2
            self.vae_cls = nn.Parameter(0.02 * torch.randn(1, d))
            self.vae_x_proj = nn.Linear(N_FEATURES, d)
            self.vae_y_proj = nn.Linear(N_FEATURES, d)
            self.vae_pos = nn.Parameter(0.02 * torch.randn(c.chunk_steps + 2, d))
            self.vae_encoder = _encoder(d, c.n_heads, c.dim_feedforward, c.n_vae_encoder_layers, c.dropout)
            self.vae_out = nn.Linear(d, 2 * c.latent_dim)

    @property
    def name(self) -> str:
        return "ACT" if self.config.use_vae else "ACT (no CVAE)"

    def train_config_changes(self) -> dict:
        """A training window is one sample (H inputs, whose last step is the first of the k targets');
        input noise 0.1, not the LSTMs' 0.3: with the skip from the slave's last sample the chunk's
        first steps are nearly the input, and without noise ACT learns to copy it (0 of 18 letters,
        docs/act.md); 0.3 blurs the start of the letter (8 of 18), 0.1 writes (five seeds, 93 %)."""
        return {"window_len": self.config.history_steps + self.config.chunk_steps - 1, "input_noise": 0.1}

    def forward(
        self, x_hist: torch.Tensor, z: torch.Tensor | None = None, t_s: torch.Tensor | None = None
    ) -> torch.Tensor:
        """x_hist (B, H, 9) normalised slave, oldest first; z (B, latent) or None (zeros); t_s (B,)
        seconds since the letter began (the clock token's input, needed with ``clock_token``) -> (B, k, 9)."""
        b = x_hist.shape[0]
        if z is None:
            z = x_hist.new_zeros(b, self.config.latent_dim)
        parts = [self.latent_proj(z)[:, None]]
        if self.config.clock_token:
            parts.append(self.clock_proj((t_s / self.config.letter_s)[:, None, None].to(x_hist.dtype)))
        tokens = torch.cat([*parts, self.in_proj(x_hist)], dim=1) + self.enc_pos  # (B, n_tokens, d)
        memory = self.encoder(tokens)
        tgt = self.queries.expand(b, -1, -1)  # (B, k, d)
        out = self.head(self.decoder(tgt, memory))  # (B, k, 9)
        return out + self.skip(x_hist[:, -1])[:, None] if self.config.from_last_sample else out

    def posterior(self, x_now: torch.Tensor, y_chunk: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The CVAE encoder: x_now (B, 9), y_chunk (B, k, 9) -> mu, log sigma^2, (B, latent) each."""
        b = x_now.shape[0]
        tokens = torch.cat(
            [self.vae_cls.expand(b, 1, -1), self.vae_x_proj(x_now)[:, None], self.vae_y_proj(y_chunk)], dim=1
        )
        out = self.vae_out(self.vae_encoder(tokens + self.vae_pos)[:, 0])
        return out[:, : self.config.latent_dim], out[:, self.config.latent_dim :]

    def fit_normaliser(self, x: np.ndarray, y: np.ndarray) -> dict[str, MinMax]:
        return {"x": MinMax.fit(x), "y": MinMax.fit(y)}

    def _pad(self, a: np.ndarray) -> np.ndarray:
        """(N, S, F) -> (N, H - 1 + S + k - 1, F): the first sample repeated before, the last after."""
        h, k = self.config.history_steps, self.config.chunk_steps
        return np.concatenate([np.repeat(a[:, :1], h - 1, axis=1), a, np.repeat(a[:, -1:], k - 1, axis=1)], axis=1)

    def prepare(self, x: np.ndarray, y: np.ndarray) -> dict[str, torch.Tensor]:
        """Padded streams x (slave at s), y (master at s + 1) and pad (True: a repeated target, left out).

        Before the trial the arm stands in its start pose, so the history's missing samples are
        the first one repeated (the stepper does the same after ``reset``); past the end the
        targets are padding and, as in ACT (``action_is_pad``), left out of the loss.
        """
        norm = self.require_normaliser()
        xn, yn = norm["x"](x)[:, :-1], norm["y"](y)[:, 1:]  # (N, T-1, 9) each
        pad = np.zeros(
            xn.shape[0:1] + (self.config.history_steps - 1 + xn.shape[1] + self.config.chunk_steps - 1,), bool
        )
        pad[:, self.config.history_steps - 1 + xn.shape[1] :] = True  # (N, P): the targets past the trial's end
        return {"x": to_tensor(self._pad(xn)), "y": to_tensor(self._pad(yn)), "pad": torch.from_numpy(pad)}

    def window_loss(
        self, streams: dict, trial: torch.Tensor, start: torch.Tensor, length: int, burn_in: int = 0
    ) -> torch.Tensor:
        """L1 over the chunk's real targets + kl_weight * KL (ACT's loss), window = H + k - 1 steps.

        The CVAE's noise is drawn from a generator seeded by the windows (trial, start): training
        runs mini-batch parts on parallel threads, and a shared generator would make the draws
        depend on their order. ``burn_in`` does not apply (each window is one sample).
        """
        h = self.config.history_steps
        xw = gather(streams["x"], trial, start, length)[:, :h]  # (B, H, 9)
        yw = gather(streams["y"], trial, start, length)[:, h - 1 :]  # (B, k, 9)
        keep = ~gather(streams["pad"][..., None], trial, start, length)[:, h - 1 :]  # (B, k, 1)
        kl = xw.new_zeros(())
        z = None
        if self.config.use_vae:
            mu, log_var = self.posterior(xw[:, -1], yw)
            rng = np.random.default_rng([*trial.tolist(), *start.tolist()])
            eps = torch.from_numpy(rng.standard_normal(mu.shape).astype(np.float32))
            z = mu + torch.exp(0.5 * log_var) * eps
            kl = (-0.5 * (1 + log_var - mu.pow(2) - log_var.exp())).sum(-1).mean()
        t_s = start.to(torch.float32) * self.config.model_period_s  # the window's last input sample
        err = (self(xw, z, t_s) - yw).abs() * keep
        l1 = err.sum() / (keep.sum() * N_FEATURES).clamp(min=1)
        return l1 + self.config.kl_weight * kl

    def chunks(self, x: np.ndarray, batch: int = 4096) -> np.ndarray:
        """Every chunk over whole trials: x (N, T, 9) raw slave -> (N, T, k, 9) normalised (z = 0)."""
        norm = self.require_normaliser()
        h = self.config.history_steps
        xn = self._pad(norm["x"](np.asarray(x, dtype=float)))[:, : x.shape[1] + h - 1]  # (N, H-1+T, 9)
        idx = np.arange(x.shape[1])[:, None] + np.arange(h)  # (T, H)
        windows = to_tensor(xn[:, idx].reshape(-1, h, N_FEATURES))  # (N T, H, 9)
        t_s = (torch.arange(x.shape[1], dtype=torch.float32) * self.config.model_period_s).repeat(x.shape[0])
        with torch.inference_mode():
            out = torch.cat([self(w, None, t) for w, t in zip(windows.split(batch), t_s.split(batch), strict=True)])
            out = out.numpy()
        return out.reshape(x.shape[0], x.shape[1], self.config.chunk_steps, N_FEATURES)

    def predict(self, x: np.ndarray) -> np.ndarray:
        """The closed loop's output over whole trials: temporal ensembles of the chunks, raw master units."""
        ens = temporal_ensemble(self.chunks(x).astype(np.float64), self.config.temporal_ensemble_coeff)
        return self.require_normaliser()["y"].inverse(ens)

    def stepper(self) -> ACTStepper:
        return ACTStepper(self)


class ACTStepper:
    """ACT in the closed loop: every 20 ms a chunk from the slave's last H samples, the temporal ensemble out.

    ``reset(n)`` starts n worlds (the history filled with their first sample, the ensemble
    empty); ``step(theta_s, dtheta_s, tau_s)`` returns the master's (theta, dtheta, tau_res)
    20 ms ahead, (n, 9) [rad, rad/s, N m]. ``last_chunk`` (n, k, 9) is the chunk just predicted
    (normalised). Each world's numbers are its own (``TransformerNumpy``): the same alone and
    in any batch.
    """

    def __init__(self, model: ACTModel) -> None:
        norm = model.require_normaliser()
        self.x_mm, self.y_mm = norm["x"], norm["y"]
        self.net = TransformerNumpy(model)
        c = model.config
        self.h, self.k, self.period_s = c.history_steps, c.chunk_steps, c.model_period_s
        self.weights = ensemble_weights(self.k, c.temporal_ensemble_coeff)
        self.n, self.t = 0, 0
        self.hist = np.zeros((0, self.h, N_FEATURES), dtype=np.float32)
        self.past = np.zeros((self.k, 0, self.k, N_FEATURES))  # ring of the last k chunks, by tick % k
        self.last_chunk = np.zeros((0, self.k, N_FEATURES), dtype=np.float32)

    def reset(self, n: int) -> None:
        check_size("n", n, 1, 1_000_000)
        self.n, self.t = n, 0
        self.hist = np.zeros((n, self.h, N_FEATURES), dtype=np.float32)
        self.past = np.zeros((self.k, n, self.k, N_FEATURES))

    def cell_step(self, x: np.ndarray) -> np.ndarray:
        """x (n, 9) raw slave -> (n, 9) raw master 20 ms ahead."""
        x = check_step_input(x, self.n)
        xn = self.x_mm(x).astype(np.float32)
        if self.t == 0:
            self.hist[:] = xn[:, None]
        else:
            self.hist[:, :-1] = self.hist[:, 1:].copy()
            self.hist[:, -1] = xn
        self.last_chunk = self.net.chunk(self.hist, self.t * self.period_s)  # (n, k, 9)
        self.past[self.t % self.k] = self.last_chunk
        ages = np.arange(min(self.t, self.k - 1), -1, -1)  # j, oldest first: chunk of tick t - j, element j
        w = self.weights[: len(ages)]
        num = sum(wi * self.past[(self.t - j) % self.k][:, j] for wi, j in zip(w, ages, strict=True))
        self.t += 1
        return self.y_mm.inverse(num / w.sum())

    def step(self, theta_s: np.ndarray, dtheta_s: np.ndarray, tau_s: np.ndarray) -> np.ndarray:
        return self.cell_step(np.concatenate([theta_s, dtheta_s, tau_s], axis=1))
