"""The course's checked answers, formatted the ways a student could find them printed.

They live with the tests, not in the package a student installs: the numbers are computed here
from the check modules' own functions (what a check computes at grading time), and the code
answers of the build-it-yourself exercises are written out. ``tests/test_course_leaks.py``
searches the student notebooks, the docs, the installed package and the checks' messages for
each; each notebook's own test uses its module's list too.
"""

from __future__ import annotations

import functools

import numpy as np

from lettersim.course import (
    nb00_touch_pair,
    nb01_sysid,
    nb03_demonstrations,
    nb04_spectrum,
    nb05_training,
    nb06_heights,
    nb07_sampling_periods,
    nb08_successors,
)
from lettersim.course.verdict import compare_within_spread
from lettersim.data.preprocess import g_low_rad_s
from lettersim.models.multirate import MultiRateConfig, MultiRateLSTM
from lettersim.params import Gains
from lettersim.spectrum import suggest_period

__all__ = ["ANSWERS", "CODE", "answer_strings"]

# The code answers of the build-it-yourself exercises: the library's own reference implementation
# (which the checks compare against, and which ships by design) may hold the same lines.
CODE = {
    "np.linalg.lstsq(",
    "[ddth[idx], dth[idx]",
    "b0, a1 = a / (2 + a), (a - 2) / (a + 2)",
    "b0 * (u + u_prev) - a1 * y_prev",
    "j_n / 2 * pos - force",
    "gains.kf / 2 * (tau_res_m + tau_res_s)",
    "(a - 2) / (a + 2)",
    "b0 * (x[k] + x_prev)",
    'np.einsum("j,njf->nf", w, chunks[:, t - ages, ages])',
    "np.arange(min(t, k - 1), -1, -1)",
}


def _nb00() -> list[str]:
    m = nb00_touch_pair
    theta = m.encoder_still()
    ref = m.velocity_rms(theta, m.NOISE_CUTOFF_RAD_S)
    ratio = float(np.mean(ref / m.velocity_rms(theta, Gains().g_pd_rad_s)))
    out = [f"{ratio:.2f}x", str(np.round(ref * 1e3, 2).tolist()), str(np.round(ref, 5).tolist())]
    out += [f"{r * 1e3:.2f} mrad/s" for r in ref] + [f"{r:.2e} rad/s" for r in ref]
    answer, binds, _ = m.reach_table()
    return out + [f"{answer:.0f} mm", f"highest_mm = {answer:.0f}", f'binds_first = "{binds}"']


def _nb01() -> list[str]:
    """The errors measured at check time depend on the student's runs; notebook 01's own test
    searches for those."""
    return [
        'prediction_cutoff = "lower"',
        "Preprocess(cutoff_rad_s=60.0, decimation=10)",
        "np.linalg.lstsq(",
        "[ddth[idx], dth[idx]",
        '"D": "smaller"',
        f"noise_std_rad={nb01_sysid.MID_NOISE_RAD:g}",
        "noise_std_rad=5 *",
    ]


def _nb02() -> list[str]:
    """The run-based answers (exercises 1 and 2) come from the student's own runs; notebook 02's
    own test searches for those."""
    return [
        "b0, a1 = a / (2 + a), (a - 2) / (a + 2)",
        "b0 * (u + u_prev) - a1 * y_prev",
        "j_n / 2 * pos - force",
        "gains.kf / 2 * (tau_res_m + tau_res_s)",
        "Gains(g_dob_rad_s=15",
    ]


def _nb03() -> list[str]:
    m = nb03_demonstrations
    ref = m.held_pen_error_mm(m.HOLD_PERIOD_S)
    out = [f"{ref.mean():.2f} mm", f"{ref.mean():.3f} mm", f'= "{m._band(float(ref.mean()))}"']
    ok, table = m.hold_limit_table()
    for t in ok:
        out += [f"{t * 1e3:.0f} ms", f"longest_hold_s = {t:g}", f"{table[t][0]:.2f} mm"]
    return out


def _nb04() -> list[str]:
    m = nb04_spectrum
    g = g_low_rad_s(m.ST_D_S)
    out = [f"{g:.2f} rad/s", f"{g:.3f}", "pi / 0.6", "g_low_rad_s(0.6)", 'keeps_more = "theta"']
    share = m.kept_share("tau_res_s", g)[0]
    out += [f"{s * 100:.1f} %" for s in share] + [f"{s:.4f}" for s in share]
    ok, _ = m._accepted_periods()
    out += [f"longest_period_s = {t:g}" for t in ok] + [f"hold {t * 1e3:.0f} ms" for t in ok]
    per_joint = 1e3 * suggest_period(m.stack(m.HOLD_CHANNEL), m.STEP_S, energy=m.ENERGY)
    out += [str(np.round(per_joint).astype(int))]  # the library's suggestion per joint, joint 2 the answer
    return out + ["(a - 2) / (a + 2)", "b0 * (x[k] + x_prev)"]


