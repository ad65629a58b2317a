"""The paper's claims, each measured under the protocol and given a verdict.

``reproduce`` writes ``results/claims.json``: one record per claim with the claim in words, the
measured figure, its interval, how many training and evaluation seeds it rests on, a verdict
(``reproduced`` / ``partly`` / ``not reproduced``) and a one-line reason. The verdict rules are
fixed before any run and stated in each reason:

- "writes", "fails" or neither at a height, and a difference between two models: the rules of
  ``studies.verdicts`` (80 % with a Wilson lower bound of 60 %; upper bound below 20 %; a
  permutation test on per-training-seed figures at p < 0.05).

C1-C3 rest on ``protocol.ProtocolResult``; C4 on the demonstrations' spectra; C5 on the sudden
height change of every PLT training seed; C6 on the identification.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from lettersim import spectrum
from lettersim.data import Dataset, g_low_rad_s
from lettersim.experiments import height_change_once, height_changes_at_once
from lettersim.metrics import permutation_test, t_interval
from lettersim.params import ABOVE_MM, INTERPOLATED_MM, LONG_PERIOD_S, PAPER_MASTER, PAPER_SLAVE
from lettersim.paths import data_path
from lettersim.studies.protocol import (
    TRAINING_SEEDS,
    Protocol,
    ProtocolResult,
    ensembles,
    evaluate_seeds,
    seed_checkpoints,
)
from lettersim.studies.verdicts import FAILS_HI, P_SIGNIFICANT, WRITES_LO, WRITES_RATE, fails, writes
from lettersim.sysid import run_sysid

__all__ = [
    "Claim",
    "claim_c1",
    "claim_c2",
    "claim_c3",
    "claim_c4",
    "claim_c5",
    "claim_c6",
    "measure_claims",
    "measure_model_claims",
]

SCARCELY = 0.1  # C5: a torque change under 10 % of the writing torque is "scarcely"
TABLE_II_LIKE = 0.25  # C6: identified values within +-25 % of Table II


@dataclass(frozen=True)
class Claim:
    id: str
    claim: str
    measured: str  # the figure in words, with units
    value: float | None
    interval: list | None  # [lo, hi], 95 %
    n_training_seeds: int
    n_eval_seeds: int
    verdict: str  # reproduced / partly / not reproduced
    reason: str

    def __post_init__(self) -> None:
        if self.verdict not in ("reproduced", "partly", "not reproduced"):
            raise ValueError(f"verdict = {self.verdict!r}; allowed: reproduced, partly, not reproduced")

    def to_dict(self) -> dict:
        return asdict(self)


def _writes(r) -> bool:
    return writes(r)


def _fails(r) -> bool:
    return fails(r)


def _both(first: bool, second: bool) -> str:
    """The verdict of a claim in two parts: reproduced where both hold, partly where one does."""
    return "reproduced" if first and second else ("partly" if first or second else "not reproduced")


def _fmt(r) -> str:
    return f"{r.rate:.0%} [{r.lo:.0%}, {r.hi:.0%}] of {r.n} letters"


def _seeds(result, model: str) -> tuple[int, int]:
    return len(result.checkpoints[model]), result.protocol.eval_seeds


def claim_c1(result, heights_mm=INTERPOLATED_MM) -> Claim:
    """C1: CONV cannot write the letter A at any (untrained) height."""
    rates = {h: result.rate("conv", h) for h in heights_mm}
    worst = max(rates, key=lambda h: rates[h].rate)
    failing = [h for h, r in rates.items() if _fails(r)]
    writing = [h for h, r in rates.items() if r.lo > FAILS_HI]
    if len(failing) == len(rates):
        verdict, why = "reproduced", f"upper bound < {FAILS_HI:.0%} at every height"
    elif writing:
        verdict, why = (
            "not reproduced",
            f"CONV succeeds at {', '.join(f'{h:g}' for h in writing)} mm (lower bound > {FAILS_HI:.0%})",
        )
    else:
        where = ", ".join(f"{h:g}" for h in failing) or "no height"
        verdict, why = "partly", f"fails (upper bound < {FAILS_HI:.0%}) only at {where} mm"
    return Claim(
        "C1",
        "CONV cannot write the letter A at any height (Sec. V-B, Fig. 8)",
        f"CONV's highest success rate over {', '.join(f'{h:g}' for h in heights_mm)} mm: "
        f"{_fmt(rates[worst])} at {worst:g} mm",
        rates[worst].rate,
        [rates[worst].lo, rates[worst].hi],
        *_seeds(result, "conv"),
        verdict,
        why,
    )


def claim_c2(result, heights_mm=INTERPOLATED_MM) -> Claim:
    """C2: MD captures the letter's characteristics, imperfectly (better than CONV, short of PLT)."""
    f1 = {m: np.mean([result.f1(m, h) for h in heights_mm], axis=0) for m in ("conv", "md")}
    rate = {m: np.mean([result.seed_rates(m, h) for h in heights_mm], axis=0) for m in ("md", "plt")}
    p_capture = permutation_test(f1["md"], f1["conv"])
    p_short = permutation_test(rate["md"], rate["plt"])
    captures = p_capture < P_SIGNIFICANT and f1["md"].mean() > f1["conv"].mean()
    imperfect = rate["md"].mean() < WRITES_RATE or (p_short < P_SIGNIFICANT and rate["md"].mean() < rate["plt"].mean())
    verdict = _both(captures, imperfect)
    return Claim(
        "C2",
        "MD captures the characteristics of the letter, though not perfectly (Sec. V-B, Fig. 8)",
        f"MD's mean letter F1 at {', '.join(f'{h:g}' for h in heights_mm)} mm {f1['md'].mean():.2f} "
        f"(CONV {f1['conv'].mean():.2f}, p = {p_capture:.3f}); MD's success {rate['md'].mean():.0%} "
        f"(PLT {rate['plt'].mean():.0%}, p = {p_short:.3f}), over training seeds",
        float(f1["md"].mean()),
        t_interval(f1["md"]),
        *_seeds(result, "md"),
        verdict,
        f"captures (F1 above CONV's, p < {P_SIGNIFICANT}): {'yes' if captures else 'no'}; imperfect "
        f"(success < {WRITES_RATE:.0%} or below PLT's, p < {P_SIGNIFICANT}): {'yes' if imperfect else 'no'}",
    )


