"""lettersim.sysid: the campaign recovers the model's own parameters; MD beats LS on D; bad input."""

import json
import warnings

import numpy as np
import pytest

from lettersim.__main__ import main
from lettersim.params import TRUE_MASTER, TRUE_SLAVE
from lettersim.sysid import (
    HIGH_BAND,
    PARAM_NAMES,
    Band,
    FrictionExperiment,
    GravityExperiment,
    InertiaExperiment,
    MDDemoConfig,
    Plan,
    Preprocess,
    fit_joint1,
    friction_plans,
    gravity_plans,
    identified_or_nominal,
    identify_friction,
    identify_gravity,
    identify_inertia,
    identify_pair,
    inertia_plans,
    load_identified,
    md_demo,
    multi_decimation,
    param_values,
    peer_available,
    peer_identify,
    run_campaign,
    run_plans,
    save_identified,
    true_params,
)

GRAVITY = (0.135, 0.11, 0.11)  # only subtracted from the inertia torques in the bad-input tests


@pytest.fixture(scope="module")
def campaign():
    return run_campaign(seed=0)


@pytest.fixture(scope="module")
def truth():
    return true_params()


@pytest.fixture(scope="module")
def demo():
    return md_demo(MDDemoConfig(n_worlds=2), seed=0)


def test_identification_recovers_the_models_parameters_within_5_percent(campaign, truth):
    ident = identify_pair(campaign)
    for arm in ("master", "slave"):
        got, want = param_values(ident.arm(arm)), param_values(truth[arm])
        for name in PARAM_NAMES:
            assert got[name] == pytest.approx(want[name], rel=0.05), (arm, name, got[name], want[name])
        # the parameters it does not identify are the data sheet's, unchanged
        ref = TRUE_MASTER if arm == "master" else TRUE_SLAVE
        assert ident.arm(arm).tau_max_nm == ref.tau_max_nm


def test_identification_does_not_read_the_truth(campaign):
    # the same recordings from differently built hardware give different answers: nothing is copied
    heavier = run_campaign(master=TRUE_MASTER.with_(d_nms_rad=0.02), seed=0)
    d_default = identify_pair(campaign).master.d_nms_rad
    d_heavier = identify_pair(heavier).master.d_nms_rad
    assert d_heavier == pytest.approx(0.02, rel=0.05)
    assert d_default == pytest.approx(TRUE_MASTER.d_nms_rad, rel=0.05)


def test_same_seed_same_recordings_other_seed_other_noise():
    plans = friction_plans(FrictionExperiment(speeds_rad_s=(1.0,), travel_rad=1.0))
    a, b, c = (run_plans(plans, seed=s)[0] for s in (3, 3, 4))
    np.testing.assert_array_equal(a.theta, b.theta)
    np.testing.assert_array_equal(a.tau_cmd, b.tau_cmd)
    assert not np.array_equal(a.theta, c.theta)


def test_a_plan_that_puts_the_pen_on_the_paper_is_refused():
    # theta2 from 0.45 to 0.3 rad (theta3 = 0.1 rad): the tip goes from 11 mm above the sheet to 8 mm below
    ref = np.zeros((600, 3))
    ref[:, 1], ref[:, 2] = np.linspace(0.45, 0.3, 600), 0.1
    plan = Plan("low", "gravity", ref, np.zeros_like(ref), ((300, 600),))
    with pytest.raises(ValueError, match="pen touched the paper"):
        run_plans([plan])


def test_md_beats_single_decimation_ls_on_the_low_frequency_parameter(demo):
    ls, md = demo.rel_errors("ls"), demo.rel_errors("md")
    err_ls, err_md = np.mean(np.abs(ls["D"])), np.mean(np.abs(md["D"]))
    assert err_md < 0.5 * err_ls, (err_md, err_ls)
    # J comes from the same band as the single LS: identical, so MD is not better there
    np.testing.assert_allclose(md["J"], ls["J"], rtol=0, atol=0)
    # MD's D is the low band's own fit, not the single LS's
    for fit, single in zip(demo.md, demo.ls, strict=True):
        assert fit.joined["D"] == fit.per_band[1]["D"] != single["D"]


