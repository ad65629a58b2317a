from dataclasses import replace

import numpy as np
import pytest
from scipy import stats

from lettersim.metrics import score_run
from lettersim.operator import (
    HUMAN_PRESETS,
    LETTER_A,
    HumanConfig,
    Operator,
    Teleop,
    TrialVariation,
    human_config,
    letter_a,
    teleoperate,
)
from lettersim.sim.touch import PEN_RADIUS_M, SHOULDER_HEIGHT_M


def test_letter_a_stroke_order_of_fig_9():
    s = LETTER_A.strokes_mm
    apex, left, right = s[0, 0], s[0, 1], s[1, 1]
    assert np.array_equal(s[1, 0], apex)  # both legs start at the apex
    assert apex[1] > left[1] and left[0] < apex[0] < right[0]  # upper middle, lower left, lower right
    assert s[2, 0, 0] < s[2, 1, 0] and s[2, 0, 1] == s[2, 1, 1]  # crossbar left to right
    assert np.array_equal(LETTER_A.home_mm, apex)  # starts and ends above the first stroke's start
    assert np.abs(s).max() <= 45.0  # on the 90 mm sheet


@pytest.mark.parametrize("preset", sorted(HUMAN_PRESETS))
def test_letter_fits_in_15_s(preset):
    """Every phase at its longest and every pause at its longest: the letter still ends in 15 s."""
    ls, cfg = LETTER_A, HUMAN_PRESETS[preset]
    timed = ls.settle_s + sum(ls.write_s) + sum(ls.move_s) + 3 * ls.lift_s
    descents = 15.0 / cfg.descend_mm_s + 2 * cfg.hover_mm / cfg.descend_mm_s
    pauses = len(ls.strokes_mm) * cfg.pause_max_s
    assert cfg.timing_max * (timed + descents) + pauses < ls.duration_s


def test_bad_letters_are_clear_errors():
    with pytest.raises(ValueError, match=r"shape \(S, 2, 2\)"):
        type(LETTER_A)("X", np.zeros((2, 2)), (1.0,), (1.0,))
    with pytest.raises(ValueError, match="pressure_n"):
        HumanConfig(pressure_n=10.0)


@pytest.mark.parametrize("height", [10.0, 70.0])
def test_the_operator_finds_the_paper_by_touch(height):
    tele = Teleop([height], seed=1)
    for _ in range(4000):
        tele.step()
    op = tele.operator
    assert op.z_found[0]
    found_mm = (op.z_paper[0] + SHOULDER_HEIGHT_M - PEN_RADIUS_M) * 1e3
    # the master sinks a little past the paper before the force is felt (soft bilateral link)
    assert found_mm == pytest.approx(height, abs=3.0)


def test_trials_vary_like_a_person_but_replay_from_a_seed():
    a = Teleop([40.0] * 5, seed=2).operator
    b = Teleop([40.0] * 5, seed=2).operator
    c = Teleop([40.0] * 5, seed=3).operator
    assert np.array_equal(a.strokes_mm, b.strokes_mm) and not np.array_equal(a.strokes_mm, c.strokes_mm)
    size = np.ptp(a.strokes_mm[..., 1], axis=(1, 2))
    assert size.std() > 0.5  # letter heights differ by about a millimetre or more
    assert np.ptp(a.var.pressure_n) > 0.1


def test_a_smaller_letter_can_be_planned():
    small = letter_a(30.0, 24.0)
    assert small.planned_length_mm() < LETTER_A.planned_length_mm()


# ---------------------------------------------------------------- operator presets


def _draw(cfg: HumanConfig, n: int, seed: int = 0) -> TrialVariation:
    return TrialVariation.draw(n, 3, 14, cfg, [[seed, t, 17] for t in range(n)])


