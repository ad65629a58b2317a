"""lettersim.checks: each checker passes what is allowed and names the range of what is not."""

import pytest

from lettersim import checks, params
from lettersim.control import filters
from lettersim.models import multirate, net


def test_checkers_accept_and_reject():
    checks.check_range("x", 1.0, 0.0, 2.0, "m")
    with pytest.raises(ValueError, match=r"allowed: \[0.0, 2.0\] m"):
        checks.check_range("x", 3.0, 0.0, 2.0, "m")
    checks.check_size("n", 3, 1, 5)
    with pytest.raises(ValueError, match=r"whole numbers in \[1, 5\]"):
        checks.check_size("n", True, 1, 5)
    checks.check_cutoff("g", 40.0, 1e-3)
    with pytest.raises(ValueError, match="below Nyquist"):
        checks.check_cutoff("g", 4000.0, 1e-3)
    assert checks.period_steps("p", 0.4, 0.02) == 20
    with pytest.raises(ValueError, match="whole multiple of the 0.02 s model period"):
        checks.period_steps("p", 0.03, 0.02)
    presets = {"a": 1.5, "b": 2.5}
    assert checks.from_preset("x", 3.5, float, presets) == 3.5 and checks.from_preset("x", "b", float, presets) == 2.5
    with pytest.raises(ValueError, match=r"x = 'c'; allowed: a float or one of \['a', 'b'\]"):
        checks.from_preset("x", "c", float, presets)


def test_old_homes_reexport_the_same_functions():
    assert params.check_range is checks.check_range
    assert filters.check_cutoff is checks.check_cutoff
    assert net.check_size is checks.check_size
    assert multirate.period_steps is checks.period_steps


def test_the_two_divergences_name_where_and_when_and_stay_apart():
    from lettersim.control import ControlDiverged
    from lettersim.sim import SimulationDiverged

    for kind in (ControlDiverged, SimulationDiverged):
        err = kind("left the range", world=2, t_s=0.5)
        assert isinstance(err, checks.Diverged) and (err.world, err.t_s, str(err)) == (
            2,
            0.5,
            "left the range",
        )
        assert kind("no place").world is None and kind("no place").t_s is None
    assert not issubclass(ControlDiverged, SimulationDiverged) and not issubclass(SimulationDiverged, ControlDiverged)