def claim_c3(result, heights_mm=INTERPOLATED_MM, above_mm: float = ABOVE_MM) -> Claim:
    """C3: PLT writes at 25, 55 and 85 mm, not at 100 mm."""
    rates = {h: result.rate("plt", h) for h in (*heights_mm, above_mm)}
    writes = [h for h in heights_mm if _writes(rates[h])]
    stops = not _writes(rates[above_mm]) and rates[above_mm].rate < WRITES_RATE / 2
    if len(writes) == len(heights_mm) and stops:
        verdict = "reproduced"
    elif writes or stops:
        verdict = "partly"
    else:
        verdict = "not reproduced"
    top = heights_mm[-1]
    return Claim(
        "C3",
        "PLT writes the letter at the unlearned 25, 55 and 85 mm, not clearly at 100 mm (Sec. V-B, Fig. 10)",
        "PLT's success: " + "; ".join(f"{h:g} mm {_fmt(rates[h])}" for h in rates),
        rates[top].rate,
        [rates[top].lo, rates[top].hi],
        *_seeds(result, "plt"),
        verdict,
        f"writes (>= {WRITES_RATE:.0%}, lower bound >= {WRITES_LO:.0%}) at "
        f"{', '.join(f'{h:g}' for h in writes) or 'none'} of {', '.join(f'{h:g}' for h in heights_mm)} mm; "
        f"at {above_mm:g} mm {'below' if stops else 'not below'} {WRITES_RATE / 2:.0%}",
    )


def claim_c4(theta_share: np.ndarray, tau_share: np.ndarray, cutoff_rad_s: float) -> Claim:
    """C4: the angle's spectrum is low-frequency, the torque's broader. Shares (n_demos, 3) of each
    demonstration's energy below ``cutoff_rad_s`` (g_LOW of eq. 10)."""
    theta_share, tau_share = np.asarray(theta_share, float), np.asarray(tau_share, float)
    th, ta = theta_share.mean(axis=0), tau_share.mean(axis=0)
    low = bool((np.percentile(theta_share, 2.5, axis=0) >= 0.9).all())
    broader = bool((ta < th).all())
    verdict = _both(low, broader)
    worst = int(np.argmin(th))
    return Claim(
        "C4",
        "the angle's spectrum lies at low frequencies, the torque's is broader (Sec. IV-D, Fig. 7)",
        f"energy below g_LOW = {cutoff_rad_s:.2f} rad/s, mean over {len(theta_share)} demonstrations, joints 1-3: "
        f"theta {np.round(th, 3).tolist()}, tau_res {np.round(ta, 3).tolist()}",
        float(th[worst]),
        [float(np.percentile(theta_share[:, worst], 2.5)), float(np.percentile(theta_share[:, worst], 97.5))],
        0,
        len(theta_share),
        verdict,
        f"theta's share >= 90 % in 97.5 % of demonstrations on every joint: {'yes' if low else 'no'}; "
        f"tau's share below theta's on every joint: {'yes' if broader else 'no'} "
        "(interval: 2.5-97.5 % of demonstrations, weakest joint)",
    )


