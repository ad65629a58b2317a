"""The fused closed loop (one numba call per 1 ms, ``control.fused``) writes bit for bit what the
NumPy reference writes, and fails with the same messages."""

import numpy as np
import pytest
from support import write_a

from lettersim.autonomy import run_autonomous
from lettersim.control import ControlDiverged
from lettersim.control.fused import jit_enabled, trig_matches_numpy
from lettersim.models import load_checkpoint
from lettersim.params import EncoderConfig, Gains
from lettersim.paths import data_path

RESOLUTION = EncoderConfig().resolution_rad
HEIGHTS_MM = [25.0, 40.0, 85.0]
DURATION_S = 4.3  # past the world's first 4096-step pen-log chunk and four 1000-step noise blocks
FIELDS = ("slave", "reference", "contact_force_n", "ink_xy_mm", "ink_force_n", "ink_t_s", "t_s")

needs_jit = pytest.mark.skipif(
    not trig_matches_numpy(RESOLUTION), reason="no numba, or its sin/cos differ from NumPy's here: NumPy path only"
)


def _both_ways(policy_for, duration_s, **kwargs):
    heights = np.asarray(kwargs.pop("heights_mm", HEIGHTS_MM))
    runs = {}
    for jit in (False, True):
        runs[jit] = write_a(policy_for(), heights, duration_s, jit=jit, **kwargs)
    return runs[False], runs[True]


@needs_jit
@pytest.mark.parametrize(
    "name, kwargs",
    [
        ("plt", {}),
        # the RFOB with its own cut-off, a new letter and its warm-up inside the run, the paper moved
        ("md", {"gains": Gains(g_rfob_rad_s=60.0), "letter_s": 1.2, "height_change": (1.5, 50.0)}),
    ],
)
def test_the_fused_loop_writes_the_same_bits_as_numpy(name, kwargs):
    model = load_checkpoint(data_path("models", f"{name}.pt")).model
    ref, fused = _both_ways(model.stepper, DURATION_S, **kwargs)
    # the pens are on the paper and ink is laid (the pen lands at about 0.6-0.7 s)
    assert all((t.contact_force_n > 0.0).sum() >= 40 and len(t.ink_t_s) >= 500 for t in ref)
    for i, (a, b) in enumerate(zip(ref, fused, strict=True)):
        for key in FIELDS:
            assert np.array_equal(getattr(a, key), getattr(b, key)), (i, key)


class _Constant:
    """A policy that asks for ``value`` everywhere (NaN: a broken model)."""

    def __init__(self, value: float) -> None:
        self.value = value

    def reset(self, n: int) -> None:
        self.n = n

    def step(self, theta_s, dtheta_s, tau_s):
        out = np.concatenate([theta_s, dtheta_s, tau_s], axis=1)
        out[:, 0] = self.value
        return out


def _message(policy, **kwargs):
    messages = []
    for jit in (False, True):
        with pytest.raises((ValueError, ControlDiverged)) as err:
            run_autonomous(policy, [30.0, 60.0], 1.0, warmup_s=0.0, progress=False, jit=jit, **kwargs)
        messages.append((type(err.value), str(err.value)))
    return messages


@needs_jit
def test_a_non_finite_command_fails_alike():
    (t0, m0), (t1, m1) = _message(_Constant(np.nan))
    assert t0 is t1 is ValueError and m0 == m1
    assert m0.startswith("world 0: non-finite torque command or hand force at t = 0.000 s")


@needs_jit
def test_a_diverging_loop_fails_alike():
    (t0, m0), (t1, m1) = _message(_Constant(2.0), gains=Gains(kp=4000.0, kd=400.0))
    assert t0 is t1 is ControlDiverged and m0 == m1
    assert "slave loop diverged in world" in m0


@needs_jit
def test_a_diverging_loop_names_its_world_and_time():
    """Both paths: the error carries the world and the time its message names (evaluate_model drops that world)."""
    for jit in (False, True):
        with pytest.raises(ControlDiverged) as err:
            run_autonomous(
                _Constant(2.0),
                [30.0, 60.0],
                1.0,
                warmup_s=0.0,
                progress=False,
                jit=jit,
                gains=Gains(kp=4000.0, kd=400.0),
            )
        e = err.value
        assert e.world in (0, 1) and 0.0 < e.t_s < 1.0 and f"world {e.world} at t = {e.t_s:.3f} s" in str(e)


def test_the_numpy_path_on_request(monkeypatch):
    monkeypatch.setenv("LETTERSIM_NO_JIT", "1")
    assert not jit_enabled(RESOLUTION)
    assert not jit_enabled(RESOLUTION, jit=False)
    monkeypatch.delenv("LETTERSIM_NO_JIT")
    assert jit_enabled(RESOLUTION) == trig_matches_numpy(RESOLUTION)
    # without quantisation the angles are not the ones sin/cos were checked on
    assert not jit_enabled(0.0)
    with pytest.raises(RuntimeError, match="the fused loop cannot run"):
        jit_enabled(0.0, jit=True)


def test_a_non_ideal_device_runs_on_numpy_and_says_why_the_kernel_cannot():
    """The kernel writes the motor commands itself and models none of the touch preset's torque
    step, delay or Stribeck friction: such a device falls back to NumPy (same bits as jit=False)."""
    assert not jit_enabled(RESOLUTION, device_ideal=False)
    with pytest.raises(RuntimeError, match="models the ideal device only"):
        jit_enabled(RESOLUTION, jit=True, device_ideal=False)
    model = load_checkpoint(data_path("models", "plt.pt")).model
    runs = [
        run_autonomous(model.stepper(), [40.0], 1.0, progress=False, jit=jit, device="touch")[0]
        for jit in (None, False)
    ]
    for key in FIELDS:
        assert np.array_equal(getattr(runs[0], key), getattr(runs[1], key)), key