def test_md_with_one_band_is_plain_ls(demo):
    theta, tau = demo.recordings[0].arm("slave")
    window = demo.recordings[0].windows[0]
    one = Band("all", HIGH_BAND.cutoff_rad_s, HIGH_BAND.decimation, ("J", "D"))
    fit = multi_decimation(theta[:, 0], tau[:, 0], [one], window)
    plain = fit_joint1(theta[:, 0], tau[:, 0], HIGH_BAND.preprocess, window)
    assert fit.joined == {"J": plain["J"], "D": plain["D"]}


def test_md_sweep_shows_the_trade_off(demo):
    # heavy filtering and decimation alone: D fine but J worse; the J band alone: the reverse
    errors = demo.sweep([(HIGH_BAND.cutoff_rad_s, HIGH_BAND.decimation), (3.0, 100)])
    (j_high, d_high), (j_low, d_low) = errors
    assert j_high < j_low
    assert d_high > np.mean(np.abs(demo.rel_errors("md")["D"]))


def test_md_bands_must_supply_each_parameter_once():
    with pytest.raises(ValueError, match="exactly one band"):
        multi_decimation(np.zeros(5000), np.zeros(5000), [HIGH_BAND], (0, 5000))
    with pytest.raises(ValueError, match="supplies"):
        Band("x", 10.0, 10, ("K",))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"cutoff_rad_s": 400.0, "decimation": 10}, "Nyquist"),
        ({"cutoff_rad_s": 4000.0}, "out of range"),
        ({"decimation": 0}, "decimation"),
        ({"order": 0}, "order"),
    ],
)
def test_preprocess_rejects_bad_settings(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Preprocess(**kwargs)


def test_too_short_experiments_say_what_to_lengthen():
    recs = run_plans(gravity_plans(GravityExperiment(hold_s=0.3, settle_s=0.2)), seed=0)
    with pytest.raises(ValueError, match=r"hold window .* shorter than .*hold_s - settle_s"):
        identify_gravity(recs, "slave")
    rec = run_plans(inertia_plans(InertiaExperiment(duration_s=0.2, fade_s=0.05)), seed=0)[0]
    with pytest.raises(ValueError, match="too short"):
        identify_inertia(rec, "slave", GRAVITY)


def test_saturated_experiments_are_refused():
    cfg = InertiaExperiment(freqs_rad_s=(40.0, 60.0), n_lines=2, accel_rad_s2=80.0, duration_s=1.0)
    rec = run_plans(inertia_plans(cfg), seed=0)[0]  # two lines of 0.32 N m each on motor 1 (limit 0.5 N m)
    with pytest.raises(ValueError, match=r"motor \d reaches its .* N m limit .*accel_rad_s2"):
        identify_inertia(rec, "master", GRAVITY)


def test_non_exciting_experiments_are_refused():
    rec = run_plans(inertia_plans(InertiaExperiment(accel_rad_s2=0.0, duration_s=1.0)), seed=0)[0]
    with pytest.raises(ValueError, match=r"rad/s\^2 RMS .* does not excite"):
        identify_inertia(rec, "slave", GRAVITY)
    with pytest.raises(ValueError, match="at least 2 theta2"):
        GravityExperiment(theta2_rad=(0.9,))
    recs = run_plans(gravity_plans(GravityExperiment(theta3_rad=(0.5, 0.55))), seed=0)
    with pytest.raises(ValueError, match=r"sin\(theta3\) over .* need at least 0.2"):
        identify_gravity(recs, "slave")


def test_unsafe_or_impossible_plans_are_refused():
    with pytest.raises(ValueError, match="above the table"):
        GravityExperiment(theta2_rad=(0.2, 0.5), theta3_rad=(0.0, 0.5))
    with pytest.raises(ValueError, match="overshoots"):
        friction_plans(FrictionExperiment(speeds_rad_s=(5.0,), travel_rad=1.0, ramp_s=0.5))
    with pytest.raises(ValueError, match="need at least 2 windows"):
        identify_friction([], "slave")


def test_params_file_round_trips(tmp_path, campaign):
    ident = identify_pair(campaign)
    path = save_identified(ident.master, ident.slave, tmp_path / "p.json", seed=0)
    master, slave = load_identified(path)
    assert master == ident.master and slave == ident.slave
    assert not list(tmp_path.glob(".*.tmp"))


def test_params_file_errors_are_clear(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="not a readable JSON file.*python -m lettersim sysid"):
        load_identified(bad)
    path = save_identified(TRUE_MASTER, TRUE_SLAVE, tmp_path / "p.json")
    doc = json.loads(path.read_text())
    doc["slave"]["forearm_m"] = 0.2
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="forearm_m .* other arms"):
        load_identified(path)
    doc["slave"]["forearm_m"] = TRUE_SLAVE.forearm_m
    doc["master"]["gc1_nm"] = -1.0
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="'master' is invalid: gc1_nm"):
        load_identified(path)
    del doc["master"]["gc1_nm"]
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="exactly the ArmParams fields"):
        load_identified(path)
    with pytest.raises(FileNotFoundError, match="missing.json"):  # names the file it looked for
        load_identified(tmp_path / "missing.json")
    with pytest.warns(UserWarning, match="not found: using the nominal"):
        assert identified_or_nominal(tmp_path / "missing.json") == (TRUE_MASTER, TRUE_SLAVE)
    good = save_identified(TRUE_MASTER.with_(d_nms_rad=0.011), TRUE_SLAVE, tmp_path / "good.json")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert identified_or_nominal(good)[0].d_nms_rad == 0.011


