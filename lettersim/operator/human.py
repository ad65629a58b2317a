"""A human operator who writes through the master, batched over worlds.

The hand holds the master's stylus like a spring and damper (Cartesian impedance) around
where the person means the stylus to be. The person does not know the paper's height: each
stroke starts with a slow descent until the force felt through the master says "paper", and
that height is remembered for the next stroke. Writing pressure is regulated by feel (a slow
integral on the felt force), the position by sight (the pen on the slave's paper is watched
and errors corrected slowly). Trial to trial the letter's size, place, slant, timing,
pressure, stiffness and a small tremor vary, all from a seed.

The plan is updated at 100 Hz (a human's bandwidth is far lower); the impedance force is
computed every control period.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lettersim.checks import check_range, from_preset
from lettersim.operator.letters import DESCEND, HOLD, LETTER_A, LIFT, MOVE, WRITE, Letter

__all__ = ["CONTACT_BY", "HUMAN_PRESETS", "HumanConfig", "Operator", "TrialVariation", "human_config"]

CONTACT_BY = ("feel", "sight")


@dataclass(frozen=True)
class HumanConfig:
    """Typical values for a person writing with a haptic stylus; spreads are 1-sigma.

    The defaults are the operator the shipped demonstrations were made with (``HUMAN_PRESETS
    ["today"]``); ``HUMAN_PRESETS["varied"]`` is a person who varies more from letter to letter
    (docs/operator.md: what the literature says and what is an engineering estimate).
    """

    stiffness_n_m: float = 300.0  # hand stiffness, grip on a pen (~200-400 N/m)
    stiffness_spread: float = 0.1  # relative, per trial
    damping_ns_m: float = 6.0
    pressure_n: float = 1.0  # writing force the person aims for
    pressure_spread_n: float = 0.12
    size_spread: float = 0.05  # relative letter size, per trial
    size_min: float = 0.85  # size clip (metrics.letter.Registration.scale_range registers this range)
    size_max: float = 1.15
    offset_spread_mm: float = 2.0  # where on the sheet
    offset_max_mm: float = 6.0  # offset clip, per axis (Registration.max_shift_mm)
    slant_spread_rad: float = 0.03
    timing_spread: float = 0.04  # relative, per phase
    timing_min: float = 0.9  # clip of each phase's relative duration (tempo times phase factor)
    timing_max: float = 1.08  # the letter must fit in its 15 s (tests/test_operator.py)
    tempo_spread: float = 0.0  # relative, per letter: the whole letter faster or slower (0: none)
    pause_mean_s: float = 0.0  # hover before each descent, per stroke (0: the pen goes straight down)
    pause_spread_s: float = 0.0
    pause_max_s: float = 0.0  # pause clip, [0, pause_max_s]
    tremor_mm: float = 0.12  # physiological tremor amplitude (8-12 Hz)
    descend_mm_s: float = 20.0
    hover_mm: float = 8.0  # pen-up height above the remembered paper
    contact_felt_n: float = 0.3  # felt force that means "the pen is on the paper"
    # how a descent finds the paper: "feel" (the felt push passes contact_felt_n: today's) or
    # "sight" (the ink is seen to appear under the slave's pen, sight_delay_s later): the lead's
    # choice for a device with dry friction, whose felt push passes 0.3 N in the air (docs/device.md)
    contact_by: str = "feel"
    sight_delay_s: float = 0.2  # engineering estimate: a simple visual reaction time, ~0.2 s (Welford 1980)
    pressure_gain_m_ns: float = 0.01  # integral gain of pressure-by-feel [m/(N s)]
    vision_gain_1_s: float = 6.0  # how fast position errors seen on the paper are corrected
    plan_period_s: float = 0.01

    def __post_init__(self) -> None:
        check_range("stiffness_n_m", self.stiffness_n_m, 10.0, 5000.0, "N/m")
        check_range("stiffness_spread", self.stiffness_spread, 0.0, 0.3, "(relative)")
        check_range("damping_ns_m", self.damping_ns_m, 0.0, 200.0, "N s/m")
        check_range("pressure_n", self.pressure_n, 0.1, 3.0, "N")
        check_range("pressure_spread_n", self.pressure_spread_n, 0.0, 1.0, "N")
        check_range("size_spread", self.size_spread, 0.0, 0.3, "(relative)")
        check_range("size_min", self.size_min, 0.5, 1.0, "(relative)")
        check_range("size_max", self.size_max, 1.0, 1.5, "(relative)")
        check_range("offset_spread_mm", self.offset_spread_mm, 0.0, 10.0, "mm")
        check_range("offset_max_mm", self.offset_max_mm, 0.0, 20.0, "mm")
        check_range("slant_spread_rad", self.slant_spread_rad, 0.0, 0.2, "rad")
        check_range("timing_spread", self.timing_spread, 0.0, 0.3, "(relative)")
        check_range("timing_min", self.timing_min, 0.5, 1.0, "(relative)")
        check_range("timing_max", self.timing_max, 1.0, 1.5, "(relative)")
        check_range("tempo_spread", self.tempo_spread, 0.0, 0.3, "(relative)")
        check_range("pause_max_s", self.pause_max_s, 0.0, 2.0, "s")
        check_range("pause_mean_s", self.pause_mean_s, 0.0, self.pause_max_s, "s")
        check_range("pause_spread_s", self.pause_spread_s, 0.0, 1.0, "s")
        check_range("tremor_mm", self.tremor_mm, 0.0, 2.0, "mm")
        check_range("descend_mm_s", self.descend_mm_s, 1.0, 100.0, "mm/s")
        check_range("hover_mm", self.hover_mm, 2.0, 30.0, "mm")
        if self.contact_by not in CONTACT_BY:
            raise ValueError(f"contact_by = {self.contact_by!r} is not known; allowed: {', '.join(CONTACT_BY)}")
        check_range("sight_delay_s", self.sight_delay_s, 0.0, 1.0, "s")


# The operators a dataset can be collected with (``collect(operator=...)``, ``--operator``).
# "today": the defaults, bit for bit the operator of the shipped demonstrations. "varied": a
# person whose letters differ more in tempo and who pauses before putting the pen down. No
# within-writer coefficient of variation for these was found in the literature searched
# (docs/operator.md lists what was searched and what each source does say), so the values
# are engineering estimates, kept in the order the literature reports: letter size is the
# most invariant stroke feature, duration and force vary more (Teulings & Schomaker 1993,
# "Invariant properties between stroke features in handwriting", Acta Psychologica 82,
# abstract). Size, slant, place and pressure stay as today.
HUMAN_PRESETS: dict[str, HumanConfig] = {
    "today": HumanConfig(),
    "varied": HumanConfig(
        # engineering estimate: a 5 % spread of the whole letter's tempo, so the letter's
        # duration varies more than its size (5 %, unchanged), as Teulings & Schomaker 1993 order them
        tempo_spread=0.05,
        # engineering estimate: each phase 6 % on top (today 4 %), clipped within what fits
        # the 15 s letter with every pause at its maximum (tests/test_operator.py); tempo and
        # phases apart because trial-to-trial writing time and intra-task pauses are separate
        # sites of variability (Wann & Jones 1986, Human Movement Science 5, 275-296, abstract)
        timing_spread=0.06,
        timing_min=0.85,
        timing_max=1.12,
        # engineering estimate: a hover of about one stroke's time before each descent (the
        # modal handwriting stroke lasts ~100 ms: Schomaker, Nijtmans et al. 1995, "A taxonomy of
        # multimodal interaction in the human information processing system", ESPRIT 8579 MIAMI
        # report WP 1, sec. "Two-dimensional movement in time: handwriting, drawing, and pen
        # gestures"), spread 80 ms, at most 0.3 s
        pause_mean_s=0.1,
        pause_spread_s=0.08,
        pause_max_s=0.3,
    ),
}


def human_config(operator: str | HumanConfig) -> HumanConfig:
    """A ``HumanConfig`` from a preset's name (``HUMAN_PRESETS``) or the config itself."""
    return from_preset("operator", operator, HumanConfig, HUMAN_PRESETS)


