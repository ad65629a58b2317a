"""How well a letter was written: ink against the planned strokes (the whole-ink score).

Coverage: the share of the planned strokes' length that has ink within ``tol_mm``.
Precision: the share of the ink that lies within ``tol_mm`` of some planned stroke.
F1: their harmonic mean. Distances are in paper coordinates [mm].

A person never writes the same A twice: trial to trial the operator's letter is shifted by up to
6 mm, scaled by 0.85-1.15 and slanted (``operator.HumanConfig``). Against the one canonical A at
2 mm, the demonstrations themselves score a median F1 of only 0.67. ``registered_letter_score``
first fits the canonical strokes to the ink with a shift, scale and rotation inside that range
(``Registration``) and then scores: "an A of the kind the person wrote". The demonstrations
score >= 0.97 that way (notebook 06).

These scores look at all the ink at once and count samples; the success criterion of the course
is the stricter per-letter score of ``lettersim.metrics.strict``.
"""

from __future__ import annotations

import math
import os
from dataclasses import astuple, dataclass
from functools import lru_cache

import numpy as np
from scipy.optimize import minimize
from scipy.spatial import cKDTree

__all__ = [
    "LetterScore",
    "Registration",
    "letter_score",
    "distances_compiled",
    "point_to_segments_mm",
    "point_to_segments_numpy",
    "register_letter",
    "registered_letter_score",
    "stroke_samples",
]


