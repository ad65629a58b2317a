"""The strict letter score on synthetic ink: each case with its expected verdict."""

from __future__ import annotations

import numpy as np
import pytest

from lettersim.metrics import Criteria, check_ink, ink_cells, letter_score, score_letter, score_run
from lettersim.operator import LETTER_A

A = LETTER_A.strokes_mm  # (3, 2, 2): apex->left, apex->right, crossbar
APEX, LEFT, RIGHT = A[0, 0], A[0, 1], A[1, 1]
BAR = A[2]


def trace(strokes, speed_mm_s: float = 20.0, pause_s: float = 1.0, t0_s: float = 0.2, dwell_s: float = 0.0):
    """Ink of a pen drawing each segment (S, 2, 2) in turn at 1 kHz, lifted for ``pause_s`` between
    strokes; ``dwell_s``: the pen rests that long at each stroke's start first. (ink (K, 2), t (K,))."""
    xy, ts, t = [], [], t0_s
    for a, b in np.asarray(strokes, dtype=float):
        n_dwell = int(round(dwell_s * 1e3))
        n = max(2, int(np.linalg.norm(b - a) / speed_mm_s * 1e3))
        pts = np.concatenate([np.repeat(a[None], n_dwell, 0), a + np.linspace(0, 1, n)[:, None] * (b - a)])
        xy.append(pts)
        ts.append(t + np.arange(len(pts)) * 1e-3)
        t = ts[-1][-1] + pause_s
    return np.concatenate(xy), np.concatenate(ts)


def raster(inside, lo, hi, spacing_mm: float = 1.0):
    """A pen filling the region ``inside(x, y)`` within the box lo..hi with lines ``spacing_mm`` apart."""
    segs = []
    for y in np.arange(lo[1], hi[1], spacing_mm):
        xs = np.arange(lo[0], hi[0], 0.25)
        xs = xs[inside(xs, np.full_like(xs, y))]
        if len(xs) > 1:
            segs.append([[xs[0], y], [xs[-1], y]])
    return trace(segs, speed_mm_s=200.0, pause_s=0.001)


def scribble(rng, lo, hi, n: int = 4000):
    """A random walk of the pen inside lo..hi, 1 kHz."""
    steps = rng.normal(0, 0.6, (n, 2))
    xy = np.clip(np.cumsum(steps, 0) + (np.asarray(lo) + hi) / 2, lo, hi)
    return xy, 0.2 + np.arange(n) * 1e-3


def verdict(ink, t):
    return score_letter(ink, t, A)


def in_triangle(x, y):
    h = APEX[1]
    w = RIGHT[0]
    return (y >= LEFT[1]) & (y <= h) & (np.abs(x) <= w * (h - y) / (2 * h))


CASES = {
    "exact A": (lambda: trace(A), True),
    "A shifted 4 mm": (lambda: trace(A + [4.0, -2.0]), True),
    "no crossbar": (lambda: trace(A[:2]), False),
    "left leg plus bar": (lambda: trace(A[[0, 2]]), False),
    "V": (lambda: trace([[[-20, 25], [0, -25]], [[0, -25], [20, 25]]]), False),
    "H": (lambda: trace([[[-20, 25], [-20, -25]], [[20, 25], [20, -25]], [[-20, 0], [20, 0]]]), False),
    "filled box": (lambda: raster(lambda x, y: np.ones_like(x, bool), (-20, -25), (20, 25)), False),
    "filled triangle": (lambda: raster(in_triangle, (-20, -25), (20, 25)), False),
    "random scribble": (lambda: scribble(np.random.default_rng(0), (-20, -25), (20, 25)), False),
    "the letter twice 3 mm apart": (lambda: trace(np.concatenate([A, A + [3.0, 0.0]])), False),
    "scribble box plus a dwelling pen": (lambda: dwelling_scribble(), False),
    "right strokes in the wrong order": (lambda: trace(A[[2, 1, 0]]), False),
}


def dwelling_scribble():
    """The letter, the pen resting 5 s at each stroke's start, and a box of scribble in a corner."""
    return _concat(trace(A, dwell_s=5.0), scribble(np.random.default_rng(1), (24, 26), (40, 42), n=6000))