@dataclass(frozen=True)
class TrialVariation:
    """One draw of a person's trial-to-trial variation, per world (leading axis N)."""

    scale: np.ndarray  # (N,)
    slant_rad: np.ndarray  # (N,)
    offset_mm: np.ndarray  # (N, 2)
    timing: np.ndarray  # (N, P) relative duration of each phase (tempo included)
    pressure_n: np.ndarray  # (N, S) aimed writing force per stroke
    stiffness_n_m: np.ndarray  # (N,)
    tremor_hz: np.ndarray  # (N, 3)
    tremor_phase: np.ndarray  # (N, 3)
    tempo: np.ndarray  # (N,) relative duration of the whole letter, before the clip
    pause_s: np.ndarray  # (N, S) hover before each stroke's descent [s]

    @classmethod
    def draw(cls, n: int, n_strokes: int, n_phases: int, cfg: HumanConfig, seeds) -> TrialVariation:
        """``n`` trials, trial i from its own generator ``default_rng(seeds[i])`` (batch-invariant).

        The draws come in a fixed order, the tempo and pauses last, so that a config without
        them (``tempo_spread = 0``, no pauses) draws exactly what the operator drew before they
        existed: the shipped demonstrations regenerate bit for bit.
        """
        rows = []
        for s in seeds:
            r = np.random.default_rng(s)
            scale = float(np.clip(r.normal(1.0, cfg.size_spread), cfg.size_min, cfg.size_max))
            slant = float(r.normal(0.0, cfg.slant_spread_rad))
            offset = np.clip(r.normal(0.0, cfg.offset_spread_mm, 2), -cfg.offset_max_mm, cfg.offset_max_mm)
            phase = r.normal(1.0, cfg.timing_spread, n_phases)
            pressure = np.clip(r.normal(cfg.pressure_n, cfg.pressure_spread_n, n_strokes), 0.6, 1.8)
            stiffness = float(cfg.stiffness_n_m * np.clip(r.normal(1.0, cfg.stiffness_spread), 0.7, 1.3))
            tremor_hz, tremor_phase = r.uniform(8.0, 12.0, 3), r.uniform(0, 2 * np.pi, 3)
            tempo = float(r.normal(1.0, cfg.tempo_spread))  # exactly 1.0 when the spread is 0
            pause = np.clip(r.normal(cfg.pause_mean_s, cfg.pause_spread_s, n_strokes), 0.0, cfg.pause_max_s)
            timing = np.clip(tempo * phase, cfg.timing_min, cfg.timing_max)
            rows.append((scale, slant, offset, timing, pressure, stiffness, tremor_hz, tremor_phase, tempo, pause))
        cols = list(zip(*rows, strict=True))
        return cls(*(np.array(c) for c in cols))


