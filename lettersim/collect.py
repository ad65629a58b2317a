"""Collecting the paper's training data: 15 trials of 15 s at each of 10, 40 and 70 mm."""

from __future__ import annotations

from dataclasses import asdict, replace
from fractions import Fraction

import numpy as np

from lettersim._version import __version__
from lettersim.checks import check_range
from lettersim.data.dataset import Dataset
from lettersim.data.demo import Demo
from lettersim.identified import identified_or_nominal
from lettersim.metrics import letter_score, writing_force
from lettersim.operator.human import HUMAN_PRESETS, HumanConfig, human_config
from lettersim.operator.teleop import Disturbance, teleoperate
from lettersim.params import TRAINED_HEIGHTS_MM, DeviceConfig, Gains, Timing, as_device
from lettersim.sim.touch import PAPER_HEIGHT_RANGE_MM

__all__ = ["collect", "check_collect", "with_scores", "PAPER_HEIGHTS_MM"]

PAPER_HEIGHTS_MM = TRAINED_HEIGHTS_MM  # Sec. V-A


def with_scores(demo: Demo) -> Demo:
    """Record, at 1 kHz and at collection time, how legible the letter is and how hard it pressed."""
    score = letter_score(demo.ink_xy_mm, demo.reference_strokes_mm)
    force = writing_force(demo.f_contact_n, demo.period_s)
    meta = dict(demo.meta)
    meta["letter"] = {"coverage": score.coverage, "precision": score.precision, "legible": score.legible()}
    meta["writing_force_n"] = {"mean": force.mean_n, "p5": force.p5_n, "p95": force.p95_n, "in_band": force.in_band}
    return replace(demo, meta=meta)


def _preset_name(human: HumanConfig) -> str | None:
    """The name of the preset ``human`` is, or None for a config of one's own."""
    return next((name for name, cfg in HUMAN_PRESETS.items() if cfg == human), None)


def check_collect(heights_mm, trials: int, duration_s: float, period_s: float | None = None) -> None:
    """Raise ``ValueError`` on a bad argument of ``collect`` before any simulation or folder.

    ``period_s``: the period [s] of a resampled copy (None: none), at least the 1 ms control
    period and a simple ratio of it (2.5 ms is 5/2 of it; 0.3 ms is not reachable).
    """
    heights = np.atleast_1d(np.asarray(heights_mm, dtype=float))
    if heights.size == 0:
        raise ValueError("heights_mm is empty: give at least one paper height in mm, e.g. 10 40 70")
    for i, h in enumerate(heights):
        check_range(f"heights_mm[{i}]", float(h), *PAPER_HEIGHT_RANGE_MM, "mm")
    if isinstance(trials, bool) or not isinstance(trials, (int, np.integer)) or trials < 1:
        raise ValueError(f"trials = {trials!r} must be an integer >= 1")
    check_range("duration_s", duration_s, 0.1, 120.0, "s")
    if period_s is not None:
        base = Timing().control_period_s
        ratio = period_s / base if np.isfinite(period_s) else float("nan")
        simple = np.isfinite(ratio) and abs(float(Fraction(ratio).limit_denominator(1000)) - ratio) <= 1e-9
        if not (ratio >= 1 and simple and period_s <= duration_s):
            raise ValueError(
                f"period = {period_s * 1e3:g} ms cannot be resampled from the {base * 1e3:g} ms control period; "
                f"allowed: {base * 1e3:g} ms or longer (e.g. 20), up to the trial's {duration_s:g} s"
            )


def collect(
    heights_mm=PAPER_HEIGHTS_MM,
    trials: int = 15,
    duration_s: float = 15.0,
    seed: int = 0,
    gains: Gains = Gains(),
    control_params=None,
    progress: bool = True,
    operator: str | HumanConfig = "today",
    device: DeviceConfig | str = DeviceConfig(),
    disturbance: Disturbance | None = None,
) -> Dataset:
    """All trials at once, batched (trial k of height h is world k of one batch); 1 kHz.

    ``control_params``: (master, slave) ``ArmParams`` for the DOB/RFOB; by default the
    identified ones (``data/identified_params.json``) where they exist, else the nominal.
    ``operator``: who writes, a preset's name (``HUMAN_PRESETS``: "today", "varied") or a
    ``HumanConfig``; the sidecar records its name and every field.
    ``device``: the simulated hardware (``DeviceConfig`` or a preset's name); a non-ideal one
    is recorded in the metadata (the ideal leaves it as before, so shipped data stay as they are).
    ``disturbance``: torques pushed onto the slave while the person writes (DART; ``operator.Disturbance``),
    recorded in the metadata; None, the paper's clean demonstrations.
    """
    human = human_config(operator)
    device = as_device(device)
    check_collect(heights_mm, trials, duration_s)
    heights = [float(h) for h in np.atleast_1d(heights_mm)]
    if control_params is None:
        control_params = identified_or_nominal()
    master, slave = control_params
    per_world = np.repeat(heights, trials)
    demos = teleoperate(
        per_world,
        duration_s,
        seed=seed,
        gains=gains,
        control_master=master,
        control_slave=slave,
        progress=progress,
        human=human,
        device=device,
        disturbance=disturbance,
    )
    demos = [with_scores(d) for d in demos]
    meta = {
        "lettersim_version": __version__,
        "seed": seed,
        "heights_mm": heights,
        "trials_per_height": int(trials),
        "duration_s": duration_s,
        "gains": gains.__dict__,
        "control_period_s": Timing().control_period_s,
        "control_params": {"master": master.as_dict(), "slave": slave.as_dict()},
        "operator": {"preset": _preset_name(human), "config": asdict(human)},
    }
    if disturbance is not None:
        meta["disturbance"] = asdict(disturbance)
    if not device.ideal:
        meta["device"] = {k: list(v) if isinstance(v, tuple) else v for k, v in device.__dict__.items()}
    return Dataset(tuple(demos), meta)
