"""The claims' verdict rules on synthetic letters: each verdict reached, and its reason."""

import numpy as np
import pytest

from lettersim.params import PAPER_MASTER, PAPER_SLAVE
from lettersim.studies.claims import Claim, claim_c1, claim_c2, claim_c3, claim_c4, claim_c5, claim_c6
from lettersim.studies.protocol import Protocol, ProtocolResult

HEIGHTS = (25.0, 55.0, 85.0, 100.0)


def result(ok: dict, f1: dict | None = None, seeds: int = 5, eval_seeds: int = 5) -> ProtocolResult:
    """ok[model][height]: letters that succeed per training seed, of 3 letters x eval_seeds each."""
    letters = {}
    for m, per_h in ok.items():
        letters[m] = {}
        for h in HEIGHTS:
            k = per_h.get(h, [0] * seeds)
            fs = (f1 or {}).get(m, {}).get(h, [0.5] * seeds)
            rows = []
            for s in range(seeds):
                left = k[s]  # spread seed s's successes over its eval seeds, 3 letters each
                rows.append([[min(3, max(0, left - 3 * e)), 3, fs[s]] for e in range(eval_seeds)])
            letters[m][h] = rows
    return ProtocolResult(Protocol(HEIGHTS, eval_seeds, 45.0), {m: ["x"] * seeds for m in ok}, letters)


ALL, NONE = [15] * 5, [0] * 5


def test_c1_verdicts():
    c = claim_c1(result({"conv": {}}))
    assert c.verdict == "reproduced" and c.value == 0.0 and c.n_training_seeds == 5 and c.n_eval_seeds == 5
    assert c.interval[1] < 0.2
    c = claim_c1(result({"conv": {25.0: ALL}}))
    assert c.verdict == "not reproduced" and "25 mm" in c.reason and c.value == 1.0
    c = claim_c1(result({"conv": {55.0: [3, 3, 2, 2, 2]}}))  # 12/75 = 16 %: neither fails nor writes clearly
    assert c.verdict == "partly", c


def test_c3_verdicts():
    c = claim_c3(result({"plt": {25.0: ALL, 55.0: ALL, 85.0: ALL}}))
    assert c.verdict == "reproduced" and c.value == 1.0
    c = claim_c3(result({"plt": {25.0: ALL, 55.0: ALL, 85.0: NONE}}))
    assert c.verdict == "partly" and "25, 55 of" in c.reason
    c = claim_c3(result({"plt": {100.0: ALL}}))
    assert c.verdict == "not reproduced"
    # 85 mm at 12 of 15 per seed = 80 % pooled, lower bound 0.70: writes
    c = claim_c3(result({"plt": {25.0: ALL, 55.0: ALL, 85.0: [12] * 5}}))
    assert c.verdict == "reproduced" and c.value == pytest.approx(0.8)


def test_c2_verdicts():
    f1 = {"md": {h: [0.85] * 5 for h in HEIGHTS}, "conv": {h: [0.4, 0.5, 0.45, 0.42, 0.48] for h in HEIGHTS}}
    ok = {"conv": {}, "md": {}, "plt": {25.0: ALL, 55.0: ALL, 85.0: ALL}}
    c = claim_c2(result(ok, f1))
    assert c.verdict == "reproduced" and c.value == pytest.approx(0.85)
    same = {"md": f1["conv"], "conv": f1["conv"]}
    c = claim_c2(result(ok, same))
    assert c.verdict == "partly" and c.reason.startswith("captures (F1 above CONV's, p < 0.05): no")
    ok_md_perfect = {"conv": {}, "md": {25.0: ALL, 55.0: ALL, 85.0: ALL}, "plt": {25.0: ALL, 55.0: ALL, 85.0: ALL}}
    c = claim_c2(result(ok_md_perfect, same))
    assert c.verdict == "not reproduced"


def test_c4_verdicts():
    rng = np.random.default_rng(0)
    theta = rng.uniform(0.95, 0.99, (45, 3))
    c = claim_c4(theta, theta - 0.3, 7.85)
    assert c.verdict == "reproduced" and c.n_eval_seeds == 45 and c.n_training_seeds == 0
    assert claim_c4(theta, theta, 7.85).verdict == "partly"
    assert claim_c4(theta - 0.5, theta, 7.85).verdict == "not reproduced"


