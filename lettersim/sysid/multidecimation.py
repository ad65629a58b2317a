"""The multi-decimation (MD) identification method (Sec. III; Adachi et al.).

A joint's characteristics spread over frequency: for joint 1, viscous friction D dominates
below D / J1 ~ 3 rad/s and the inertia J1 above it. One least-squares fit with one
pre-processing (LPF + decimation) must pass the band where J is excited, so it also passes
the sensor noise up to that band; in the regression

    tau1 = J1 ddtheta1 + D dtheta1 + c

the noise in dtheta1 then counts as motion, which biases D towards zero (errors in
variables) and scatters it. MD splits the data into bands instead: each band has its own
LPF and decimation, is fitted on its own, and supplies only the parameters it sees best;
the joined set takes J from the high band and D from the low band.

``md_demo`` shows it on joint 1 of both arms, driven by a multisine with low-frequency
lines (where D matters) and high-frequency lines (where J matters), with a noisy encoder.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import signal

from lettersim.checks import check_range
from lettersim.control.filters import lowpass_coeffs
from lettersim.params import EncoderConfig
from lettersim.sim.touch import build_pair_model, effective_params
from lettersim.sysid.experiments import DT_S, Plan, Recording, fade_envelope, multisine, nominal_pose, run_plans
from lettersim.sysid.identify import Preprocess, check_saturation, derivatives, lowpass, lstsq, window_rows

__all__ = [
    "Band",
    "HIGH_BAND",
    "LOW_BAND",
    "MDDemo",
    "MDDemoConfig",
    "MDFit",
    "SWEEP_SETTINGS",
    "fit_joint1",
    "md_demo",
    "md_plans",
    "multi_decimation",
]

PARAMS = ("J", "D")
# single-decimation settings (LPF cut-off [rad/s], decimation [samples of 1 ms]) compared with MD
SWEEP_SETTINGS = ((150.0, 5), (100.0, 5), (60.0, 10), (30.0, 20), (15.0, 50), (5.0, 100), (3.0, 100))


@dataclass(frozen=True)
class Band:
    """One band of the MD method: an LPF cut-off, a decimation, the parameters it supplies."""

    name: str
    cutoff_rad_s: float
    decimation: int
    supplies: tuple[str, ...]  # a subset of ("J", "D")
    order: int = 2  # first-order LPF sections, forward and backward (see ``Preprocess``)

    def __post_init__(self) -> None:
        _ = self.preprocess  # validates cut-off, order and decimation (cut-off below the decimated Nyquist)
        bad = [p for p in self.supplies if p not in PARAMS]
        if bad or not self.supplies:
            raise ValueError(
                f"band '{self.name}': supplies = {self.supplies!r}; allowed: a non-empty subset of {PARAMS}"
            )

    @property
    def preprocess(self) -> Preprocess:
        return Preprocess(self.cutoff_rad_s, self.order, self.decimation, DT_S)

    @property
    def period_s(self) -> float:
        """Sample period after decimation [s]."""
        return self.decimation * DT_S

    def response(self, w_rad_s: np.ndarray) -> np.ndarray:
        """Magnitude of the band's zero-phase LPF at frequencies ``w_rad_s`` (at 1 ms) [-]."""
        b, a = lowpass_coeffs(self.cutoff_rad_s, DT_S)
        _, h = signal.freqz(b, a, worN=np.asarray(w_rad_s, dtype=float) * DT_S)
        return np.abs(h) ** (2 * self.order)


# The high band passes every inertia line (up to 60 rad/s) and decimates to 5 ms; the low band
# keeps what lies well below 15 rad/s (D / J1 ~ 3 rad/s) and decimates to 50 ms.
HIGH_BAND = Band("high", 100.0, 5, ("J",))
LOW_BAND = Band("low", 15.0, 50, ("D",))


def fit_joint1(
    theta1: np.ndarray, tau1: np.ndarray, pre: Preprocess, window: tuple[int, int], what: str = "joint 1"
) -> dict[str, float]:
    """Least squares of tau1 = J ddtheta1 + D dtheta1 + c after one pre-processing.

    theta1, tau1: (K,) encoder angle [rad] and torque command [N m] at 1 ms. Returns
    {"J": kg m^2, "D": N m s/rad, "c": N m}.
    """
    thf = lowpass(theta1, pre.cutoff_rad_s, pre.period_s, pre.order)
    tf = lowpass(tau1, pre.cutoff_rad_s, pre.period_s, pre.order)
    dth, ddth = derivatives(thf, pre.period_s)
    idx = window_rows(window, pre, pre.period_s)
    phi = np.stack([ddth[idx], dth[idx], np.ones(len(idx))], axis=1)
    hint = f"lengthen the experiment or lower the decimation ({pre.decimation})"
    j, d, c = lstsq(phi, tf[idx], ("ddtheta1", "dtheta1", "1"), f"{what} (cut-off {pre.cutoff_rad_s} rad/s)", hint)
    return {"J": float(j), "D": float(d), "c": float(c)}


