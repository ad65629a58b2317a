"""The strict letter score: each letter of a run on its own, every stroke, in the right order.

A run of a model writing alone lasts several 15 s letters (one demonstration's length). Each
letter is judged on the ink laid in its own 15 s window:

1. the ink is reduced to what it covers: one point per occupied ``cell_mm`` cell (the earliest
   time the pen was there), so a resting or retracing pen counts once; gaps between consecutive
   samples of one pen-down are filled first, so 20 ms ink covers what 1 kHz ink does;
2. the canonical letter is registered to those cells within the person's own trial-to-trial
   range (``Registration``: shift <= 6 mm, scale 0.85-1.15, slant <= 0.1 rad);
3. precision: the share of the cells within ``tol_mm`` of a stroke; coverage per stroke: the
   share of the stroke's length with ink within ``tol_mm``; F1 from the length-weighted coverage;
4. stroke order: each stroke's time is the median, over its covered length, of the first time
   ink lay there; the order is right when the times rise in the plan's order (Fig. 9: apex to
   lower left, apex to lower right, crossbar); judged only when every stroke is covered;
5. ink ratio: the cells inked over the cells of the registered letter drawn once; an A written
   twice side by side has about 2.

A letter succeeds when F1 >= ``f1_min``, every stroke is covered >= ``stroke_coverage_min``, the
order is right and the ink ratio is <= ``ink_ratio_max``. A run reports the share of its letters
that succeed. The thresholds were set on the 45 human demonstrations (notebook 06 shows their
distribution; ``Criteria`` says why each value).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from lettersim.metrics.letter import Registration, point_to_segments_mm, register_letter, stroke_samples
from lettersim.params import LETTER_S, SUCCESS_F1

__all__ = [
    "Criteria",
    "LetterVerdict",
    "RunScore",
    "check_ink",
    "check_strokes",
    "ink_cells",
    "letters_in_run",
    "score_letter",
    "score_run",
]

INK_LIMIT_MM = 100.0  # the sheet is 90 mm square (sim.touch.PAPER_HALF_MM = 45 mm): ink beyond 100 mm is not on it
STROKE_NAMES_A = ("apex to lower left", "apex to lower right", "crossbar")


@dataclass(frozen=True)
class Criteria:
    """What a letter must meet to count as written (calibrated on the 45 human letters)."""

    tol_mm: float = 2.0  # the pen's distance to a stroke that still counts as on it (as the whole-ink score)
    cell_mm: float = 0.5  # a ballpoint's line is ~0.5 mm wide: one cell is one line width
    f1_min: float = SUCCESS_F1  # the whole-ink score's threshold, kept (the 45 human letters: F1 >= 0.96)
    # A missing stroke still shows some "coverage" where the others cross or touch it (the
    # crossbar's ends lie on the legs; tests/test_strict_score.py); the human letters cover every
    # stroke >= 94 %. 70 % lies well between: a stroke must be mostly there, a hook or a late
    # landing does not fail it.
    stroke_coverage_min: float = 0.7
    # The human letters ink 1.02-1.16x their registered letter's cells at 1 kHz, 0.92-1.09x at
    # 20 ms (wobble, hooks at the ends); a letter written twice 3 mm apart inks about 1.7x (the
    # crossbars overlap). 1.4 lies between, with a margin of about 20 % on either side.
    ink_ratio_max: float = 1.4
    letter_s: float = LETTER_S  # one letter: one demonstration's length (Sec. V-A, 750 samples of 20 ms)
    bounds: Registration = field(default_factory=Registration)

    def __post_init__(self) -> None:
        for name, lo, hi in (
            ("tol_mm", 0.1, 20.0),
            ("cell_mm", 0.05, 5.0),
            ("f1_min", 0.0, 1.0),
            ("stroke_coverage_min", 0.0, 1.0),
            ("ink_ratio_max", 1.0, 100.0),
            ("letter_s", 0.1, 600.0),
        ):
            v = getattr(self, name)
            if not np.isfinite(v) or not lo <= v <= hi:
                raise ValueError(f"Criteria.{name} = {v!r} is out of range; allowed: [{lo}, {hi}]")


def check_strokes(strokes_mm, name: str = "strokes_mm") -> np.ndarray:
    """The planned strokes as a float array (S, 2, 2) [mm]; ``ValueError`` if they are not."""
    s = np.asarray(strokes_mm, dtype=float)
    if s.ndim != 3 or s.shape[1:] != (2, 2) or len(s) == 0:
        raise ValueError(f"{name} has shape {s.shape}; expected (S, 2, 2): S >= 1 strokes of (start, end) in mm")
    if not np.isfinite(s).all():
        raise ValueError(f"{name} holds NaN or infinite values; expected finite paper coordinates in mm")
    extent = float(np.ptp(s.reshape(-1, 2), axis=0).max())
    if extent < 1.0:
        raise ValueError(
            f"{name} spans only {extent:.3g} mm: looks like metres; give paper coordinates in mm (a letter spans 5-100)"
        )
    if np.abs(s).max() > INK_LIMIT_MM:
        raise ValueError(
            f"{name} reaches {np.abs(s).max():.4g} mm from the sheet's centre; allowed: within ±{INK_LIMIT_MM:g} mm"
        )
    return s


def check_ink(ink_xy_mm, ink_t_s=None, name: str = "ink_xy_mm") -> tuple[np.ndarray, np.ndarray | None]:
    """The ink (K, 2) [mm] and its times (K,) [s] as float arrays; ``ValueError`` on bad input.

    Refused: another shape than (K, 2) (no silent reshaping), NaN or infinite rows, ink farther
    than 100 mm from the sheet's centre, ink that looks like metres (all of it within 0.05 mm of
    the centre yet moving), times of another length, not finite, negative or going back.
    """
    ink = np.asarray(ink_xy_mm, dtype=float)
    if ink.ndim != 2 or ink.shape[1] != 2:
        raise ValueError(f"{name} has shape {ink.shape}; expected (K, 2): paper x, y in mm")
    bad = ~np.isfinite(ink).all(axis=1)
    if bad.any():
        raise ValueError(f"{name} has {int(bad.sum())} NaN or infinite rows of {len(ink)}; expected finite mm")
    if len(ink):
        far = float(np.abs(ink).max())
        if far > INK_LIMIT_MM:
            raise ValueError(
                f"{name} reaches {far:.4g} mm from the sheet's centre; allowed: within ±{INK_LIMIT_MM:g} mm"
            )
        if len(ink) > 1 and far <= 0.05 and np.ptp(ink, axis=0).max() > 0:
            raise ValueError(f"{name} lies within {far:.3g} mm of the sheet's centre: looks like metres; give mm")
    t = None
    if ink_t_s is not None:
        t = np.asarray(ink_t_s, dtype=float)
        if t.shape != (len(ink),):
            raise ValueError(f"ink_t_s has shape {t.shape}; expected ({len(ink)},): one time [s] per ink row")
        if len(t) and (not np.isfinite(t).all() or t.min() < 0):
            raise ValueError("ink_t_s holds NaN, infinite or negative times; expected seconds from the run's start")
        if len(t) > 1 and (np.diff(t) < 0).any():
            raise ValueError("ink_t_s goes back in time; expected the ink in the order it was laid")
    return ink, t


def ink_cells(ink_xy_mm: np.ndarray, ink_t_s: np.ndarray, cell_mm: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """What the ink covers: the centres (C, 2) [mm] of the occupied ``cell_mm`` cells and the
    first time (C,) [s] the pen was in each."""
    if len(ink_xy_mm) == 0:
        return np.zeros((0, 2)), np.zeros(0)
    ink_xy_mm, ink_t_s = _fill_gaps(np.asarray(ink_xy_mm, float), np.asarray(ink_t_s, float), cell_mm / 2)
    idx = np.floor(ink_xy_mm / cell_mm).astype(np.int64)
    cells, inverse = np.unique(idx, axis=0, return_inverse=True)
    first = np.full(len(cells), np.inf)
    np.minimum.at(first, inverse.ravel(), np.asarray(ink_t_s, dtype=float))
    return (cells + 0.5) * cell_mm, first


def _fill_gaps(xy: np.ndarray, t: np.ndarray, step_mm: float, max_mm: float = 1.5, max_s: float = 0.05):
    """Points every ``step_mm`` between consecutive ink samples of one pen-down (at most ``max_mm``
    and ``max_s`` apart), so that what the ink covers does not depend on the sampling period
    (1 kHz or 20 ms). Returns (xy, t) with the filled points appended."""
    if len(xy) < 2:
        return xy, t
    d = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    join = np.flatnonzero((d > step_mm) & (d <= max_mm) & (np.diff(t) <= max_s))
    if not len(join):
        return xy, t
    n = np.ceil(d[join] / step_mm).astype(int) - 1  # points inserted in each gap
    k = np.repeat(join, n)
    frac = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n) + 1) / np.repeat(n + 1, n)
    fill_xy = xy[k] + frac[:, None] * (xy[k + 1] - xy[k])
    fill_t = t[k] + frac * (t[k + 1] - t[k])
    return np.concatenate([xy, fill_xy]), np.concatenate([t, fill_t])


@dataclass(frozen=True)
class LetterVerdict:
    """One letter of a run, judged (see the module's docstring)."""

    index: int  # which letter of the run (0 = the first 15 s)
    f1: float
    coverage: float  # length-weighted over the strokes
    precision: float  # share of the inked cells near a stroke
    stroke_coverage: tuple[float, ...]  # per planned stroke
    stroke_time_s: tuple[float | None, ...]  # per stroke: median first-ink time over its covered length
    order: str  # "right", "wrong" or "incomplete" (a stroke is not covered enough to be judged)
    ink_ratio: float  # inked cells / cells of the registered letter drawn once
    n_cells: int
    success: bool
    reasons: tuple[str, ...]  # why it failed, in words (empty on success)
    registration: Registration = field(default_factory=Registration)

    def to_dict(self) -> dict:
        d = asdict(self)
        reg = d.pop("registration")
        d["registration"] = {k: reg[k] for k in ("shift_mm", "scale", "rotation_rad")}
        for k in ("f1", "coverage", "precision", "ink_ratio"):
            d[k] = round(float(d[k]), 4)
        d["stroke_coverage"] = [round(float(c), 4) for c in self.stroke_coverage]
        d["stroke_time_s"] = [None if t is None else round(float(t), 3) for t in self.stroke_time_s]
        d["reasons"] = list(self.reasons)
        return d


def score_letter(
    ink_xy_mm, ink_t_s, strokes_mm, criteria: Criteria = Criteria(), index: int = 0, stroke_names=None
) -> LetterVerdict:
    """Judge one letter's ink (K, 2) [mm], laid at ``ink_t_s`` (K,) [s], against the planned
    strokes (S, 2, 2) [mm], written in that order."""
    strokes = check_strokes(strokes_mm)
    ink, t = check_ink(ink_xy_mm, ink_t_s)
    if t is None:
        raise ValueError("ink_t_s is required: the stroke order is judged from the ink's times")
    names = stroke_names or (
        STROKE_NAMES_A if len(strokes) == 3 else tuple(f"stroke {j + 1}" for j in range(len(strokes)))
    )
    cells, first = ink_cells(ink, t, criteria.cell_mm)
    n_s = len(strokes)
    if len(cells) == 0:
        return LetterVerdict(
            index, 0.0, 0.0, 0.0, (0.0,) * n_s, (None,) * n_s, "incomplete", 0.0, 0, False, ("no ink",)
        )
    reg = register_letter(cells, strokes, criteria.bounds)
    placed = reg.apply(strokes)
    precision = float((point_to_segments_mm(cells, placed) <= criteria.tol_mm).mean())
    cover, times, lengths = [], [], []
    for a, b in placed:
        samples = stroke_samples(np.array([[a, b]]), criteria.cell_mm)
        d = np.sqrt(((samples[:, None, :] - cells[None]) ** 2).sum(-1))  # (P, C)
        near = d <= criteria.tol_mm
        covered = near.any(axis=1)
        cover.append(float(covered.mean()))
        lengths.append(float(np.linalg.norm(b - a)))
        t_first = np.where(near, first[None], np.inf).min(axis=1)[covered]
        times.append(float(np.median(t_first)) if len(t_first) else None)
    coverage = float(np.dot(cover, lengths) / sum(lengths))
    f1 = 0.0 if coverage + precision == 0 else 2 * coverage * precision / (coverage + precision)
    dense = stroke_samples(placed, criteria.cell_mm / 10)
    letter_cells = len(ink_cells(dense, np.zeros(len(dense)), criteria.cell_mm)[0])
    ratio = len(cells) / letter_cells
    if min(cover) < criteria.stroke_coverage_min:  # the order of strokes that are not there means nothing
        order = "incomplete"
    else:
        order = "right" if all(t1 < t2 for t1, t2 in zip(times[:-1], times[1:], strict=True)) else "wrong"
    reasons = []
    if f1 < criteria.f1_min:
        reasons.append(f"F1 {f1:.2f} < {criteria.f1_min:g}")
    for name, c in zip(names, cover, strict=True):
        if c < criteria.stroke_coverage_min:
            reasons.append(f"{name} covered {c:.0%} < {criteria.stroke_coverage_min:.0%}")
    if order == "wrong":
        ranked = np.argsort(times)
        reasons.append("strokes in the order " + ", ".join(names[j] for j in ranked))
    if ratio > criteria.ink_ratio_max:
        reasons.append(f"ink covers {ratio:.1f}x the letter's length > {criteria.ink_ratio_max:g}x (written twice?)")
    return LetterVerdict(
        index, f1, coverage, precision, tuple(cover), tuple(times), order, ratio, len(cells), not reasons,
        tuple(reasons), reg,
    )  # fmt: skip


@dataclass(frozen=True)
class RunScore:
    """Every letter of one run, judged; ``success_rate``: the share of letters that succeed."""

    letters: tuple[LetterVerdict, ...]

    @property
    def n_letters(self) -> int:
        return len(self.letters)

    @property
    def n_success(self) -> int:
        return sum(v.success for v in self.letters)

    @property
    def success_rate(self) -> float:
        return self.n_success / self.n_letters

    @property
    def f1_mean(self) -> float:
        return float(np.mean([v.f1 for v in self.letters]))

    def to_dict(self) -> dict:
        return {
            "success_rate": round(self.success_rate, 4),
            "n_letters": self.n_letters,
            "f1_mean": round(self.f1_mean, 4),
            "letters": [v.to_dict() for v in self.letters],
        }


def letters_in_run(duration_s: float, letter_s: float = LETTER_S) -> int:
    """The whole letters ``score_run`` judges in a run of ``duration_s`` [s], a new one every ``letter_s``
    [s]: one at least (a run shorter than one letter is one letter)."""
    return max(1, int(np.floor(duration_s / letter_s + 1e-9)))


def score_run(
    ink_xy_mm, ink_t_s, strokes_mm, duration_s: float | None = None, criteria: Criteria = Criteria()
) -> RunScore:
    """Judge every letter of a run: the ink (K, 2) [mm] laid at ``ink_t_s`` (K,) [s] from the run's
    start, a new letter every ``criteria.letter_s``.

    duration_s: the run's length [s]; its whole letters are judged (a run shorter than one letter
    is one letter), ink after the last whole letter is left out. None: as many letters as the
    ink's last time reaches.
    """
    ink, t = check_ink(ink_xy_mm, ink_t_s)
    if t is None:
        raise ValueError("ink_t_s is required: letters and the stroke order are told apart by the ink's times")
    strokes = check_strokes(strokes_mm)
    span = criteria.letter_s
    if duration_s is None:
        n = int(t.max() // span) + 1 if len(t) else 1
    else:
        if not np.isfinite(duration_s) or duration_s <= 0:
            raise ValueError(f"duration_s = {duration_s!r} s; expected a positive run length in s")
        n = letters_in_run(duration_s, span)
    letters = []
    for i in range(n):
        keep = (t >= i * span) & (t < (i + 1) * span)
        letters.append(score_letter(ink[keep], t[keep], strokes, criteria, index=i))
    return RunScore(tuple(letters))