def _concat(first, second):
    (x1, t1), (x2, t2) = first, second
    return np.concatenate([x1, x2]), np.concatenate([t1, t2 + t1[-1] + 0.5])


@pytest.mark.parametrize("case", list(CASES))
def test_synthetic_ink_verdicts(case):
    make, expected = CASES[case]
    v = verdict(*make())
    assert v.success is expected, (case, v.reasons, v.f1, v.stroke_coverage, v.order, v.ink_ratio)
    if expected:
        assert v.reasons == () and v.order == "right"
    else:
        assert v.reasons, case


def test_why_each_fails():
    """Each failure is for its own reason, named in words."""
    no_bar = verdict(*trace(A[:2]))
    assert no_bar.f1 >= 0.8  # the whole-ink F1 alone would pass it (it did: 0.93)
    assert no_bar.stroke_coverage[2] < 0.5 and min(no_bar.stroke_coverage[:2]) > 0.95
    assert any("crossbar covered" in r for r in no_bar.reasons)
    wrong = verdict(*trace(A[[2, 1, 0]]))
    assert wrong.f1 > 0.95 and min(wrong.stroke_coverage) > 0.95 and wrong.order == "wrong"
    assert wrong.reasons == ("strokes in the order crossbar, apex to lower right, apex to lower left",)
    twice = verdict(*trace(np.concatenate([A, A + [3.0, 0.0]])))
    assert twice.ink_ratio > 1.6 and any("written twice" in r for r in twice.reasons)
    dwell = verdict(*dwelling_scribble())
    old = letter_score(*dwelling_scribble()[:1], A)  # by samples, the resting pen outweighs the scribble
    assert old.f1 > 0.8  # the whole-ink score passes it
    assert dwell.precision < 0.6 and not dwell.success  # by covered cells, 15 s of resting pen weigh nothing


def _part(stroke, lo: float, hi: float):
    """The piece of ``stroke`` (2, 2) from ``lo`` to ``hi`` of its length."""
    a, b = np.asarray(stroke, dtype=float)
    return [a + lo * (b - a), a + hi * (b - a)]


def test_three_quarters_of_each_stroke_with_stray_ink_fails_on_f1_alone():
    """Legs drawn 20-80 %, the crossbar 25-75 % (each stroke covered >= 0.7, in order), and a 24 mm
    line 20 mm below the letter: F1 just under 0.8 is the one reason it fails."""
    drawn = [_part(A[0], 0.2, 0.8), _part(A[1], 0.2, 0.8), _part(A[2], 0.25, 0.75), [[-12, -45], [12, -45]]]
    ink, t = trace(drawn)
    v = verdict(ink, t)
    assert 0.75 < v.f1 < 0.8 and not v.success and v.reasons == (f"F1 {v.f1:.2f} < 0.8",)
    assert min(v.stroke_coverage) > 0.72 and v.order == "right" and v.ink_ratio < 1.0 and v.precision < 0.8
    assert score_letter(ink, t, A, Criteria(f1_min=0.75)).success  # nothing else holds it back


def test_ink_beyond_the_pens_tolerance_counts_against_precision():
    """The letter and a copy of its crossbar 4 mm below: of about 330 cells the copy's 40 that lie
    more than 2 mm from every stroke are off (precision 290/330 = 0.88); 1.5 mm below, all are on."""
    for offset, lo, hi in ((4.0, 0.86, 0.90), (1.5, 1.0, 1.0)):
        ink, t = trace(np.concatenate([A, A[2:] + [0.0, -offset]]))
        v = verdict(ink, t)
        assert lo <= v.precision <= hi, (offset, v.precision, v.n_cells)
    assert 320 <= v.n_cells <= 340


def test_exact_letter_scores_one():
    v = verdict(*trace(A))
    assert v.f1 == pytest.approx(1.0, abs=0.01)
    assert v.stroke_coverage == pytest.approx((1.0, 1.0, 1.0), abs=0.01)
    assert v.stroke_time_s[0] < v.stroke_time_s[1] < v.stroke_time_s[2]
    assert 0.9 < v.ink_ratio < 1.1