def test_today_is_the_default_operator_with_no_tempo_and_no_pauses():
    assert HUMAN_PRESETS["today"] == HumanConfig() and human_config("today") is HUMAN_PRESETS["today"]
    var = _draw(HUMAN_PRESETS["today"], 200)
    assert np.array_equal(var.tempo, np.ones(200)) and np.array_equal(var.pause_s, np.zeros((200, 3)))
    assert var.timing.min() >= 0.9 and var.timing.max() <= 1.08  # the clip of the shipped demonstrations


def test_new_spreads_are_drawn_after_the_old_ones():
    """Tempo and pauses come last from each trial's generator: turning them on leaves the letter's
    size, slant, place, pressure, stiffness and tremor as today (bit for bit); the shipped data's
    own regeneration is tests/test_shipped_data.py."""
    today, varied = _draw(HUMAN_PRESETS["today"], 50), _draw(HUMAN_PRESETS["varied"], 50)
    for name in ("scale", "slant_rad", "offset_mm", "pressure_n", "stiffness_n_m", "tremor_hz", "tremor_phase"):
        assert np.array_equal(getattr(today, name), getattr(varied, name)), name
    assert not np.array_equal(today.timing, varied.timing)


def _censored_normal_moments(mu: float, sigma: float, lo: float, hi: float) -> tuple[float, float]:
    """Mean and SD of clip(N(mu, sigma), lo, hi), by quadrature (independent of the sampler)."""
    x = np.linspace(lo, hi, 20001)
    pdf = stats.norm.pdf(x, mu, sigma)
    p_lo, p_hi = stats.norm.cdf(lo, mu, sigma), stats.norm.sf(hi, mu, sigma)
    m1 = p_lo * lo + p_hi * hi + np.trapezoid(x * pdf, x)
    m2 = p_lo * lo**2 + p_hi * hi**2 + np.trapezoid(x**2 * pdf, x)
    return float(m1), float(np.sqrt(m2 - m1**2))


def _clipped_product_moments(cfg: HumanConfig) -> tuple[float, float]:
    """Mean and SD of clip(tempo * phase) with tempo ~ N(1, tempo_spread), phase ~ N(1, timing_spread)."""
    tempo = np.linspace(1 - 8 * cfg.tempo_spread, 1 + 8 * cfg.tempo_spread, 801)
    w = stats.norm.pdf(tempo, 1.0, cfg.tempo_spread)
    w /= w.sum()
    m = np.array([_censored_normal_moments(t, t * cfg.timing_spread, cfg.timing_min, cfg.timing_max) for t in tempo])
    mean = float((w * m[:, 0]).sum())
    second = float((w * (m[:, 1] ** 2 + m[:, 0] ** 2)).sum())
    return mean, float(np.sqrt(second - mean**2))


def _clipped_product_tails(cfg: HumanConfig) -> tuple[float, float]:
    """P(tempo * phase < timing_min) and P(> timing_max), tempo ~ N(1, tempo_spread), phase ~ N(1, timing_spread)."""
    tempo = np.linspace(1 - 8 * cfg.tempo_spread, 1 + 8 * cfg.tempo_spread, 801)
    w = stats.norm.pdf(tempo, 1.0, cfg.tempo_spread)
    w /= w.sum()
    lo = (w * stats.norm.cdf(cfg.timing_min, tempo, tempo * cfg.timing_spread)).sum()
    return float(lo), float((w * stats.norm.sf(cfg.timing_max, tempo, tempo * cfg.timing_spread)).sum())