def claim_c5(dtheta2_rad: np.ndarray, dtau2_rel: np.ndarray, n_eval_seeds: int, from_to_mm=(55.0, 40.0)) -> Claim:
    """C5: after a sudden height change the angle changes, the torque scarcely. Per PLT training
    seed (n,): the mean change of theta2 [rad] and of tau_res2 relative to the writing torque."""
    dth, dta = np.asarray(dtheta2_rad, float), np.abs(np.asarray(dtau2_rel, float))
    ci_th, ci_ta = t_interval(dth), t_interval(dta)
    angle = bool(np.isfinite(ci_th).all() and (ci_th[0] > 0 or ci_th[1] < 0))
    scarcely = bool(np.isfinite(ci_ta).all() and ci_ta[1] < SCARCELY)
    verdict = _both(angle, scarcely)
    return Claim(
        "C5",
        "after a sudden change of the paper's height the output angle changes, the torque scarcely (Sec. V-B, Fig. 11)",
        f"paper {from_to_mm[0]:g} -> {from_to_mm[1]:g} mm: theta2 moves {dth.mean():+.3f} rad "
        f"[{ci_th[0]:+.3f}, {ci_th[1]:+.3f}], tau_res2 by {dta.mean():.1%} "
        f"[{ci_ta[0]:.1%}, {ci_ta[1]:.1%}] of its writing value",
        float(dta.mean()),
        ci_ta,
        len(dth),
        n_eval_seeds,
        verdict,
        f"the angle's change excludes 0: {'yes' if angle else 'no'}; the torque's change below "
        f"{SCARCELY:.0%} (upper bound): {'yes' if scarcely else 'no'} (t intervals over PLT's training seeds)",
    )


def claim_c6(identified: list[dict]) -> Claim:
    """C6: identification gives Table II-like values. ``identified``: one {arm: ArmParams} per sysid seed."""
    paper = {"master": PAPER_MASTER, "slave": PAPER_SLAVE}
    devs = []  # (seeds, params) relative deviation from Table II
    for run in identified:
        row = []
        for arm, ref in paper.items():
            got = run[arm]
            row += list(np.asarray(got.j_kg_m2) / np.asarray(ref.j_kg_m2) - 1)
            row += [getattr(got, k) / getattr(ref, k) - 1 for k in ("d_nms_rad", "gc1_nm", "gc2_nm", "gc3_nm")]
        devs.append(row)
    devs = np.abs(np.array(devs))
    worst = devs.max(axis=1)  # per seed
    ok = bool((worst <= TABLE_II_LIKE).all())
    share = float((devs <= TABLE_II_LIKE).mean())
    verdict = "reproduced" if ok else ("partly" if share >= 0.5 else "not reproduced")
    return Claim(
        "C6",
        "identification (Sec. III) gives values like Table II's",
        f"largest deviation of the 14 identified values from Table II: {worst.mean():.1%} "
        f"(over {len(identified)} identification seeds; {share:.0%} of values within {TABLE_II_LIKE:.0%})",
        float(worst.mean()),
        [float(worst.min()), float(worst.max())],
        0,
        len(identified),
        verdict,
        f"every value within {TABLE_II_LIKE:.0%} of Table II: {'yes' if ok else 'no'}; the simulated arms are built "
        "with Table II's values, so this checks the identification, not the device (interval: min-max over seeds)",
    )