def point_to_segments_mm(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Distance of each point (P, 2) to the nearest segment (S, 2, 2), shape (P,) [mm].

    Compiled (numba) where it can be, else ``point_to_segments_numpy``; the two agree to the bit
    (the same operations in the same order on each point, no fastmath). ``LETTERSIM_NO_JIT=1``:
    always NumPy. The registration calls this a few hundred times per letter.
    """
    points = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
    segments = np.ascontiguousarray(segments, dtype=float).reshape(-1, 2, 2)
    kernel = _distance_kernel() if _jit_allowed() else None
    if kernel is None or len(segments) == 0:
        return point_to_segments_numpy(points, segments)
    out = np.empty(len(points))
    kernel(points, segments, out)
    return out


def point_to_segments_numpy(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """``point_to_segments_mm`` in NumPy (the reference the compiled kernel is checked against)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    a, b = segments[:, 0], segments[:, 1]  # (S, 2)
    ab = b - a
    t = np.einsum("psk,sk->ps", points[:, None, :] - a[None], ab) / np.maximum((ab**2).sum(1), 1e-12)
    t = np.clip(t, 0.0, 1.0)
    nearest = a[None] + t[..., None] * ab[None]
    return np.sqrt(((points[:, None, :] - nearest) ** 2).sum(-1)).min(axis=1)


def distances_compiled() -> bool:
    """Whether ``point_to_segments_mm`` runs compiled here (numba present, ``LETTERSIM_NO_JIT`` unset)."""
    return _jit_allowed() and _distance_kernel() is not None


def _jit_allowed() -> bool:
    return os.environ.get("LETTERSIM_NO_JIT", "0") in ("", "0", "false", "False")


@lru_cache(maxsize=1)
def _distance_kernel():
    """The compiled distance loop, or None without numba."""
    try:
        import numba
    except ImportError:  # numba is a requirement; without it the NumPy path runs
        return None

    @numba.njit(cache=True)
    def kernel(points, segments, out):  # pragma: no cover - compiled
        for i in range(points.shape[0]):
            px, py = points[i, 0], points[i, 1]
            best = np.inf
            for s in range(segments.shape[0]):
                ax, ay = segments[s, 0, 0], segments[s, 0, 1]
                abx, aby = segments[s, 1, 0] - ax, segments[s, 1, 1] - ay
                # NumPy's order: the squares' sum, maximum, then the dot product over (x, y), clip
                t = ((px - ax) * abx + (py - ay) * aby) / max(abx * abx + aby * aby, 1e-12)
                t = min(max(t, 0.0), 1.0)
                dx, dy = px - (ax + t * abx), py - (ay + t * aby)
                d = math.sqrt(dx * dx + dy * dy)
                if d < best or d != d:
                    best = d
            out[i] = best

    return kernel


@dataclass(frozen=True)
class LetterScore:
    coverage: float
    precision: float
    f1: float
    n_ink: int

    def legible(self, coverage_min: float = 0.95, precision_min: float = 0.95) -> bool:
        """Teleoperation legibility: >= 95 % of the strokes inked and <= 5 % stray ink."""
        return self.coverage >= coverage_min and self.precision >= precision_min


def letter_score(ink_xy_mm: np.ndarray, strokes_mm: np.ndarray, tol_mm: float = 2.0, step_mm: float = 0.5):
    """Score the ink (K, 2) against the planned strokes (S, 2, 2), both in paper mm."""
    strokes_mm = np.asarray(strokes_mm, dtype=float)
    ink = np.asarray(ink_xy_mm, dtype=float).reshape(-1, 2)
    if len(ink) == 0:
        return LetterScore(0.0, 0.0, 0.0, 0)
    if len(ink) > 4000:  # the ink is dense at 1 kHz: a subsample measures the same shares
        ink = ink[:: int(np.ceil(len(ink) / 4000))]
    precision = float((point_to_segments_mm(ink, strokes_mm) <= tol_mm).mean())
    covered = total = 0.0
    tree = cKDTree(ink)  # the nearest ink point: the same distances as the full (samples x ink) matrix's minimum
    for a, b in strokes_mm:
        length = float(np.linalg.norm(b - a))
        n = max(2, int(np.ceil(length / step_mm)) + 1)
        samples = a + np.linspace(0, 1, n)[:, None] * (b - a)
        d = tree.query(samples)[0]
        covered += length * float((d <= tol_mm).mean())
        total += length
    coverage = covered / total
    f1 = 0.0 if coverage + precision == 0 else 2 * coverage * precision / (coverage + precision)
    return LetterScore(coverage, precision, f1, int(len(ink)))


@dataclass(frozen=True)
class Registration:
    """The similarity transform fitted to the ink and its allowed range (the operator's)."""

    shift_mm: tuple[float, float] = (0.0, 0.0)
    scale: float = 1.0
    rotation_rad: float = 0.0
    max_shift_mm: float = 6.0  # operator.HumanConfig: offsets clipped at +-6 mm
    scale_range: tuple[float, float] = (0.85, 1.15)  # operator.HumanConfig: size clipped at 0.85-1.15
    max_rotation_rad: float = 0.1  # operator.HumanConfig: slant spread 0.03 rad, ~3 sigma

    def apply(self, strokes_mm: np.ndarray) -> np.ndarray:
        """Strokes (S, 2, 2) scaled and rotated about the sheet's centre, then shifted [mm]."""
        c, s = np.cos(self.rotation_rad), np.sin(self.rotation_rad)
        rot = np.array([[c, -s], [s, c]])
        return np.asarray(strokes_mm, dtype=float) * self.scale @ rot.T + np.asarray(self.shift_mm)


def stroke_samples(strokes_mm: np.ndarray, step_mm: float) -> np.ndarray:
    """Points every ``step_mm`` along each stroke (S, 2, 2), ends included, concatenated (P, 2) [mm]."""
    pts = []
    for a, b in strokes_mm:
        n = max(2, int(np.ceil(np.linalg.norm(b - a) / step_mm)) + 1)
        pts.append(a + np.linspace(0, 1, n)[:, None] * (b - a))
    return np.concatenate(pts)


def register_letter(
    ink_xy_mm: np.ndarray, strokes_mm: np.ndarray, bounds: Registration = Registration(), clip_mm: float = 5.0
) -> Registration:
    """Fit a shift, scale and rotation (inside ``bounds``' range) of the strokes (S, 2, 2) to the ink (K, 2).

    Minimises a symmetric chamfer distance (ink to strokes and strokes to ink, each clipped at
    ``clip_mm`` so that stray ink does not drag the fit) with bounded Powell from the identity.
    No ink: the identity.
    """
    strokes = np.asarray(strokes_mm, dtype=float)
    ink = np.asarray(ink_xy_mm, dtype=float).reshape(-1, 2)
    if len(ink) == 0:
        return bounds
    ink = ink[:: max(1, int(np.ceil(len(ink) / 600)))]
    samples = stroke_samples(strokes, 1.0)
    tree = cKDTree(ink)  # strokes to ink: the nearest ink point, ~7x faster than the full distance matrix

    limits = astuple(bounds)[3:]  # the allowed range, carried by every fitted transform

    def transform(p: np.ndarray) -> Registration:
        return Registration((float(p[0]), float(p[1])), float(p[2]), float(p[3]), *limits)

    def cost(p: np.ndarray) -> float:
        # Registration.apply's arithmetic on the strokes and their samples, without building one per call
        to_strokes = np.minimum(point_to_segments_mm(ink, _similarity(strokes, p)), clip_mm)
        to_ink = np.minimum(tree.query(_similarity(samples, p))[0], clip_mm)
        return float((to_strokes**2).mean() + (to_ink**2).mean())

    m = bounds.max_shift_mm
    box = [(-m, m), (-m, m), bounds.scale_range, (-bounds.max_rotation_rad, bounds.max_rotation_rad)]
    res = minimize(cost, np.array([0.0, 0.0, 1.0, 0.0]), method="Powell", bounds=box, options={"xtol": 1e-3})
    return transform(res.x)


def _similarity(x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Points or strokes (..., 2) [mm] scaled by p[2], rotated by p[3] [rad], shifted by p[:2] [mm]."""
    return x * p[2] @ _rot(p[3]).T + p[:2]


def _rot(r: float) -> np.ndarray:
    c, s = np.cos(r), np.sin(r)
    return np.array([[c, -s], [s, c]])


def registered_letter_score(
    ink_xy_mm: np.ndarray, strokes_mm: np.ndarray, tol_mm: float = 2.0, bounds: Registration = Registration()
) -> tuple[LetterScore, Registration]:
    """``letter_score`` against the strokes after ``register_letter``: (score, the fitted transform)."""
    reg = register_letter(ink_xy_mm, strokes_mm, bounds)
    return letter_score(ink_xy_mm, reg.apply(strokes_mm), tol_mm), reg