def test_varied_draws_have_the_configured_spreads():
    """Over 4000 trials the tempo's SD, each phase's relative duration and the pauses match the
    configured distributions within sampling error (4 standard errors)."""
    cfg, n = HUMAN_PRESETS["varied"], 4000
    var = _draw(cfg, n, seed=5)
    se_sd = cfg.tempo_spread / np.sqrt(2 * (n - 1))  # standard error of a normal sample's SD
    assert var.tempo.std(ddof=1) == pytest.approx(cfg.tempo_spread, abs=4 * se_sd)
    assert var.tempo.mean() == pytest.approx(1.0, abs=4 * cfg.tempo_spread / np.sqrt(n))
    # phases of one letter share its tempo: judge one phase over the trials (independent draws)
    mean, sd = _clipped_product_moments(cfg)
    timing = var.timing[:, 5]
    assert timing.mean() == pytest.approx(mean, abs=4 * sd / np.sqrt(n))
    assert timing.std(ddof=1) == pytest.approx(sd, abs=4 * sd / np.sqrt(2 * (n - 1)))
    assert sd / mean > 0.07  # a phase varies more than today's 4 % (tempo and phase spreads together)
    # the clip: as many draws sit on each bound as the distribution puts beyond it (not just >= lo, <= hi)
    p_lo, p_hi = _clipped_product_tails(cfg)  # about 2.4 % and 6.5 %
    for share, p in (((timing == cfg.timing_min).mean(), p_lo), ((timing == cfg.timing_max).mean(), p_hi)):
        assert share == pytest.approx(p, abs=4 * np.sqrt(p * (1 - p) / n))
    assert ((timing > cfg.timing_min) & (timing < cfg.timing_max)).mean() == pytest.approx(1 - p_lo - p_hi, abs=0.02)
    pm, psd = _censored_normal_moments(cfg.pause_mean_s, cfg.pause_spread_s, 0.0, cfg.pause_max_s)
    pause = var.pause_s[:, 1]
    assert pause.mean() == pytest.approx(pm, abs=4 * psd / np.sqrt(n))
    assert pause.std(ddof=1) == pytest.approx(psd, abs=4 * psd / np.sqrt(2 * (n - 1)))
    p_zero = stats.norm.cdf(0.0, cfg.pause_mean_s, cfg.pause_spread_s)  # about 10.6 %: no pause
    p_max = stats.norm.sf(cfg.pause_max_s, cfg.pause_mean_s, cfg.pause_spread_s)  # about 0.6 %
    for share, p in (((pause == 0.0).mean(), p_zero), ((pause == cfg.pause_max_s).mean(), p_max)):
        assert share == pytest.approx(p, abs=4 * np.sqrt(p * (1 - p) / n))


def test_a_trial_s_draw_does_not_depend_on_its_batch():
    cfg = HUMAN_PRESETS["varied"]
    alone = Operator(1, 0.1, LETTER_A, cfg, seed=4, trial_ids=[3])
    batch = Operator(5, 0.1, LETTER_A, cfg, seed=4)
    assert np.array_equal(alone.durations[0], batch.durations[3])
    assert np.array_equal(alone.var.pause_s[0], batch.var.pause_s[3])


def test_a_varied_trial_writes_the_same_alone_and_in_a_batch():
    alone = teleoperate([40.0], 2.0, seed=3, trial_ids=[2], human="varied", progress=False)[0]
    batch = teleoperate([10.0, 40.0, 70.0], 2.0, seed=3, trial_ids=[0, 2, 5], human="varied", progress=False)[1]
    assert alone.ink_mask.sum() > 100  # the compared span holds ink, not only the descent
    for name in ("theta_s", "f_hand_m", "f_contact_n", "pen_xy_mm"):
        assert np.array_equal(getattr(alone, name), getattr(batch, name)), name


def test_a_pause_delays_the_pen_landing():
    """The first descent waits its pause at hover: a 0.5 s pause lands the pen 0.5 s later."""
    still = replace(HumanConfig(), pause_mean_s=0.5, pause_spread_s=0.0, pause_max_s=0.5)
    first_ink = []
    for cfg in (HumanConfig(), still):
        d = teleoperate([40.0], 3.0, seed=2, human=cfg, progress=False)[0]
        first_ink.append(d.t_s[d.ink_mask][0])
    assert first_ink[1] - first_ink[0] == pytest.approx(0.5, abs=0.03)