def test_c5_verdicts():
    c = claim_c5([0.10, 0.12, 0.11, 0.09, 0.10], [0.02, -0.03, 0.01, 0.04, 0.02], 5)
    assert c.verdict == "reproduced" and c.interval[1] < 0.1
    c = claim_c5([0.10, -0.12, 0.11, -0.09, 0.0], [0.02, 0.03, 0.01, 0.04, 0.02], 5)
    assert c.verdict == "partly" and "excludes 0: no" in c.reason
    assert claim_c5([0.1, -0.1, 0.05, -0.05, 0.0], [0.3, 0.4, 0.35, 0.3, 0.5], 5).verdict == "not reproduced"


def test_c6_verdicts():
    table = {"master": PAPER_MASTER, "slave": PAPER_SLAVE}
    assert claim_c6([table, table]).verdict == "reproduced"
    off = {"master": PAPER_MASTER.with_(d_nms_rad=PAPER_MASTER.d_nms_rad * 2), "slave": PAPER_SLAVE}
    c = claim_c6([table, off])
    assert c.verdict == "partly" and c.interval == [0.0, pytest.approx(1.0)]


def test_a_claim_rejects_an_unknown_verdict():
    with pytest.raises(ValueError, match="verdict = 'maybe'; allowed"):
        Claim("C9", "x", "y", None, None, 0, 0, "maybe", "z")


def test_claims_asked_of_other_models_put_them_in_conv_md_plt_s_places(monkeypatch):
    from lettersim.studies import claims as claims_module

    fake = result(
        {"conv-t": {25.0: ALL}, "md-t": {}, "plt-t": {25.0: ALL, 55.0: ALL, 85.0: ALL}},
        f1={"md-t": {h: [0.9] * 5 for h in HEIGHTS}, "conv-t": {h: [0.4] * 5 for h in HEIGHTS}},
    )
    monkeypatch.setattr(claims_module, "seed_checkpoints", lambda models, seeds, folder: {m: ["x"] * 5 for m in models})
    monkeypatch.setattr(claims_module, "evaluate_seeds", lambda ckpts, protocol, cache, progress, jobs: fake)
    got = claims_module.measure_model_claims(("conv-t", "md-t", "plt-t"))
    assert got["models"] == {"conv": "conv-t", "md": "md-t", "plt": "plt-t"}
    by_id = {c["id"]: c for c in got["claims"]}
    assert by_id["C1"]["verdict"] == "not reproduced" and "25 mm" in by_id["C1"]["reason"]  # CONV-T writes at 25 mm
    assert by_id["C2"]["value"] == pytest.approx(0.9)  # MD-T's F1, not MD's
    assert by_id["C3"]["verdict"] == "reproduced"  # PLT-T writes at 25, 55, 85 mm and not at 100 mm
    with pytest.raises(ValueError, match="give three"):
        claims_module.measure_model_claims(("plt-t",))


def test_claims_of_ensembles_count_ensembles_as_the_units(monkeypatch, capsys):
    from lettersim.__main__ import main
    from lettersim.studies import claims as claims_module

    seen = {}

    def fake_eval(ckpts, protocol, cache, progress, jobs):
        seen.update(ckpts)
        return result({"conv-t": {}, "md-t": {}, "plt-t": {25.0: ALL, 55.0: ALL, 85.0: ALL}})

    def fake_seeds(models, seeds, folder):
        return {m: [f"{m}_seed{s}.pt" for s in seeds] for m in models}

    monkeypatch.setattr(claims_module, "seed_checkpoints", fake_seeds)
    monkeypatch.setattr(claims_module, "evaluate_seeds", fake_eval)
    got = claims_module.measure_model_claims(("conv-t", "md-t", "plt-t"), seeds=range(6), ensemble=3)
    assert [[p.name for p in u] for u in seen["plt-t"]] == [
        ["plt-t_seed0.pt", "plt-t_seed1.pt", "plt-t_seed2.pt"],
        ["plt-t_seed3.pt", "plt-t_seed4.pt", "plt-t_seed5.pt"],
    ]
    assert got["ensemble"] == 3 and got["training_seeds"] == [0, 1, 2, 3, 4, 5]
    with pytest.raises(ValueError, match="do not split into ensembles of size = 4"):
        claims_module.measure_model_claims(("conv-t", "md-t", "plt-t"), seeds=range(6), ensemble=4)
    assert main(["study", "claims", "--fast", "--ensemble", "3", "--out", "unused.json"]) == 2
    assert "--seeds and --ensemble go with --models" in capsys.readouterr().err