@dataclass(frozen=True, eq=False)
class MDFit:
    """Per-band fits and the joined parameters {"J": kg m^2, "D": N m s/rad}."""

    bands: tuple[Band, ...]
    per_band: tuple[dict[str, float], ...]
    joined: dict[str, float]


def multi_decimation(theta1: np.ndarray, tau1: np.ndarray, bands: Sequence[Band], window: tuple[int, int]) -> MDFit:
    """The MD method: fit each band on its own, take each parameter from the band that supplies it."""
    owners = [p for b in bands for p in b.supplies]
    if sorted(owners) != sorted(PARAMS):
        raise ValueError(f"bands supply {owners}; each of {PARAMS} must come from exactly one band (set Band.supplies)")
    per_band = tuple(fit_joint1(theta1, tau1, b.preprocess, window, f"band '{b.name}'") for b in bands)
    joined = {p: fit[p] for b, fit in zip(bands, per_band, strict=True) for p in b.supplies}
    return MDFit(tuple(bands), per_band, joined)


@dataclass(frozen=True)
class MDDemoConfig:
    """The designed MD demonstration on joint 1 (both arms, ``n_worlds`` noise seeds)."""

    noise_std_rad: float = 1e-3  # 20x EncoderConfig's default: a noisy sensor, where MD matters
    duration_s: float = 20.0  # excitation; the lowest line (0.5 rad/s) needs 12.6 s per cycle
    n_worlds: int = 4  # independent noise draws (and phases), run in one batch
    low_lines_rad_s: tuple[float, float] = (0.5, 3.0)  # where D dtheta1 is comparable to J ddtheta1
    n_low: int = 6
    low_amp_nm: float = 0.02  # torque of each low line [N m]
    high_lines_rad_s: tuple[float, float] = (8.0, 60.0)  # where J ddtheta1 dominates
    n_high: int = 10
    high_amp_nm: float = 0.015
    fade_s: float = 0.3
    bands: tuple[Band, ...] = (HIGH_BAND, LOW_BAND)
    single: Band = HIGH_BAND  # single-decimation LS: one pre-processing, which must pass the J band

    def __post_init__(self) -> None:
        check_range("noise_std_rad", self.noise_std_rad, 0.0, 0.1, "rad")
        check_range("duration_s", self.duration_s, 0.1, 300.0, "s")
        if not isinstance(self.n_worlds, (int, np.integer)) or not 1 <= self.n_worlds <= 64:
            raise ValueError(f"n_worlds = {self.n_worlds!r} must be an integer in [1, 64]")
        for name in ("low_lines_rad_s", "high_lines_rad_s"):
            lo, hi = getattr(self, name)
            check_range(f"{name}[0]", lo, 0.01, hi, "rad/s")
            check_range(f"{name}[1]", hi, lo, np.pi / DT_S, "rad/s")
        for name in ("low_amp_nm", "high_amp_nm"):
            check_range(name, getattr(self, name), 0.0, 0.3, "N m")
        check_range("fade_s", self.fade_s, 0.0, 5.0, "s")
        if self.duration_s < 2 * np.pi / self.low_lines_rad_s[0]:
            raise ValueError(
                f"duration_s = {self.duration_s} s is shorter than one cycle of the lowest line "
                f"({2 * np.pi / self.low_lines_rad_s[0]:.1f} s at {self.low_lines_rad_s[0]} rad/s): lengthen it "
                "or raise low_lines_rad_s[0]"
            )


def md_plans(cfg: MDDemoConfig = MDDemoConfig(), seed: int = 0) -> list[Plan]:
    """One plan per world: a PD hold at the nominal pose plus a low + high multisine on motor 1."""
    nom = nominal_pose()
    env, excitation = fade_envelope(cfg.fade_s, cfg.duration_s)
    n = len(env)
    low = np.geomspace(*cfg.low_lines_rad_s, cfg.n_low)
    high = np.geomspace(*cfg.high_lines_rad_s, cfg.n_high)
    plans = []
    for w in range(cfg.n_worlds):
        rng = np.random.default_rng([seed, w])
        tau = np.zeros((n, 3))
        tau[:, 0] = env * (
            multisine(low, np.full(cfg.n_low, cfg.low_amp_nm), n, DT_S, rng)
            + multisine(high, np.full(cfg.n_high, cfg.high_amp_nm), n, DT_S, rng)
        )
        plans.append(Plan(f"md_{w}", "md", np.repeat(nom[None], n, axis=0), tau, (excitation,), (0,)))
    return plans