def test_the_varied_operator_still_writes_a_legible_a():
    """Two letters at each trained height under the varied preset: each passes the strict
    score (every stroke, in order, F1 >= 0.96) and returns home within its 15 s."""
    tele_heights = [10.0, 10.0, 40.0, 40.0, 70.0, 70.0]
    demos = teleoperate(tele_heights, 15.0, seed=0, human="varied", progress=False)
    for d in demos:
        run = score_run(d.ink_xy_mm, d.t_s[d.ink_mask], LETTER_A.strokes_mm, d.duration_s)
        letter = run.letters[0]
        assert letter.success, (d.paper_height_mm, d.meta["trial_id"], letter.to_dict())
    tele = Teleop(tele_heights, seed=0, human="varied")
    for _ in range(15000):
        tele.step()
    assert tele.operator.finished.all()


@pytest.mark.parametrize(
    "field, value, unit, allowed",
    [
        ("timing_max", 2.0, "", r"\[1.0, 1.5\]"),
        ("timing_min", 1.2, "", r"\[0.5, 1.0\]"),
        ("tempo_spread", -0.1, "", r"\[0.0, 0.3\]"),
        ("pause_max_s", 5.0, " s", r"\[0.0, 2.0\] s"),
        ("size_max", 2.0, "", r"\[1.0, 1.5\]"),
        ("offset_max_mm", 30.0, " mm", r"\[0.0, 20.0\] mm"),
    ],
)
def test_bad_operator_values_name_the_field_unit_and_range(field, value, unit, allowed):
    with pytest.raises(ValueError, match=rf"{field} = {value!r}{unit}.*allowed: {allowed}"):
        HumanConfig(**{field: value})


def test_a_pause_longer_than_its_clip_and_an_unknown_preset_are_clear_errors():
    with pytest.raises(ValueError, match=r"pause_mean_s = 0\.4 s .*allowed: \[0\.0, 0\.3\] s"):
        HumanConfig(pause_mean_s=0.4, pause_max_s=0.3)
    with pytest.raises(ValueError, match=r"'sloppy'.*\['today', 'varied'\]"):
        human_config("sloppy")


def test_a_disturbance_pushes_the_slave_and_the_person_corrects_by_the_same_model():
    from lettersim.operator import Disturbance, teleoperate

    kw = {"seed": 3, "progress": False}
    clean = teleoperate([40.0], 2.0, trial_ids=[5], **kw)[0]
    zero = teleoperate([40.0], 2.0, trial_ids=[5], disturbance=Disturbance((0.0, 0.0, 0.0)), **kw)[0]
    np.testing.assert_array_equal(zero.theta_s, clean.theta_s)  # a push of 0 N m is no push
    pushed = teleoperate([40.0], 2.0, trial_ids=[5], disturbance=Disturbance((0.03, 0.03, 0.03)), **kw)[0]
    moved = np.abs(pushed.theta_s - clean.theta_s).max()
    assert 1e-3 < moved < 0.2  # rad: the slave is pushed off the clean path, and the loop holds it
    # the master moves too (the push is reflected and the operator answers it), not only the slave
    assert np.abs(pushed.theta_m - clean.theta_m).max() > 1e-4
    # a trial's push is its own: the same alone as beside another trial
    pair = teleoperate([40.0, 70.0], 2.0, trial_ids=[5, 6], disturbance=Disturbance((0.03, 0.03, 0.03)), **kw)
    np.testing.assert_array_equal(pair[0].theta_s, pushed.theta_s)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"std_nm": (0.1, 0.1)}, "three torques"), ({"std_nm": (0.1, -1, 0)}, "three torques"), ({"hold_s": 0}, "hold_s")],
)
def test_a_bad_disturbance_is_a_clear_error(kwargs, match):
    from lettersim.operator import Disturbance

    with pytest.raises(ValueError, match=match):
        Disturbance(**kwargs)