def test_a_dwelling_pen_counts_once():
    """Resting 5 s at each stroke's start changes nothing: the ink covers the same cells."""
    plain, dwelt = verdict(*trace(A)), verdict(*trace(A, dwell_s=5.0))
    assert dwelt.n_cells == plain.n_cells
    assert dwelt.precision == plain.precision and dwelt.success


def test_each_letter_of_a_run_on_its_own():
    """Three 15 s letters, the second without its crossbar: two of three succeed, though the
    overlaid ink of the whole run covers every stroke."""
    parts = [trace(A, t0_s=0.5), trace(A[:2], t0_s=15.5), trace(A, t0_s=30.5)]
    ink = np.concatenate([p[0] for p in parts])
    t = np.concatenate([p[1] for p in parts])
    run = score_run(ink, t, A, duration_s=45.0)
    assert [v.success for v in run.letters] == [True, False, True]
    assert run.success_rate == pytest.approx(2 / 3)
    assert score_letter(ink, t, A).stroke_coverage[2] == pytest.approx(1.0, abs=0.01)  # all at once hides it
    d = run.to_dict()
    assert d["n_letters"] == 3 and d["letters"][1]["success"] is False
    assert len(d["letters"][1]["stroke_coverage"]) == 3


def test_a_run_without_ink_in_a_letter_fails_that_letter():
    ink, t = trace(A, t0_s=0.5)
    run = score_run(ink, t, A, duration_s=45.0)
    assert [v.success for v in run.letters] == [True, False, False]
    assert run.letters[2].reasons == ("no ink",)


def test_cells_keep_the_first_time():
    xy = np.array([[0.1, 0.1], [0.2, 0.2], [3.0, 3.0], [0.3, 0.3]])
    cells, first = ink_cells(xy, np.array([1.0, 2.0, 3.0, 4.0]), 0.5)
    assert cells.tolist() == [[0.25, 0.25], [3.25, 3.25]]
    assert first.tolist() == [1.0, 3.0]


@pytest.mark.parametrize(
    "ink, t, strokes, match",
    [
        (np.full((10, 2), np.nan), np.arange(10.0), A, r"10 NaN or infinite rows of 10"),
        (np.zeros((10, 3)), np.arange(10.0), A, r"shape \(10, 3\); expected \(K, 2\)"),
        (trace(A)[0], trace(A)[1], A * 1e-3, r"looks like metres"),
        (trace(A)[0] * 1e-3, trace(A)[1], A, r"looks like metres"),
        (trace(A)[0] * 1e3, trace(A)[1], A, r"allowed: within ±100 mm"),
        (trace(A)[0], trace(A)[1][:-1], A, r"ink_t_s has shape"),
        (trace(A)[0], trace(A)[1][::-1], A, r"goes back in time"),
        (trace(A)[0], None, A, r"ink_t_s is required"),
        (trace(A)[0], trace(A)[1], A[:, 0], r"expected \(S, 2, 2\)"),
    ],
)
def test_bad_input_is_refused(ink, t, strokes, match):
    with pytest.raises(ValueError, match=match):
        score_run(ink, t, strokes, duration_s=45.0)


def test_nan_rows_among_good_ink_are_refused():
    ink, t = trace(A)
    ink[::10] = np.nan
    with pytest.raises(ValueError, match=r"NaN or infinite rows"):
        check_ink(ink, t)


def test_criteria_validate():
    with pytest.raises(ValueError, match=r"Criteria.stroke_coverage_min = 1.5 is out of range; allowed: \[0.0, 1.0\]"):
        Criteria(stroke_coverage_min=1.5)
    with pytest.raises(ValueError, match=r"duration_s = -1"):
        score_run(*trace(A), A, duration_s=-1.0)


def test_the_human_letters_succeed():
    """Calibration: all 45 demonstrations (the shipped 20 ms copy) are letters that succeed."""
    from lettersim.data import Dataset
    from lettersim.paths import data_path

    ds = Dataset.load(data_path("demos", "demos_20ms"))
    verdicts = [score_run(d.ink_xy_mm, d.t_s[d.ink_mask], A, d.duration_s).letters[0] for d in ds]
    assert len(verdicts) == 45 and all(v.success for v in verdicts), [v.reasons for v in verdicts if not v.success]
    # the 20 ms copy: its gaps filled, it covers what the 1 kHz ink does (there: every stroke >= 94 %)
    assert min(v.f1 for v in verdicts) > 0.9 and min(min(v.stroke_coverage) for v in verdicts) > 0.9
    assert 0.85 < min(v.ink_ratio for v in verdicts) and max(v.ink_ratio for v in verdicts) < Criteria().ink_ratio_max


