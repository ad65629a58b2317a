import numpy as np
import pytest
from scipy import signal

from lettersim.control.filters import LowPass, PseudoDerivative, lowpass_coeffs, pseudo_derivative_coeffs

T = 1e-3
W = np.linspace(0.5, 100.0, 200)  # rad/s


@pytest.mark.parametrize(
    "coeffs, cont",
    [
        (lowpass_coeffs, lambda g, s: g / (s + g)),
        (pseudo_derivative_coeffs, lambda g, s: g * s / (s + g)),
    ],
)
@pytest.mark.parametrize("g", [40.0, 7.85, 150.0])
def test_discrete_response_matches_continuous_within_2_percent(coeffs, cont, g):
    b, a = coeffs(g, T)
    _, h_d = signal.freqz(b, a, worN=W * T)  # worN in rad/sample
    h_c = cont(g, 1j * W)
    np.testing.assert_array_less(np.abs(h_d - h_c) / np.abs(h_c), 0.02)


def test_backward_euler_would_fail_the_same_check():
    # the check above can fail: backward Euler's half-sample lag is >2% at 100 rad/s
    g = 40.0
    b, a = [g * T, 0.0], [1 + g * T, -1.0]
    _, h_d = signal.freqz(b, a, worN=W * T)
    h_c = g / (1j * W + g)
    assert (np.abs(h_d - h_c) / np.abs(h_c)).max() > 0.02


def test_batched_filters_equal_lfilter():
    rng = np.random.default_rng(0)
    u = rng.normal(size=(300, 4, 3))
    for cls, coeffs in ((LowPass, lowpass_coeffs), (PseudoDerivative, pseudo_derivative_coeffs)):
        f = cls(40.0, T, (4, 3))
        f.reset(np.zeros((4, 3)), np.zeros((4, 3)))
        out = np.stack([f.step(x) for x in u])
        np.testing.assert_allclose(out, signal.lfilter(*coeffs(40.0, T), u, axis=0), atol=1e-12)


def test_pseudo_derivative_of_a_ramp_is_its_slope():
    f = PseudoDerivative(40.0, T, (1,))
    f.reset(np.zeros(1), np.zeros(1))
    t = np.arange(1000) * T
    out = np.array([f.step(np.array([2.5 * tk])) for tk in t])
    assert out[-1, 0] == pytest.approx(2.5, rel=1e-6)


@pytest.mark.parametrize("cutoff", [0.0, -3.0, float("nan"), np.pi / T, 5000.0])
def test_bad_cutoffs_are_clear_errors(cutoff):
    with pytest.raises(ValueError, match=r"rad/s.*allowed: \(0, 3142\) rad/s"):
        LowPass(cutoff, T, (1,))