def measure_model_claims(
    models: Sequence[str],
    seeds_dir=None,
    cache=None,
    fast: bool = False,
    progress: bool = False,
    seeds: Sequence[int] = TRAINING_SEEDS,
    ensemble: int | None = None,
    jobs: int = 1,
) -> dict:
    """C1-C3 asked of other models in CONV's, MD's and PLT's places (``models``: three names of
    ``MODELS`` in that order, e.g. the clock variants ``conv-t md-t plt-t``), by the same rules under
    the same protocol; returns {"models": {paper name: model}, "claims": [...], "protocol": ...}.

    ``ensemble``: each of the claims' units is a ``models.Ensemble`` of that many of ``seeds``,
    disjoint and in order (``protocol.ensembles``), so its permutation tests count ensembles.
    """
    if len(models) != 3:
        raise ValueError(f"models = {list(models)}: give three, in the places of CONV, MD and PLT")
    places = dict(zip(("conv", "md", "plt"), models, strict=True))
    ckpts = seed_checkpoints(tuple(models), tuple(seeds), seeds_dir)
    if ensemble is not None:
        ckpts = {m: ensembles(ps, ensemble) for m, ps in ckpts.items()}
    protocol = Protocol.sized(fast)
    got = evaluate_seeds(ckpts, protocol, cache=cache, progress=progress, jobs=jobs)
    asked = ProtocolResult(
        protocol,
        {p: got.checkpoints[m] for p, m in places.items()},
        {p: got.letters[m] for p, m in places.items()},
        {p: got.diverged.get(m) for p, m in places.items()},
    )
    claims = [claim_c1(asked), claim_c2(asked), claim_c3(asked)]
    return {
        "fast": bool(fast),
        "models": places,
        "training_seeds": list(seeds),
        "ensemble": ensemble,
        "claims": [c.to_dict() for c in claims],
        "protocol": got.to_dict(),
    }


def measure_claims(fast: bool = False, seeds_dir=None, cache=None, progress: bool = False, jobs: int = 1) -> dict:
    """Measure C1-C6 as ``reproduce`` does; returns {"claims": [...], "missing": [...], "protocol": ...}.

    C1-C3 and C5 need the shipped training seeds (``python -m lettersim train --seeds 0 1 2 3 4 --out
    data/models/seeds``); where they are missing those claims are left out and ``missing`` says why
    and how to make them. ``fast``: the protocol at 25/55/85/100 mm, one evaluation seed, one 15 s
    letter; one identification seed (else five). ``jobs``: training seeds evaluated at once
    (``protocol.evaluate_seeds``).
    """
    claims, missing, protocol_dict = [], [], None
    try:
        ckpts = seed_checkpoints(("conv", "md", "plt"), TRAINING_SEEDS, seeds_dir)
    except FileNotFoundError as err:
        ckpts = None
        missing.append(f"C1, C2, C3, C5 not measured: {err}")
    if ckpts is not None:
        protocol = Protocol.sized(fast)
        result = evaluate_seeds(ckpts, protocol, cache=cache, progress=progress, jobs=jobs)
        protocol_dict = result.to_dict()
        claims += [claim_c1(result), claim_c2(result), claim_c3(result)]
    ds = Dataset.load(data_path("demos", "demos_20ms"))
    g = g_low_rad_s(LONG_PERIOD_S)
    share = {
        name: np.stack([spectrum.energy_below(getattr(d, name), ds.period_s, g) for d in ds])
        for name in ("theta_s", "tau_res_s")
    }
    claims.append(claim_c4(share["theta_s"], share["tau_res_s"], g))
    if ckpts is not None:
        n_eval = 1 if fast else 5
        height_changes_at_once(ckpts["plt"], n_eval, jobs)
        changes = [height_change_once(p, n_eval, progress) for p in ckpts["plt"]]
        ok = [c.both_writing_s >= 0.2 for c in changes]
        dth = [float(np.mean(c.dtheta2_rad[k])) for c, k in zip(changes, ok, strict=True) if k.any()]
        dta = [
            float(np.mean(c.dtau2_nm[k] / c.tau2_writing_nm[k])) for c, k in zip(changes, ok, strict=True) if k.any()
        ]
        claims.append(claim_c5(dth, dta, n_eval))
    ids = [run_sysid(seed=s, fast=fast).identified for s in ((0,) if fast else range(5))]
    claims.append(claim_c6(ids))
    order = {c.id: c for c in claims}
    return {
        "fast": bool(fast),
        "rules": {
            "writes": f"pooled success >= {WRITES_RATE:.0%} and Wilson lower bound >= {WRITES_LO:.0%}",
            "fails": f"Wilson upper bound < {FAILS_HI:.0%}",
            "differs": f"permutation test on per-training-seed figures, p < {P_SIGNIFICANT}",
        },
        "claims": [order[k].to_dict() for k in sorted(order)],
        "missing": missing,
        "protocol": protocol_dict,
    }
