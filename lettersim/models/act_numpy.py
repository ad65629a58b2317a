"""The weights of an ``ACTModel`` run in NumPy float32 for the 20 ms closed loop, batch-invariant.

Inference only (z = 0, no dropout): the post-norm transformer encoder over [latent token, H
slave tokens] and the decoder of k queries (``torch.nn.TransformerEncoderLayer`` /
``TransformerDecoderLayer`` with ``batch_first``, ReLU, layer-norm eps as stored).

Batch invariance (as ``CellNet``): every product is a stack of per-world matrices,
(n, L, d) @ (d, e) or (n, heads, L, dh) @ (n, heads, dh, S), which NumPy's matmul runs as one
BLAS call per world on the same shapes whatever n is; softmax and layer norm reduce along a
world's own last axis. A world's chunk is then bit for bit the same alone and in a batch. The
decoder's self-attention over the queries sees no input, so it is computed once at load.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

__all__ = ["TransformerNumpy"]


def _np(t: torch.Tensor) -> np.ndarray:
    return np.ascontiguousarray(t.detach().numpy(), dtype=np.float32)


def _linear(mod) -> tuple[np.ndarray, np.ndarray]:
    return _np(mod.weight.T), _np(mod.bias)  # (in, out), (out,)


def _norm(mod) -> tuple[np.ndarray, np.ndarray, float]:
    return _np(mod.weight), _np(mod.bias), float(mod.eps)


def _layer_norm(x: np.ndarray, p: tuple[np.ndarray, np.ndarray, float]) -> np.ndarray:
    w, b, eps = p
    mu = x.mean(axis=-1, keepdims=True)
    xc = x - mu
    var = (xc * xc).mean(axis=-1, keepdims=True)
    return xc / np.sqrt(var + np.float32(eps)) * w + b


class _Attention:
    """``nn.MultiheadAttention`` (batch_first) weights: q from x, k and v from mem."""

    def __init__(self, mha) -> None:
        d = mha.embed_dim
        w, b = _np(mha.in_proj_weight), _np(mha.in_proj_bias)  # (3d, d), (3d,)
        self.wq, self.wk, self.wv = (np.ascontiguousarray(w[i * d : (i + 1) * d].T) for i in range(3))
        self.bq, self.bk, self.bv = (b[i * d : (i + 1) * d] for i in range(3))
        self.wo, self.bo = _linear(mha.out_proj)
        self.heads, self.dh = mha.num_heads, d // mha.num_heads
        self.scale = np.float32(1.0 / np.sqrt(self.dh))

    def _split(self, a: np.ndarray) -> np.ndarray:  # (n, L, d) -> (n, heads, L, dh)
        n, length, _ = a.shape
        return np.ascontiguousarray(a.reshape(n, length, self.heads, self.dh).transpose(0, 2, 1, 3))

    def __call__(self, x: np.ndarray, mem: np.ndarray) -> np.ndarray:
        q = self._split(x @ self.wq + self.bq)
        k = self._split(mem @ self.wk + self.bk)
        v = self._split(mem @ self.wv + self.bv)
        s = (q * self.scale) @ np.ascontiguousarray(k.transpose(0, 1, 3, 2))  # (n, heads, L, S)
        s = np.exp(s - s.max(axis=-1, keepdims=True))
        s /= s.sum(axis=-1, keepdims=True)
        o = (s @ v).transpose(0, 2, 1, 3).reshape(x.shape)  # (n, L, d)
        return np.ascontiguousarray(o) @ self.wo + self.bo


class _FeedForward:
    def __init__(self, layer) -> None:
        self.w1, self.b1 = _linear(layer.linear1)
        self.w2, self.b2 = _linear(layer.linear2)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return np.maximum(x @ self.w1 + self.b1, 0) @ self.w2 + self.b2


class TransformerNumpy:
    """``chunk(hist, t_s)``: (n, H, 9) normalised slave history float32 -> (n, k, 9) normalised chunk (z = 0)."""

    def __init__(self, model) -> None:
        for layer in [*model.encoder.layers, *model.decoder.layers]:
            if layer.norm_first or getattr(layer, "activation", None) is not F.relu:
                raise ValueError("TransformerNumpy runs post-norm ReLU layers only (ACT's pre_norm=False)")
        self.in_w, self.in_b = _linear(model.in_proj)
        with torch.no_grad():
            latent = model.latent_proj(torch.zeros(1, model.config.latent_dim))[0]  # z = 0: the bias
            self.latent = _np(latent + model.enc_pos[0])  # (d,)
        c = model.config
        self.clock = None
        if c.clock_token:  # (w, b + pos, scale): token = (t_s / letter_s) w + b + pos
            w, b = _linear(model.clock_proj)
            self.clock = (w[0], b + _np(model.enc_pos[1]), np.float32(1.0 / c.letter_s))
        self.pos = _np(model.enc_pos[1 + int(c.clock_token) :])  # (H, d)
        self.enc = [
            (_Attention(ly.self_attn), _norm(ly.norm1), _FeedForward(ly), _norm(ly.norm2))
            for ly in model.encoder.layers
        ]
        self.dec = [
            (_Attention(ly.self_attn), _norm(ly.norm1), _Attention(ly.multihead_attn), _norm(ly.norm2))
            + (_FeedForward(ly), _norm(ly.norm3))
            for ly in model.decoder.layers
        ]
        q = _np(model.queries)[None]  # (1, k, d): the same for every world
        sa, n1 = self.dec[0][:2]
        self.t0 = _layer_norm(q + sa(q, q), n1)  # the first layer's self-attention over the queries alone
        self.final = _norm(model.decoder.norm)
        self.head_w, self.head_b = _linear(model.head)
        self.skip = _linear(model.skip) if c.from_last_sample else None

    def chunk(self, hist: np.ndarray, t_s: float = 0.0) -> np.ndarray:
        """hist (n, H, 9); t_s: seconds since the letter began (the clock token's input, if any)."""
        n = hist.shape[0]
        first = 1 + (self.clock is not None)
        x = np.empty((n, self.pos.shape[0] + first, self.latent.shape[0]), dtype=np.float32)
        x[:, 0] = self.latent
        if self.clock is not None:
            w, b, scale = self.clock
            x[:, 1] = (np.float32(t_s) * scale) * w + b
        x[:, first:] = hist @ self.in_w + self.in_b + self.pos
        for attn, n1, ff, n2 in self.enc:
            x = _layer_norm(x + attn(x, x), n1)
            x = _layer_norm(x + ff(x), n2)
        t = np.repeat(self.t0, n, axis=0)  # (n, k, d)
        for i, (sa, n1, cross, n2, ff, n3) in enumerate(self.dec):
            if i:
                t = _layer_norm(t + sa(t, t), n1)
            t = _layer_norm(t + cross(t, x), n2)
            t = _layer_norm(t + ff(t), n3)
        out = _layer_norm(t, self.final) @ self.head_w + self.head_b
        if self.skip is not None:  # (n, 1, 9) @ (9, 9) per world: batch-invariant as the rest
            out = out + (hist[:, -1:] @ self.skip[0] + self.skip[1])
        return out