@dataclass(frozen=True, eq=False)
class MDDemo:
    """Results of ``md_demo``: single-decimation LS and MD on the same recordings.

    ``ls`` and ``md`` hold one entry per (world, arm), in the order of ``cases``.
    """

    config: MDDemoConfig
    recordings: list[Recording]
    truth: dict[str, dict[str, float]]  # arm -> {"J", "D"}: the model's own (for error reporting only)
    cases: list[tuple[int, str]]  # (world, arm)
    ls: list[dict[str, float]]
    md: list[MDFit]

    def rel_errors(self, method: str) -> dict[str, np.ndarray]:
        """Signed relative errors per parameter, shape (n_cases,), of ``"ls"`` or ``"md"``."""
        if method not in ("ls", "md"):
            raise ValueError(f"method = {method!r}; allowed: 'ls', 'md'")
        est = self.ls if method == "ls" else [f.joined for f in self.md]
        return {
            p: np.array([e[p] / self.truth[arm][p] - 1 for e, (_, arm) in zip(est, self.cases, strict=True)])
            for p in PARAMS
        }

    def summary(self, sweep: Sequence[tuple[float, int]] = SWEEP_SETTINGS) -> dict:
        """Mean absolute relative errors of both methods (the JSON ``md_vs_ls`` block).

        ``single_sweep`` adds single-decimation LS at other settings: where MD is not better.
        """
        ls, md = self.rel_errors("ls"), self.rel_errors("md")
        single = self.config.single
        errors = self.sweep(sweep) if sweep else np.zeros((0, 2))
        return {
            "joint": 1,
            "low_frequency_parameter": "D",
            "noise_std_rad": self.config.noise_std_rad,
            "n_cases": len(self.cases),
            "ls": {
                "cutoff_rad_s": single.cutoff_rad_s,
                "decimation": single.decimation,
                "rel_error": {p: float(np.mean(np.abs(ls[p]))) for p in PARAMS},
            },
            "md": {
                "bands": [
                    {
                        "name": b.name,
                        "cutoff_rad_s": b.cutoff_rad_s,
                        "decimation": b.decimation,
                        "supplies": list(b.supplies),
                    }
                    for b in self.config.bands
                ],
                "rel_error": {p: float(np.mean(np.abs(md[p]))) for p in PARAMS},
            },
            "single_sweep": [
                {"cutoff_rad_s": c, "decimation": d, "rel_error": {"J": float(e[0]), "D": float(e[1])}}
                for (c, d), e in zip(sweep, errors, strict=True)
            ],
        }

    def sweep(self, settings: Sequence[tuple[float, int]]) -> np.ndarray:
        """Single-decimation LS at each (cut-off [rad/s], decimation): mean |rel. error| of (J, D), (n, 2)."""
        out = np.zeros((len(settings), 2))
        for i, (cut, dec) in enumerate(settings):
            pre = Preprocess(cut, 2, int(dec), DT_S)
            errs = []
            for w, arm in self.cases:
                theta, tau = self.recordings[w].arm(arm)
                fit = fit_joint1(theta[:, 0], tau[:, 0], pre, self.recordings[w].windows[0])
                errs.append([fit[p] / self.truth[arm][p] - 1 for p in PARAMS])
            out[i] = np.mean(np.abs(errs), axis=0)
        return out


def md_demo(cfg: MDDemoConfig = MDDemoConfig(), seed: int = 0) -> MDDemo:
    """Run the joint-1 experiment and identify (J1, D) by single-decimation LS and by MD."""
    recs = run_plans(md_plans(cfg, seed), encoder=EncoderConfig(noise_std_rad=cfg.noise_std_rad), seed=seed)
    model = build_pair_model()
    truth = {}
    for arm in ("master", "slave"):
        p = effective_params(model, arm).params  # the truth, for error reporting only
        truth[arm] = {"J": p.j[0], "D": p.d_nms_rad}
    cases, ls, md = [], [], []
    for w, rec in enumerate(recs):
        for arm in ("master", "slave"):
            check_saturation(rec, arm, "lower MDDemoConfig.low_amp_nm / high_amp_nm")
            theta, tau = rec.arm(arm)
            cases.append((w, arm))
            ls.append(fit_joint1(theta[:, 0], tau[:, 0], cfg.single.preprocess, rec.windows[0], "single LS"))
            md.append(multi_decimation(theta[:, 0], tau[:, 0], cfg.bands, rec.windows[0]))
    return MDDemo(cfg, recs, truth, cases, ls, md)
