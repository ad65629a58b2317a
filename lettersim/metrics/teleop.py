"""Teleoperation figures of one demonstration: sync errors, action-reaction, RFOB force estimate."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lettersim.control.observers import tip_force_estimate
from lettersim.metrics.force import WritingForce, writing_force
from lettersim.metrics.letter import LetterScore, letter_score

__all__ = ["TeleopReport", "teleop_report"]


@dataclass(frozen=True)
class TeleopReport:
    """Teleoperation figures of one demonstration (sync, action-reaction, force, RFOB, legibility)."""

    sync_free_rms_rad: np.ndarray  # (3,) RMS |theta_m - theta_s| at least 0.3 s from any contact
    sync_contact_rms_rad: np.ndarray  # (3,) the same while the pen is on the paper
    action_reaction: float  # RMS(tau_res_m + tau_res_s) / RMS(tau_res_s) while writing
    force: WritingForce
    rfob_force_corr: float  # correlation of the RFOB's pen-force estimate with the true force
    letter: LetterScore


def teleop_report(demo, slave_params) -> TeleopReport:
    """Measure one ``Demo`` (``lettersim.data.Demo``): sync, action-reaction, force, RFOB, letter."""
    c = demo.f_contact_n > 1e-6
    e = demo.theta_m - demo.theta_s
    period = demo.period_s
    near = np.convolve(c, np.ones(2 * int(round(0.3 / period)) + 1), mode="same") > 0
    free = np.sqrt((e[~near] ** 2).mean(axis=0)) if (~near).any() else np.full(3, np.nan)
    contact = np.sqrt((e[c] ** 2).mean(axis=0)) if c.any() else np.full(3, np.nan)
    edge = int(round(0.05 / period))
    inner = c & (np.convolve(~c, np.ones(2 * edge + 1), mode="same") == 0)
    if inner.any():
        ar = float(
            np.sqrt(((demo.tau_res_m + demo.tau_res_s)[inner] ** 2).mean())
            / np.sqrt((demo.tau_res_s[inner] ** 2).mean())
        )
    else:
        ar = float("nan")
    fz = tip_force_estimate(demo.theta_s, demo.tau_res_s, slave_params)[:, 2]
    corr = float(np.corrcoef(fz, demo.f_contact_n)[0, 1]) if demo.f_contact_n.std() > 0 else float("nan")
    return TeleopReport(
        sync_free_rms_rad=free,
        sync_contact_rms_rad=contact,
        action_reaction=ar,
        force=writing_force(demo.f_contact_n, period),
        rfob_force_corr=corr,
        letter=letter_score(demo.ink_xy_mm, demo.reference_strokes_mm),
    )
