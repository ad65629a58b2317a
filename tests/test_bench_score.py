"""The score bench and the registration's nearest-ink search: the KD-tree gives the full matrix's distances."""

import numpy as np
import pytest
from scipy.optimize import minimize

from lettersim.bench import BENCHES, bench_score
from lettersim.data import Dataset
from lettersim.metrics import letter
from lettersim.metrics.letter import (
    Registration,
    point_to_segments_mm,
    point_to_segments_numpy,
    register_letter,
    stroke_samples,
)
from lettersim.operator import LETTER_A
from lettersim.paths import data_path


def _register_by_matrix(ink: np.ndarray, strokes: np.ndarray, clip_mm: float = 5.0) -> np.ndarray:
    """register_letter as it was before the KD-tree: the full (samples x ink) distance matrix."""
    ink = ink[:: max(1, int(np.ceil(len(ink) / 600)))]
    samples, b = stroke_samples(strokes, 1.0), Registration()

    def cost(p):
        rot = np.array([[np.cos(p[3]), -np.sin(p[3])], [np.sin(p[3]), np.cos(p[3])]])
        reg = Registration((p[0], p[1]), p[2], p[3])
        to_strokes = np.minimum(point_to_segments_mm(ink, reg.apply(strokes)), clip_mm)
        moved = samples * p[2] @ rot.T + p[:2]
        to_ink = np.minimum(np.sqrt(((moved[:, None, :] - ink[None]) ** 2).sum(-1)).min(axis=1), clip_mm)
        return float((to_strokes**2).mean() + (to_ink**2).mean())

    m = b.max_shift_mm
    box = [(-m, m), (-m, m), b.scale_range, (-b.max_rotation_rad, b.max_rotation_rad)]
    return minimize(cost, np.array([0.0, 0.0, 1.0, 0.0]), method="Powell", bounds=box, options={"xtol": 1e-3}).x


def test_registration_is_the_full_matrix_one_to_the_bit():
    strokes = np.asarray(LETTER_A.strokes_mm, dtype=float)
    rng = np.random.default_rng(3)
    for d in list(Dataset.load(data_path("demos") / "demos_20ms"))[::20]:  # 3 letters, one of them blurred
        ink = d.pen_xy_mm[d.f_contact_n > 0.05]
        for k in (ink, ink + rng.normal(0.0, 1.5, ink.shape)):
            reg = register_letter(k, strokes)
            assert [*reg.shift_mm, reg.scale, reg.rotation_rad] == _register_by_matrix(k, strokes).tolist()


def test_score_bench_reports_the_ratio_and_that_the_distances_agree():
    assert BENCHES["score"] is bench_score
    r = bench_score(steps=2, repeats=1, transforms=3)
    assert r["bench"] == "score" and r["letters"] == 2 and r["identical"] is True
    assert r["ratio_tree_to_matrix"] > 0 and r["registered_letter_score_ms"] > 0
    assert r["segments_identical"] is True and r["ratio_kernel_to_numpy"] > 0
    with pytest.raises(ValueError, match="steps, repeats, transforms = 0, 1, 3"):
        bench_score(steps=0, repeats=1, transforms=3)


def test_the_compiled_ink_to_stroke_distances_are_numpys_to_the_bit(monkeypatch):
    strokes = np.asarray(LETTER_A.strokes_mm, dtype=float)
    rng = np.random.default_rng(7)
    inks = [d.pen_xy_mm[d.f_contact_n > 0.05] for d in list(Dataset.load(data_path("demos") / "demos_20ms"))[::9]]
    inks += [rng.normal(0.0, 25.0, (n, 2)) for n in (1, 2, 7, 333)]
    placements = [strokes, strokes * 1.1 + (3.0, -2.0), rng.normal(0.0, 20.0, (5, 2, 2)), np.zeros((1, 2, 2))]
    assert letter.distances_compiled()  # numba is a requirement: the compiled path is the one tested
    for ink in inks:
        for segments in placements:
            got = point_to_segments_mm(ink, segments)
            assert got.shape == (len(ink),) and np.array_equal(got, point_to_segments_numpy(ink, segments))
    monkeypatch.setenv("LETTERSIM_NO_JIT", "1")  # the NumPy path on request
    monkeypatch.setattr(letter, "point_to_segments_numpy", lambda p, s: np.full(len(p), -1.0))
    assert not letter.distances_compiled() and (point_to_segments_mm(inks[0], strokes) == -1.0).all()