def _min_jerk(tau: np.ndarray) -> np.ndarray:
    tau = np.clip(tau, 0.0, 1.0)
    return tau**3 * (10 - 15 * tau + 6 * tau**2)


class Operator:
    """N operators writing ``letter`` once each, through the masters of N worlds.

    Positions are in each arm's base frame [m] (x forward, y left, z up from the shoulder);
    ``paper_forward_m`` maps paper coordinates onto it.
    """

    def __init__(
        self,
        n: int,
        paper_forward_m: float,
        letter: Letter = LETTER_A,
        cfg: HumanConfig = HumanConfig(),
        seed: int = 0,
        trial_ids=None,
    ) -> None:
        self.n, self.letter, self.cfg, self.paper_forward_m = n, letter, cfg, paper_forward_m
        trial_ids = range(n) if trial_ids is None else list(trial_ids)
        s = len(letter.strokes_mm)
        # the phase program: hold, then per stroke: descend, write, lift, move; then hold
        kinds = [HOLD] + [k for _ in range(s) for k in (DESCEND, WRITE, LIFT, MOVE)] + [HOLD]
        self.kinds = np.array(kinds)
        self.var = TrialVariation.draw(n, s, len(kinds), cfg, [[seed, int(t), 17] for t in trial_ids])
        self.strokes_mm = np.stack(
            [letter.transformed(self.var.scale[i], self.var.slant_rad[i], self.var.offset_mm[i]) for i in range(n)]
        )  # (N, S, 2, 2): the strokes each trial means to write
        base = {HOLD: letter.settle_s, DESCEND: np.inf, LIFT: letter.lift_s}
        dur = []
        for p, kind in enumerate(kinds):
            stroke = (p - 1) // 4
            if kind == WRITE:
                dur.append(letter.write_s[stroke])
            elif kind == MOVE:
                dur.append(letter.move_s[stroke])
            elif p == len(kinds) - 1:
                dur.append(np.inf)  # hold at home until the trial ends
            else:
                dur.append(base[kind])
        self.durations = np.array(dur)[None, :] * self.var.timing  # (N, P)
        # where each phase goes in xy: write along the stroke, move to the next stroke's start
        home = self.strokes_mm[:, 0, 0]
        to = np.zeros((n, len(kinds), 2))
        frm = np.zeros_like(to)
        cur = home.copy()
        for p, kind in enumerate(kinds):
            stroke = (p - 1) // 4
            frm[:, p] = cur
            if kind == WRITE:
                cur = self.strokes_mm[:, stroke, 1]
            elif kind == MOVE:
                cur = self.strokes_mm[:, stroke + 1, 0] if stroke + 1 < s else home
            to[:, p] = cur
        self._from, self._to = frm, to
        self._ar = np.arange(n)

    def start_tip_m(self, z_m: np.ndarray) -> np.ndarray:
        """Where each trial starts: over its first stroke's start at heights ``z_m`` (N,), (N, 3) [m].

        The experimenter places the stylus there; the operator still finds the paper by touch.
        """
        return self._paper_to_arm(self.strokes_mm[:, 0, 0], np.asarray(z_m, dtype=float))

    def begin(self, start_tip_m: np.ndarray) -> None:
        """Start the letter from the stylus position ``start_tip_m`` (N, 3) [m, arm frame]."""
        cfg, n = self.cfg, self.n
        self.phase = np.zeros(n, dtype=int)
        self.phase_t0 = np.zeros(n)
        self.start_tip = np.array(start_tip_m, dtype=float)
        self.z_paper = self.start_tip[:, 2] - cfg.hover_mm * 1e-3  # a first guess, corrected by touch
        self.z_found = np.zeros(n, dtype=bool)
        self.z_descend0 = self.start_tip[:, 2].copy()
        self.press_depth = self.var.pressure_n[:, 0] / self.var.stiffness_n_m
        self.vision = np.zeros((n, 2))
        self._target = self.start_tip.copy()
        self._target_prev = self.start_tip.copy()
        self._plan_t = -np.inf
        self._felt = np.zeros(n)
        # what the eye reports, sight_delay_s late: ink seen under the pen, per plan step
        self._seen = np.zeros((round(cfg.sight_delay_s / cfg.plan_period_s) + 1, n), dtype=bool)
        self._ink = np.zeros(n, dtype=bool)
        self.finished = np.zeros(n, dtype=bool)

    # ----------------------------------------------------------------- plan
    def _paper_to_arm(self, xy_mm: np.ndarray, z_m: np.ndarray) -> np.ndarray:
        out = np.empty((self.n, 3))
        out[:, 0] = self.paper_forward_m + xy_mm[:, 1] * 1e-3
        out[:, 1] = -xy_mm[:, 0] * 1e-3
        out[:, 2] = z_m
        return out

    def _arm_to_paper(self, tip_m: np.ndarray) -> np.ndarray:
        return np.stack([-tip_m[:, 1], tip_m[:, 0] - self.paper_forward_m], axis=1) * 1e3

    def _advance(self, t: float, felt_n: np.ndarray, pen_xy_mm: np.ndarray) -> None:
        cfg, ar = self.cfg, self._ar
        p = self.phase
        kind = self.kinds[p]
        elapsed = t - self.phase_t0
        done = elapsed >= self.durations[ar, p]
        if cfg.contact_by == "sight":
            self._seen = np.roll(self._seen, 1, axis=0)
            self._seen[0] = self._ink
            touched = (kind == DESCEND) & self._seen[-1]
        else:
            touched = (kind == DESCEND) & (felt_n > cfg.contact_felt_n)
        pause = self.var.pause_s[ar, np.clip((p - 1) // 4, 0, self.var.pause_s.shape[1] - 1)]
        gave_up = (kind == DESCEND) & (elapsed > 4.0 + pause)  # no paper within reach: lift and go on
        if touched.any():
            self.z_paper[touched] = self.tip[touched, 2]
            self.z_found[touched] = True
        nxt = done | touched | gave_up
        if nxt.any():
            last = len(self.kinds) - 1
            self.phase[nxt] = np.minimum(p[nxt] + 1, last)
            self.phase_t0[nxt] = t
            self.z_descend0[nxt] = self.tip[nxt, 2]
            stroke = np.clip((self.phase - 1) // 4, 0, self.var.pressure_n.shape[1] - 1)
            new_write = nxt & (self.kinds[self.phase] == WRITE)
            self.press_depth[new_write] = self.var.pressure_n[ar, stroke][new_write] / self.var.stiffness_n_m[new_write]
            self.finished |= self.phase == last
        p = self.phase
        kind = self.kinds[p]
        tau = (t - self.phase_t0) / np.where(np.isfinite(self.durations[ar, p]), self.durations[ar, p], 1.0)
        s = _min_jerk(tau)[:, None]
        xy = self._from[ar, p] + s * (self._to[ar, p] - self._from[ar, p])
        writing = kind == WRITE
        # pressure by feel: press deeper if it feels too light
        aim = self.var.pressure_n[ar, np.clip((p - 1) // 4, 0, self.var.pressure_n.shape[1] - 1)]
        self.press_depth += np.where(writing, cfg.pressure_gain_m_ns * (aim - felt_n) * cfg.plan_period_s, 0.0)
        # position by sight, while the pen is on the paper
        err = xy - pen_xy_mm
        self.vision += np.where(writing[:, None], cfg.vision_gain_1_s * err * cfg.plan_period_s, 0.0)
        # keep the correction while the pen comes up; forget it slowly on the way to the next stroke
        self.vision *= np.where(kind == MOVE, 0.98, 1.0)[:, None]
        hover = self.z_paper + cfg.hover_mm * 1e-3
        # a descent waits its pause at hover first (a pause of 0 changes nothing: t - t0 >= 0)
        pause = self.var.pause_s[ar, np.clip((p - 1) // 4, 0, self.var.pause_s.shape[1] - 1)]
        z = np.select(
            [kind == DESCEND, writing, kind == LIFT],
            [
                self.z_descend0 - cfg.descend_mm_s * 1e-3 * np.maximum(t - self.phase_t0 - pause, 0.0),
                self.z_paper - self.press_depth,
                self.z_descend0 + s[:, 0] * (hover - self.z_descend0),
            ],
            default=np.where(self.z_found, hover, self.start_tip[:, 2]),
        )
        target = self._paper_to_arm(xy + self.vision, z)
        tr = self.var
        tremor = cfg.tremor_mm * 1e-3 * np.sin(2 * np.pi * tr.tremor_hz * t + tr.tremor_phase)
        self._target_prev = self._target
        self._target = target + tremor
        self._plan_t = t

    # ----------------------------------------------------------------- step
    def force(
        self,
        t: float,
        tip_m: np.ndarray,
        tip_vel_m_s: np.ndarray,
        pen_tip_m: np.ndarray,
        ink: np.ndarray | None = None,
    ) -> np.ndarray:
        """The hand's force on the master's stylus, (N, 3) [N], in the arm's base frame.

        tip_m, tip_vel_m_s: the master stylus tip (felt by the hand); pen_tip_m: the slave's
        pen (seen on the paper), all (N, 3) in each arm's base frame; ink: (N,) whether the
        slave's pen leaves a trace now (what ``contact_by="sight"`` watches; None: none seen).
        """
        self.tip = tip_m
        if ink is not None:
            self._ink = np.asarray(ink, dtype=bool)
        if t - self._plan_t >= self.cfg.plan_period_s - 1e-9:
            self._advance(t, self._felt, self._arm_to_paper(pen_tip_m))
        a = min(1.0, (t - self._plan_t) / self.cfg.plan_period_s)
        target = self._target_prev + a * (self._target - self._target_prev)
        k = self.var.stiffness_n_m[:, None]
        f = k * (target - tip_m) - self.cfg.damping_ns_m * tip_vel_m_s
        self._felt = np.maximum(-f[:, 2], 0.0)  # pushing down is felt as the paper pushing up
        return f

    @property
    def pen_down(self) -> np.ndarray:
        """Whether each operator means the pen to be on the paper now, (N,)."""
        return self.kinds[self.phase] == WRITE