def test_score_cli_scores_a_folder(tmp_path, capsys):
    import json

    from lettersim.__main__ import main

    good, t = trace(A, t0_s=0.5)
    np.savez(tmp_path / "a_good.npz", ink_xy_mm=good, ink_t_s=t, reference_strokes_mm=A, duration_s=15.0)
    bar, t_bar = trace(A[:2], t0_s=0.5)
    np.savez(tmp_path / "b_no_bar.npz", ink_xy_mm=bar, ink_t_s=t_bar, reference_strokes_mm=A)
    assert main(["score", str(tmp_path), "--json"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1
    out = json.loads(lines[0])
    assert [r["file"].rsplit("/", 1)[-1] for r in out["files"]] == ["a_good.npz", "b_no_bar.npz"]
    assert [r["success_rate"] for r in out["files"]] == [1.0, 0.0] and out["success_rate"] == 0.5
    letter = out["files"][1]["letters"][0]
    assert letter["success"] is False and letter["stroke_coverage"][2] < 0.7 and letter["order"] == "incomplete"
    alone = score_letter(bar, t_bar, A)  # the same letter scored directly: the file changes nothing
    assert letter["f1"] == pytest.approx(alone.f1, abs=1e-3) and letter["f1"] > 0.8  # passes F1, fails the bar
    assert letter["stroke_coverage"] == pytest.approx(list(alone.stroke_coverage), abs=1e-3)


def test_score_cli_says_what_is_wrong(tmp_path, capsys):
    from lettersim.__main__ import main

    np.savez(tmp_path / "x.npz", ink_xy_mm=np.zeros((3, 2)))
    assert main(["score", str(tmp_path / "x.npz")]) == 2
    assert "lacks ink_t_s, reference_strokes_mm" in capsys.readouterr().err
    ink, t = trace(A)
    ink[5] = np.nan
    np.savez(tmp_path / "x.npz", ink_xy_mm=ink, ink_t_s=t, reference_strokes_mm=A)
    assert main(["score", str(tmp_path / "x.npz")]) == 2
    assert "x.npz: ink_xy_mm has 1 NaN or infinite rows" in capsys.readouterr().err
    assert main(["score", str(tmp_path / "missing")]) == 2
    assert "does not exist" in capsys.readouterr().err


def _good(path, **changes):
    """A letter written in 15 s, saved as ``path`` with ``changes`` to its arrays (None: left out)."""
    ink, t = trace(A, t0_s=0.5)
    arrays = {"ink_xy_mm": ink, "ink_t_s": t, "reference_strokes_mm": A, "duration_s": 15.0} | changes
    np.savez(path, **{k: v for k, v in arrays.items() if v is not None})


def _truncated(path):
    _good(path)
    path.write_bytes(path.read_bytes()[:-200])


def _damaged_member(path):
    """The zip's directory whole, one array's compressed bytes overwritten."""
    ink, t = trace(A, t0_s=0.5)
    np.savez_compressed(path, ink_xy_mm=ink, ink_t_s=t, reference_strokes_mm=A)
    raw = bytearray(path.read_bytes())
    raw[80:400] = b"\x00" * 320
    path.write_bytes(bytes(raw))


def _npy(path):
    np.save(path.with_suffix(".npy"), np.zeros((3, 2)))
    path.with_suffix(".npy").rename(path)


EXPECTED = "expected an .npz archive of a saved trial (Trial.save, or numpy.savez with ink_xy_mm, ink_t_s, "
EXPECTED += "reference_strokes_mm)"
BAD_FILES = {  # how the file is made, the one line (after "error: PATH: ")
    "text named .npz": (lambda p: p.write_text("junk"), f"not a zip archive; {EXPECTED}"),
    "truncated": (_truncated, f"a truncated or damaged zip archive; {EXPECTED}"),
    "a .npy array": (_npy, f"a single .npy array, not an .npz archive; {EXPECTED}"),
    "pickled objects": (
        lambda p: _good(p, ink_xy_mm=np.array([{"x": 1}], dtype=object)),
        "ink_xy_mm holds pickled Python objects; expected a numeric array",
    ),
    "text values": (
        lambda p: _good(p, ink_t_s=np.array(["0.1"])),
        "ink_t_s holds <U3 values; expected a numeric array",
    ),
    "a missing key": (
        lambda p: _good(p, reference_strokes_mm=None),
        "lacks reference_strokes_mm; a scored file holds ink_xy_mm, ink_t_s, reference_strokes_mm",
    ),
    "ink of a wrong shape": (
        lambda p: _good(p, ink_xy_mm=np.zeros(5)),
        "ink_xy_mm has shape (5,); expected (K, 2): paper x, y in mm",
    ),
    "infinite times": (
        lambda p: _good(p, ink_t_s=np.full(len(trace(A, t0_s=0.5)[1]), np.inf)),
        "ink_t_s holds NaN, infinite or negative times; expected seconds from the run's start",
    ),
    "two durations": (
        lambda p: _good(p, duration_s=np.array([15.0, 30.0])),
        "duration_s is [15.0, 30.0] (shape (2,)); expected one positive run length in s",
    ),
    "a NaN duration": (
        lambda p: _good(p, duration_s=np.nan),
        "duration_s is nan (shape ()); expected one positive run length in s",
    ),
    "2-D ticks": (
        lambda p: _good(p, duration_s=None, t_s=np.zeros((10, 2))),
        "t_s has shape (10, 2); expected (T,): the finite model ticks in s",
    ),
    "ms beyond the run": (
        lambda p: _good(p, ink_t_s=trace(A, t0_s=0.5)[1] * 1e3),
        "ink_t_s reaches 8981, beyond the run's 15 s: times look like ms; give s",
    ),
    "ms without a duration": (
        lambda p: _good(p, ink_t_s=trace(A, t0_s=0.5)[1] * 1e3, duration_s=None),
        "ink_t_s reaches 8981, more letters than a run holds: times look like ms; give s",
    ),
    "cm": (
        lambda p: _good(p, ink_xy_mm=trace(A, t0_s=0.5)[0] / 10),
        "the ink spans 5 mm, a tenth of the letter's 50 mm: units look like cm; give mm",
    ),
}


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_a_bad_trial_file_is_one_line_naming_it(case, tmp_path, capsys):
    """Alone and inside a folder (beside a good file): exit 2, one line, the file and what is wrong."""
    from lettersim.__main__ import main

    make, why = BAD_FILES[case]
    bad = tmp_path / "b.npz"
    make(bad)
    _good(tmp_path / "a.npz")
    for target in (bad, tmp_path):
        assert main(["score", str(target)]) == 2
        captured = capsys.readouterr()
        assert captured.err == f"error: {bad}: {why}\n" and captured.out == ""


def test_a_damaged_member_is_one_line_naming_the_file(tmp_path, capsys):
    from lettersim.__main__ import main

    _damaged_member(tmp_path / "d.npz")
    assert main(["score", str(tmp_path / "d.npz")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {tmp_path / 'd.npz'}: ") and err.count("\n") == 1 and "Traceback" not in err


def test_writing_force_of_a_run_shorter_than_its_edges_is_zero_not_an_error():
    """A 0.1 s demonstration (collect --duration-s 0.1) has no contact phase long enough to measure."""
    from lettersim.metrics import writing_force

    short = writing_force(np.full(100, 1.0), 1e-3)  # 0.1 s of pen on the paper, edges 0.25 s
    assert (short.mean_n, short.contact_s) == (0.0, 0.0)
    long = writing_force(np.full(2000, 1.0), 1e-3)
    assert long.mean_n == pytest.approx(1.0, rel=0.01) and long.contact_s > 1.0


def test_the_letters_of_a_run_are_its_whole_letters_one_at_least():
    from lettersim.metrics import letters_in_run

    assert [letters_in_run(d) for d in (45.0, 44.99, 30.0, 15.0, 1.0)] == [3, 2, 2, 1, 1]
    assert letters_in_run(45.0 - 1e-12) == 3  # a float run length a hair short of three letters
