"""The autonomous loop itself, checked with open-loop replay (motion copying) of demonstrations."""

import numpy as np
import pytest

from lettersim.autonomy import ReplayPolicy, run_autonomous
from lettersim.data import Dataset
from lettersim.metrics import letter_score
from lettersim.paths import data_path

SHIPPED = data_path("demos", "demos_20ms")


@pytest.fixture(scope="module")
def demo40():
    return Dataset.load(SHIPPED).at_height(40.0)[0]


@pytest.fixture(scope="module")
def replays(demo40):
    d = demo40
    return run_autonomous(
        ReplayPolicy([d, d, d]),
        [40.0, 25.0, 55.0],
        15.0,
        theta0=d.theta_s[0],
        reference_strokes_mm=d.reference_strokes_mm,
        progress=False,
    )


def test_replaying_the_master_stream_rewrites_the_letter_at_its_height(replays):
    score = letter_score(replays[0].ink_xy_mm, replays[0].reference_strokes_mm)
    assert score.coverage >= 0.95 and score.precision >= 0.95, score


@pytest.mark.parametrize("i", [1, 2])
def test_motion_copying_fails_at_another_height(replays, i):
    # the paper's motivation: copying a motion reproduces it only in the same environment
    assert letter_score(replays[i].ink_xy_mm, replays[i].reference_strokes_mm).f1 < 0.5


def test_logs_and_save(replays, tmp_path):
    tr = replays[0]
    assert tr.slave.shape == (750, 9) and tr.reference.shape == (750, 9) and len(tr.t_s) == 750
    path = tr.save(tmp_path / "trial")
    with np.load(path) as z:
        for key in ("ink_xy_mm", "ink_force_n", "paper_height_mm", "reference_strokes_mm"):
            assert key in z.files
        np.testing.assert_array_equal(z["ink_xy_mm"], tr.ink_xy_mm)
    assert not list(tmp_path.glob(".*tmp"))


def test_a_replay_of_the_wrong_size_is_a_clear_error(demo40):
    with pytest.raises(ValueError, match="holds 1 streams, the loop has 2 worlds"):
        run_autonomous(
            ReplayPolicy([demo40]),
            [40.0, 40.0],
            1.0,
            theta0=demo40.theta_s[0],
            reference_strokes_mm=demo40.reference_strokes_mm,
            progress=False,
        )


class CountingPolicy:
    """Says 'go to the start pose + 0.1 rad on joint 1' and counts its resets."""

    def __init__(self, theta0):
        self.theta0, self.resets, self.steps = np.asarray(theta0), 0, 0

    def reset(self, n):
        self.resets += 1

    def step(self, theta_s, dtheta_s, tau_s):
        self.steps += 1
        out = np.zeros((len(theta_s), 9))
        out[:, :3] = self.theta0 + [0.1, 0.0, 0.0]
        return out


def _two_letters(policy, demo, warmup_s: float):
    """Two 1 s letters at 40 mm from the demonstration's start pose, with a warm-up of ``warmup_s``."""
    return run_autonomous(
        policy,
        [40.0],
        2.0,
        theta0=demo.theta_s[0],
        reference_strokes_mm=demo.reference_strokes_mm,
        letter_s=1.0,
        warmup_s=warmup_s,
        progress=False,
    )


def test_warm_up_holds_the_start_pose_and_letters_restart_the_policy(demo40):
    pol = CountingPolicy(demo40.theta_s[0])
    (tr,) = _two_letters(pol, demo40, warmup_s=0.2)
    assert pol.resets == 2 and pol.steps == 100  # one reset per letter; stepped in the warm-up too
    np.testing.assert_array_equal(tr.reference[:10, :3], np.repeat(tr.slave[:1, :3], 10, axis=0))
    np.testing.assert_array_equal(tr.reference[:10, 3:], 0.0)
    np.testing.assert_allclose(tr.reference[10:50, 0], demo40.theta_s[0, 0] + 0.1)  # then the policy's
    np.testing.assert_array_equal(tr.reference[50:60, :3], np.repeat(tr.slave[50:51, :3], 10, axis=0))
    assert len(tr.ink_t_s) == len(tr.ink_xy_mm)


def test_warm_up_longer_than_a_letter_is_a_clear_error(demo40):
    with pytest.raises(ValueError, match="warmup_s = 2.0 s must be shorter than letter_s = 1.0 s"):
        _two_letters(CountingPolicy(demo40.theta_s[0]), demo40, warmup_s=2.0)


MODELS = data_path("models")


@pytest.fixture(scope="module")
def plt_letters():
    """One letter at 40 mm (a trained height) by the shipped PLT and by the paper's plain recipe."""
    from lettersim.experiments import start_pose
    from lettersim.models import load_checkpoint
    from lettersim.operator import LETTER_A

    out = {}
    for name, path in (("noise", MODELS / "plt.pt"), ("plain", MODELS / "plain" / "plt.pt")):
        (out[name],) = run_autonomous(
            load_checkpoint(path).model.stepper(),
            [40.0],
            15.0,
            theta0=start_pose([40.0]),
            reference_strokes_mm=LETTER_A.strokes_mm,
            progress=False,
        )
    return out


def test_the_shipped_plt_writes_an_a_alone_at_a_trained_height(plt_letters):
    from lettersim.experiments import SUCCESS_F1
    from lettersim.metrics import registered_letter_score

    tr = plt_letters["noise"]
    assert registered_letter_score(tr.ink_xy_mm, tr.reference_strokes_mm)[0].f1 >= SUCCESS_F1


def test_the_papers_plain_recipe_does_not(plt_letters):
    # notebook 06: without input noise the network copies the slave and loses the letter; if
    # this starts to pass, the notebook's explanation needs a new look
    from lettersim.experiments import SUCCESS_F1
    from lettersim.metrics import registered_letter_score

    tr = plt_letters["plain"]
    assert registered_letter_score(tr.ink_xy_mm, tr.reference_strokes_mm)[0].f1 < SUCCESS_F1