def test_cli_prints_one_json_line_and_writes_the_params_file(tmp_path, capsys, truth):
    out = tmp_path / "identified_params.json"
    assert main(["sysid", "--json", "--fast", "--out", str(out)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1
    result = json.loads(lines[0])
    assert result["params_file"] == str(out)
    written = dict(zip(("master", "slave"), load_identified(out), strict=True))
    for arm in ("master", "slave"):
        ident, true = result["identified"][arm], result["true"][arm]
        assert ident == pytest.approx(param_values(written[arm]), rel=1e-9)  # the file holds what is printed
        rel = {k: (ident[k] - true[k]) / true[k] for k in PARAM_NAMES}
        assert result["rel_error"][arm] == pytest.approx(rel, rel=1e-6, abs=1e-9)
    for arm in ("master", "slave"):
        assert set(result["rel_error"][arm]) == set(PARAM_NAMES)
        assert max(abs(v) for v in result["rel_error"][arm].values()) < 0.05
        assert result["true"][arm] == pytest.approx(param_values(truth[arm]))
    md = result["md_vs_ls"]
    assert md["md"]["rel_error"]["D"] < md["ls"]["rel_error"]["D"]
    master, _ = load_identified(out)
    assert master.gc1_nm == pytest.approx(result["identified"]["master"]["gc1"])


def test_cli_bad_input_is_a_clear_error(capsys):
    assert main(["sysid", "--seed", "-1", "--fast"]) == 2
    assert "seed" in capsys.readouterr().err


@pytest.mark.skipif(not peer_available(), reason="mujoco.sysid needs the mujoco[sysid] extra")
def test_peer_mujoco_sysid_agrees_within_5_percent(campaign, truth):
    peer = peer_identify(campaign)
    assert peer.rms_angle_error_rad[1] < 0.1 * peer.rms_angle_error_rad[0]
    for arm in ("master", "slave"):
        got, want = param_values(peer.arm(arm)), param_values(truth[arm])
        for name in PARAM_NAMES:
            assert got[name] == pytest.approx(want[name], rel=0.05), (arm, name)
