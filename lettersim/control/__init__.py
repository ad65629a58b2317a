"""Controllers of the paper's Section II: filters, observers and four-channel bilateral control."""

from lettersim.control.bilateral import (
    ArmEstimator,
    ArmState,
    BilateralController,
    ControlDiverged,
    SlaveController,
    common_inertia,
    four_channel_law,
)
from lettersim.control.filters import (
    LowPass,
    PseudoDerivative,
    check_cutoff,
    lowpass_coeffs,
    pseudo_derivative_coeffs,
)
from lettersim.control.fused import FusedSlaveLoop, jit_enabled
from lettersim.control.observers import (
    DisturbanceObserver,
    ReactionForceObserver,
    friction_gravity,
    tip_force_estimate,
)

__all__ = [
    "ArmEstimator",
    "ArmState",
    "BilateralController",
    "ControlDiverged",
    "DisturbanceObserver",
    "FusedSlaveLoop",
    "LowPass",
    "PseudoDerivative",
    "ReactionForceObserver",
    "SlaveController",
    "check_cutoff",
    "common_inertia",
    "four_channel_law",
    "jit_enabled",
    "friction_gravity",
    "lowpass_coeffs",
    "pseudo_derivative_coeffs",
    "tip_force_estimate",
]