def _nb05() -> list[str]:
    m = nb05_training
    p = m.HOLD_PERIODS_S
    model = MultiRateLSTM(
        MultiRateConfig(theta_period_s=p["theta"], dtheta_period_s=p["dtheta"], tau_period_s=p["tau"])
    )
    counts = m.input_changes(model)
    held, _ = m.copy_rmse(model)
    out = [f"{counts['theta']} changes", f"'theta': {counts['theta']}", f"'tau': {counts['tau']}"]
    out += [f"{held['theta'] * 1e3:.1f} mrad", f"{held['tau'] * 1e3:.1f} mN m", f"{held['theta']:.4f}"]
    g = g_low_rad_s(m.ST_D_S)
    out += [f"{g:.2f} rad/s", f"{g:.3f}", f"{g:.4g}"]
    for mode in ("hold", "interp"):
        rms = m.low_theta_rms(m.ST_D_S, mode)[0]
        out += [f"{rms * 1e3:.1f} mrad", f"{rms * 1e3:.2f} mrad", f"{rms:.4f}"]
    return list(dict.fromkeys(out))


@functools.lru_cache(maxsize=1)
def nb06_runs() -> dict:
    """One 15 s letter per setting of notebook 06 (the shipped PLT): the figures its verdicts print."""
    from lettersim.experiments import evaluate_model
    from lettersim.params import Timing
    from lettersim.paths import data_path

    m = nb06_heights
    plt_ckpt = data_path("models", "plt.pt")
    kw = dict(seeds=1, duration_s=15.0, progress=False)
    scores, trials = evaluate_model(plt_ckpt, [m.UNLEARNED_MM, m.BASE_MM], return_trials=True, **kw)
    out = {"unlearned": scores[:1], "base": m.run_figures((scores[1:], trials[1:]))}
    for name, extra in (
        ("slow", {"timing": Timing(model_period_s=m.SLOW_PERIOD_S)}),
        ("dob", {"gains": Gains(g_dob_rad_s=m.DOB_LOW_RAD_S)}),
    ):
        out[name] = m.run_figures(evaluate_model(plt_ckpt, [m.BASE_MM], return_trials=True, **kw, **extra))
    return out


def _nb06() -> list[str]:
    """About 8 s: one 15 s letter per setting, three batches."""
    m = nb06_heights
    runs = nb06_runs()
    s = runs["unlearned"]
    share = sum(r.letters_ok for r in s) / sum(r.n_letters for r in s)
    out = [f"at {m.UNLEARNED_MM:g} mm {sum(r.letters_ok for r in s)} of", f"letters succeed ({share:.0%})"]
    out.append(f"PLT {'writes' if share >= 0.5 else 'fails'} at {m.UNLEARNED_MM:g} mm")
    base = runs["base"]
    for key, field, unit in (("slow", "speed", "mm/s"), ("dob", "force", "N")):
        new = runs[key]
        name = "pen speed" if field == "speed" else "pen force"
        out.append(f"{name} {new[field].mean():.2f} {unit} against {base[field].mean():.2f} {unit}")
        out.append(f"{new[field].mean():.2f} {unit}")
    return out


def _nb07() -> list[str]:
    m = nb07_sampling_periods
    g = g_low_rad_s(m.ST_D_S)
    out = [f"{g:.2f} rad/s", f"{g:.3f} rad/s", f"{g:.1f} rad/s"]
    for c in m.CHANNELS:
        share = m.kept_share(c, g)[0]
        out += [str(np.round(share * 100, 1).tolist()), str(np.round(share * 100, 1))]
    for name in m.GROUPS:
        ok, _ = m.accepted_holds(name)
        out += [f"all: {t * 1e3:.0f} ms" for t in ok]
        per_joint = np.round(1e3 * m.suggest_period(m.stack(name), m._period_s(), energy=m.ENERGY)).astype(int)
        out.append(str(per_joint))
    best = (m.tied_with_best(m.shipped_sweep()) or set()) - {m.PLT_CELL_MS}  # PLT's cell is named in the question
    for th, ta in sorted(best):
        out += [f"({th:.0f}, {ta:.0f})", f"θ {th:.0f} / τ {ta:.0f} ms", f"theta {th:.0f} / tau {ta:.0f} ms"]
        out += [f"{th:.0f} ms / {ta:.0f} ms"]
    return out


def _nb08() -> list[str]:
    m = nb08_successors
    k = m.held_out()[2].shape[2]
    (first, b_first), (last, b_last) = m.horizon_rmse(0), m.horizon_rmse(k - 1)
    (old, b_old), (_, b_base) = m.weight_rmse(m.M_OLD), m.weight_rmse(m.M_BASE)
    out = [f'horizon_prediction = "{compare_within_spread(b_last, b_first, m.N_SE)}"']
    out += [f'weight_prediction = "{compare_within_spread(b_old, b_base, m.N_SE)}"']
    for v in (first, last, old):
        out += [f"{v:.4f}", f"{v * 1e3:.1f} mrad", f"{v * 1e3:.2f} mrad"]
    return out + ['np.einsum("j,njf->nf", w, chunks[:, t - ages, ages])', "np.arange(min(t, k - 1), -1, -1)"]


ANSWERS = {
    "nb00_touch_pair": _nb00,
    "nb01_sysid": _nb01,
    "nb02_bilateral": _nb02,
    "nb03_demonstrations": _nb03,
    "nb04_spectrum": _nb04,
    "nb05_training": _nb05,
    "nb06_heights": _nb06,
    "nb07_sampling_periods": _nb07,
    "nb08_successors": _nb08,
}  # check module -> its answers


@functools.cache
def answer_strings(module: str) -> tuple[str, ...]:
    """The answers of check module ``module`` (e.g. "nb00_touch_pair", or its full name)."""
    return tuple(ANSWERS[module.rsplit(".", 1)[-1]]())
