"""The whole identification run, its report (a Table II), and the identified-parameters file.

``run_sysid`` performs the campaign on both arms in one batch, identifies them by least
squares, runs the multi-decimation demonstration, and compares everything with the model's
own parameters (``effective_params``, used here only as the *true* reference for errors).
``save_identified`` / ``load_identified`` (re-exported from ``lettersim.identified``, where the
file format lives) write and read the parameters file (``python -m lettersim sysid`` writes
``results/identified_params.json``; the shipped one, which the controllers read, is
``data/identified_params.json``).
"""

from __future__ import annotations

from dataclasses import dataclass

from lettersim.identified import default_path, identified_or_nominal, load_identified, save_identified
from lettersim.params import PAPER_MASTER, PAPER_SLAVE, ArmParams, DeviceConfig, EncoderConfig
from lettersim.sim.touch import build_pair_model, effective_params
from lettersim.sysid.experiments import Campaign, Recording, run_campaign
from lettersim.sysid.identify import Identification, Preprocess, identify_pair
from lettersim.sysid.multidecimation import MDDemo, MDDemoConfig, md_demo
from lettersim.sysid.peer import PeerResult

__all__ = [
    "default_path",
    "PARAM_NAMES",
    "SysidReport",
    "format_table_ii",
    "identified_or_nominal",
    "load_identified",
    "param_values",
    "peer_json",
    "run_sysid",
    "save_identified",
    "table_ii",
    "true_params",
]


ARMS = ("master", "slave")
PARAM_NAMES = ("J1", "J2", "J3", "D", "gc1", "gc2", "gc3")
# Table II's units: J in 1e-3 kg m^2 (printed "mNm"), D in 1e-3 N m s/rad, gc in mN m
UNITS = {"J1": "1e-3 kg m^2", "J2": "1e-3 kg m^2", "J3": "1e-3 kg m^2", "D": "1e-3 N m s/rad"}
UNITS |= {k: "mN m" for k in ("gc1", "gc2", "gc3")}


def param_values(p: ArmParams) -> dict[str, float]:
    """Table II's seven numbers of one arm, SI units."""
    j1, j2, j3 = (float(v) for v in p.j)
    return {"J1": j1, "J2": j2, "J3": j3, "D": p.d_nms_rad, "gc1": p.gc1_nm, "gc2": p.gc2_nm, "gc3": p.gc3_nm}


def true_params() -> dict[str, ArmParams]:
    """The model's own effective parameters per arm (the reference for errors, never an input)."""
    model = build_pair_model()
    return {arm: effective_params(model, arm).params for arm in ARMS}


def table_ii(
    identified: dict[str, ArmParams], true: dict[str, ArmParams], extra: dict[str, dict[str, ArmParams]] | None = None
) -> list[dict]:
    """Rows like Table II: per parameter and arm, identified / true / paper (and ``extra`` columns).

    Values are in Table II's units (see ``UNITS``); ``rel_error`` is identified / true - 1.
    """
    paper = {"master": PAPER_MASTER, "slave": PAPER_SLAVE}
    rows = []
    for name in PARAM_NAMES:
        row = {"parameter": name, "unit": UNITS[name]}
        for arm in ARMS:
            ident, tru, pap = (param_values(x[arm])[name] for x in (identified, true, paper))
            row[arm] = {"identified": ident * 1e3, "true": tru * 1e3, "paper": pap * 1e3, "rel_error": ident / tru - 1}
            for col, params in (extra or {}).items():
                row[arm][col] = param_values(params[arm])[name] * 1e3
        rows.append(row)
    return rows


def format_table_ii(rows: list[dict]) -> str:
    """Plain-text Table II: identified / true / paper (and extra columns) per arm, with the error."""
    extra = [k for k in rows[0]["master"] if k not in ("identified", "true", "paper", "rel_error")]
    cols = ["ident.", "true", "paper", *extra]
    w = 8
    block = w * (len(cols) + 1)
    lines = [
        f"{'':4}{'unit':>16} |" + "".join(f"{arm:^{block}}|" for arm in ARMS),
        f"{'':4}{'':>16} |" + ("".join(f"{c:>{w}}" for c in [*cols, "error"]) + "|") * 2,
    ]
    for r in rows:
        line = f"{r['parameter']:4}{r['unit']:>16} |"
        for arm in ARMS:
            a = r[arm]
            line += "".join(f"{a[c]:{w}.4g}" for c in ["identified", "true", "paper", *extra])
            line += f"{a['rel_error'] * 100:+{w - 1}.2f}%|"
        lines.append(line)
    return "\n".join(lines)


@dataclass(frozen=True, eq=False)
class SysidReport:
    """Everything one identification run produced."""

    identification: Identification
    true: dict[str, ArmParams]
    md: MDDemo
    recordings: list[Recording]
    seed: int
    fast: bool
    encoder: EncoderConfig

    @property
    def identified(self) -> dict[str, ArmParams]:
        return {"master": self.identification.master, "slave": self.identification.slave}

    def rel_error(self) -> dict[str, dict[str, float]]:
        """identified / true - 1, per arm and parameter."""
        return {
            arm: {k: param_values(self.identified[arm])[k] / v - 1 for k, v in param_values(self.true[arm]).items()}
            for arm in ARMS
        }

    def to_json(self) -> dict:
        """The CLI's JSON: true, identified, rel_error (per arm, per parameter, SI units) and md_vs_ls."""
        return {
            "units": {"J": "kg m^2", "D": "N m s/rad", "gc": "N m"},
            "true": {arm: param_values(self.true[arm]) for arm in ARMS},
            "identified": {arm: param_values(self.identified[arm]) for arm in ARMS},
            "paper": {arm: param_values(p) for arm, p in zip(ARMS, (PAPER_MASTER, PAPER_SLAVE), strict=True)},
            "rel_error": self.rel_error(),
            "max_abs_rel_error": max(abs(v) for arm in self.rel_error().values() for v in arm.values()),
            "md_vs_ls": self.md.summary(),
            "seed": self.seed,
            "fast": self.fast,
            "encoder_noise_std_rad": self.encoder.noise_std_rad,
        }


def run_sysid(
    seed: int = 0,
    fast: bool = False,
    campaign: Campaign = Campaign(),
    preprocess: Preprocess = Preprocess(),
    encoder: EncoderConfig = EncoderConfig(),
    md: MDDemoConfig | None = None,
    device: DeviceConfig | str = DeviceConfig(),
) -> SysidReport:
    """Campaign -> least squares -> report, plus the MD demonstration (fewer worlds when ``fast``).

    ``device``: the simulated hardware's imperfections for the campaign (``DeviceConfig`` or a
    preset's name); the least squares (Table II's model) has no term for its dry friction.
    """
    recs = run_campaign(campaign, encoder=encoder, seed=seed, device=device)
    ident = identify_pair(recs, preprocess)
    md = md if md is not None else MDDemoConfig(n_worlds=2 if fast else 4)
    return SysidReport(ident, true_params(), md_demo(md, seed), recs, seed, fast, encoder)


def peer_json(peer: PeerResult, true: dict[str, ArmParams]) -> dict:
    """The peer fit's JSON: identified values, identified / true - 1 (per arm and parameter, SI), seconds."""
    return {
        "identified": {arm: param_values(peer.arm(arm)) for arm in ARMS},
        "rel_error": {
            arm: {k: v / param_values(true[arm])[k] - 1 for k, v in param_values(peer.arm(arm)).items()} for arm in ARMS
        },
        "seconds": peer.seconds,
    }
