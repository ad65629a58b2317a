"""DAgger with the simulated person as the expert, in HG-DAgger's form: the person takes over.

DAgger (Ross, Gordon & Bagnell, AISTATS 2011) rolls the trained policy out, lets the expert label
the states the policy visits, adds those labels to the data and trains again, for a few rounds. The
expert here is the simulated person (``operator.Operator``, its model unchanged), and its label, the
master motion it makes, exists only with its hand on the master. So the labels are collected as in
HG-DAgger (Kelly et al., ICRA 2019; the human-gated variant): per letter the policy writes alone
from an evaluation run's start (``evaluate_model``'s start pose and encoder noise for a trained
height and an evaluation seed; the slave follows the policy's command as in ``run_autonomous``)
until a handover time drawn for that letter; then the person takes the master where the policy
left it, with the bilateral law on, and finishes the letter:

1. it looks at the paper and judges the ink so far as the strict score does (``metrics.score_letter``:
   the A registered to the ink within the person's own range, a stroke drawn when ink lies within
   2 mm of at least 70 % of it); every other stroke is still to write, whole, in the letter's order
   (a stroke the policy began is written again from its start);
2. it lifts the stylus by its pen-up height and carries it to above the first of those strokes
   (a minimum-jerk reach in the letter's lift and pen-up move times, the hand's own spring and
   damper; the one piece of hand motion written here, as the experimenter's placing of the stylus
   is at a demonstration's start);
3. it writes those strokes with the operator model of every demonstration: the paper found by
   feel, pressure by feel, position by sight. The letter's size, place and slant are on the paper
   already, so the plan of the rest takes them from there and draws none of its own: the A that
   step 1 registered to the drawn strokes, or, with no stroke drawn, the A where the run's start
   put it. The rest of the operator's variation (timing, pressure, stiffness, tremor) is drawn as
   in every demonstration; the demonstration's ``reference_strokes_mm`` is the A so planned.

Where every stroke is drawn at the handover the person does not take over and the policy writes on.

The recorded demonstration is the whole letter, so that the learner sees the states the policy led
to (its LSTM carries them) and then the person's answer. Its master channels hold what the slave's
law followed: before the handover the policy's command, each 20 ms output placed at the time it
predicts (20 ms later) and linear in between, with no hand force; after it, the master's own state.
The policy's part is thus labelled by the policy itself: HG-DAgger keeps only the expert's segments,
which the paper's training cannot (it draws windows anywhere in a trial); ``meta["dagger"]
["handover_s"]`` says where each letter's part of the person begins. While the policy writes, the
master is servoed to its command by the position half of the law (no force channel: no hand holds
it), so that the person finds the stylus where the policy has the master.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from lettersim._version import __version__
from lettersim.autonomy import WARMUP_S, run_without_diverged
from lettersim.checks import check_range, check_size
from lettersim.collect import with_scores
from lettersim.control import ArmEstimator, ControlDiverged, common_inertia, friction_gravity
from lettersim.control.bilateral import MAX_DTHETA_RAD_S
from lettersim.data.dataset import Dataset, file_sha256
from lettersim.data.demo import Demo
from lettersim.experiments import start_jitter_mm, world_ids
from lettersim.identified import identified_or_nominal
from lettersim.metrics import Criteria, score_letter
from lettersim.models import load_checkpoint
from lettersim.operator.human import HumanConfig, Operator, human_config
from lettersim.operator.letters import LETTER_A, Letter
from lettersim.operator.teleop import demo_from_log, start_pose
from lettersim.params import (
    INK_THRESHOLD_N,
    LETTER_S,
    MODEL_PERIOD_S,
    TRAINED_HEIGHTS_MM,
    DeviceConfig,
    Gains,
    Timing,
    as_device,
)
from lettersim.sim.world import TouchPairWorld

__all__ = [
    "DRAWN",
    "EVALUATION_SEEDS",
    "FIRST_DAGGER_SEED",
    "HANDOVER_S",
    "VARIANT",
    "Dagger",
    "aggregate",
    "collect_dagger",
    "takeover",
]

# the protocol evaluates seeds 0-4, the checkpoint selection 1000-1099: collecting sees neither
FIRST_DAGGER_SEED = 2000
EVALUATION_SEEDS = (FIRST_DAGGER_SEED, FIRST_DAGGER_SEED + 1, FIRST_DAGGER_SEED + 2)
# from before the first stroke (the choice at the apex, ~1 s) to the first stroke's end: the person
# needs up to ~12.5 s of the letter's 15 to write all three strokes itself, reach included
HANDOVER_S = (0.5, 4.0)
LATEST_HANDOVER_S = LETTER_S - 1.0
# the person judges a stroke drawn as the strict score would (registered; tol_mm, stroke_coverage_min)
DRAWN = Criteria()
FIRST_TRIAL_ID = 100_000  # the person's trial streams: apart from the demonstrations' 0-44
VARIANT = "HG-DAgger takeover (Kelly et al. 2019): the policy writes alone until a drawn handover, the person finishes"


@dataclass(frozen=True)
class Dagger:
    """One round of DAgger's collection: which policies write, where, and when the person takes over.

    Every model writes one letter per trained height and evaluation seed; the person takes the master
    at a time drawn per letter, uniform in ``handover_s`` [s] on the 20 ms grid, from the stream
    (``seed``, the letter's trial id), which also draws the person's variation.
    """

    models: tuple  # checkpoint files (e.g. data/models/seeds/plt_seed0.pt ...)
    evaluation_seeds: tuple = EVALUATION_SEEDS
    heights_mm: tuple = TRAINED_HEIGHTS_MM  # no unlearned height takes part
    handover_s: tuple = HANDOVER_S
    seed: int = 0

    def __post_init__(self) -> None:
        models = tuple(str(m) for m in self.models) if isinstance(self.models, tuple | list) else ()
        if not models:
            raise ValueError("models is empty: give at least one checkpoint, e.g. data/models/seeds/plt_seed0.pt")
        for m in models:
            if not Path(m).is_file():
                raise ValueError(f"model {m}: no such checkpoint file")
        seeds = tuple(self.evaluation_seeds) if isinstance(self.evaluation_seeds, tuple | list) else ()
        if not seeds:
            raise ValueError(f"evaluation_seeds is empty: give at least one, e.g. {FIRST_DAGGER_SEED}")
        for i, s in enumerate(seeds):
            # disjoint from the protocol's 0-4 and the selection's 1000-1099: collecting chooses nothing it is judged on
            check_size(f"evaluation_seeds[{i}]", s, FIRST_DAGGER_SEED, 2**31 - 1)
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"evaluation_seeds = {list(seeds)}: each seed once")
        heights = tuple(float(h) for h in np.atleast_1d(self.heights_mm))
        trained = ", ".join(f"{h:g}" for h in TRAINED_HEIGHTS_MM)
        if not heights or not set(heights) <= set(TRAINED_HEIGHTS_MM):
            raise ValueError(
                f"heights_mm = {list(heights)} mm: DAgger collects at the trained heights only ({trained} mm)"
            )
        hs = tuple(self.handover_s) if isinstance(self.handover_s, tuple | list) else ()
        if len(hs) != 2:
            raise ValueError(
                f"handover_s = {self.handover_s!r}: give two times [s], the earliest and the latest handover"
            )
        check_range("handover_s[0]", float(hs[0]), 0.0, LATEST_HANDOVER_S, "s")
        check_range("handover_s[1]", float(hs[1]), float(hs[0]), LATEST_HANDOVER_S, "s")
        check_size("seed", self.seed, 0, 2**31 - 1)
        object.__setattr__(self, "models", models)
        object.__setattr__(self, "evaluation_seeds", tuple(int(s) for s in seeds))
        object.__setattr__(self, "heights_mm", heights)
        object.__setattr__(self, "handover_s", (float(hs[0]), float(hs[1])))

    def handovers(self, trial_ids) -> np.ndarray:
        """(N,) when the person takes over each letter [s], on the 20 ms grid, one stream per trial id."""
        lo, hi = self.handover_s
        t = [np.random.default_rng([self.seed, int(i), 23]).uniform(lo, hi) for i in trial_ids]
        return np.round(np.asarray(t) / MODEL_PERIOD_S) * MODEL_PERIOD_S


def _min_jerk(u: float) -> float:
    u = min(max(u, 0.0), 1.0)
    return u**3 * (10 - 15 * u + 6 * u**2)


class _Person:
    """The person's hand on one master from the handover on: the reach, then the operator's rest of the letter."""

    def __init__(self, t0_s, tip_m, rest: Letter, cfg: HumanConfig, seed, trial_id, paper_forward_m, move_s) -> None:
        self.op = Operator(1, paper_forward_m, rest, cfg, seed=seed, trial_ids=[trial_id])
        self.k, self.d = float(self.op.var.stiffness_n_m[0]), cfg.damping_ns_m
        self.t0, self.lift_s, self.move_s = t0_s, rest.lift_s, move_s
        self.p0 = np.array(tip_m, dtype=float)
        self.p1 = self.p0 + [0.0, 0.0, cfg.hover_mm * 1e-3]
        x, y = rest.home_mm  # paper mm (x right, y away) -> the arm's frame (x forward, y left), as start_pose
        self.p2 = np.array([paper_forward_m + y * 1e-3, -x * 1e-3, self.p1[2]])
        self.t1 = None

    def force(self, t_s, tip_m, vel_m_s, pen_m, ink) -> np.ndarray:
        """The hand's force on the stylus (3,) [N], arm frame; arguments as ``Operator.force``'s, one world."""
        u = t_s - self.t0
        if u < self.lift_s + self.move_s:
            if u < self.lift_s:
                aim = self.p0 + _min_jerk(u / self.lift_s) * (self.p1 - self.p0)
            else:
                aim = self.p1 + _min_jerk((u - self.lift_s) / self.move_s) * (self.p2 - self.p1)
            return self.k * (aim - tip_m) - self.d * vel_m_s
        if self.t1 is None:  # above the first stroke to write: from here the operator writes, on its own clock
            self.op.begin(self.p2[None])
            self.t1 = t_s
        return self.op.force(t_s - self.t1, tip_m[None], vel_m_s[None], pen_m[None], np.array([ink]))[0]


def takeover(
    policy,
    heights_mm,
    evaluation_seeds,
    handover_s,
    duration_s: float = LETTER_S,
    *,
    trial_ids=None,
    seed: int = 0,
    human: HumanConfig | str = "today",
    letter: Letter = LETTER_A,
    gains: Gains = Gains(),
    timing: Timing = Timing(),
    control_params=None,
    device: DeviceConfig | str = DeviceConfig(),
    warmup_s: float = WARMUP_S,
    progress: bool = True,
) -> list[Demo]:
    """One letter per world (N,): ``policy`` writes alone until ``handover_s`` (N,) [s], then the person (1 kHz Demos).

    policy: a ``models`` stepper (``model.stepper()``); heights_mm, evaluation_seeds (N,): each world's
    paper and the evaluation run it starts as (``evaluate_model``'s start pose and encoder noise;
    before the handover its slave moves as there, bit for bit). trial_ids (N,): the person's streams
    (default 0..N-1); seed: the person's seed. human: the operator (a ``HumanConfig`` or a preset's
    name). warmup_s: as ``run_autonomous``'s. A world's letter is the same alone as in any batch.
    """
    heights = np.atleast_1d(np.asarray(heights_mm, dtype=float))
    n = len(heights)
    eval_seeds = [int(s) for s in np.atleast_1d(evaluation_seeds)]
    hand_s = np.atleast_1d(np.asarray(handover_s, dtype=float))
    if len(eval_seeds) != n or hand_s.shape != (n,):
        raise ValueError(
            f"heights_mm, evaluation_seeds and handover_s need one value per world: got {n}, "
            f"{len(eval_seeds)}, {hand_s.size}"
        )
    check_range("duration_s", duration_s, timing.model_period_s, 120.0, "s")
    for i, h in enumerate(hand_s):
        check_range(f"handover_s[{i}]", float(h), 0.0, duration_s, "s")
    trial_ids = list(range(n)) if trial_ids is None else [int(t) for t in trial_ids]
    # the person plans the rest on the letter on the paper: its size, place and slant are not its to draw
    rest_cfg = replace(human_config(human), size_spread=0.0, offset_spread_mm=0.0, slant_spread_rad=0.0)
    master_p, slave_p = identified_or_nominal() if control_params is None else control_params
    jitter = start_jitter_mm(eval_seeds)
    theta0 = start_pose(heights, letter, jitter_mm=jitter)
    # the policy's A lies where its run started: the start's offset, arm (x fwd, y left) -> paper (x right, y away)
    strokes = letter.strokes_mm[None] + np.stack([-jitter[:, 1], jitter[:, 0]], axis=1)[:, None, None, :]
    w = TouchPairWorld(n, heights, seed=0, world_ids=world_ids(heights, eval_seeds), device=as_device(device))
    w.reset(heights, theta0=theta0)
    j = common_inertia(master_p, slave_p)
    j2 = j / 2
    est = ArmEstimator([master_p, slave_p], gains, timing, n, np.tile(j, 2))
    theta = w.encoders()
    zero = np.zeros((n, 3))
    est.reset(
        theta,
        np.concatenate(
            [friction_gravity(theta[:, :3], zero, master_p), friction_gravity(theta[:, 3:], zero, slave_p)], axis=1
        ),
    )
    dt = timing.control_period_s
    every = int(round(timing.model_period_s / dt))
    steps = int(round(duration_s / dt))
    ticks = -(-steps // every)
    warm = int(round(warmup_s / timing.model_period_s))
    hand_step = every * np.round(hand_s / timing.model_period_s).astype(int)
    base_m, base_s = np.asarray(w.layout.master_base), np.asarray(w.layout.slave_base)
    g = gains
    people: list[_Person | None] = [None] * n
    taken = np.zeros(n, dtype=bool)
    blank = {"taken_over": False, "strokes_drawn": None, "strokes_left": None, "placed": None}
    record = [{"handover_s": float(h)} | blank for h in hand_s]
    buf = np.empty((steps, n, 27))
    refs = np.empty((ticks, n, 9))
    tau_ref = np.zeros((n, 6))
    f = np.zeros((n, 3))
    policy.reset(n)
    for k in tqdm(range(steps), desc=f"DAgger: {n} letters", disable=not progress, mininterval=0.5):
        st = est.sense(theta)
        if not np.abs(st.dtheta).max() <= MAX_DTHETA_RAD_S:  # NaN fails too
            i = int(np.argmax(np.nan_to_num(np.abs(st.dtheta), nan=np.inf).max(axis=1)))
            raise ControlDiverged(f"world {i}: the loop diverged at t = {k * dt:.3f} s", i, k * dt)
        th_m, th_s, dth_m, dth_s = st.theta[:, :3], st.theta[:, 3:], st.dtheta[:, :3], st.dtheta[:, 3:]
        res_m, res_s = st.tau_res[:, :3], st.tau_res[:, 3:]
        if k % every == 0:  # the policy runs every model period, its command held in between (run_autonomous)
            tick = k // every
            if tick == 0:
                hold = np.concatenate([th_s, zero, zero], axis=1)
            if tick == 0 or not taken.all():
                ref = policy.step(*(np.ascontiguousarray(a) for a in (th_s, dth_s, res_s)))
            if tick < warm:
                ref = hold
            refs[tick] = ref
        for i in np.flatnonzero((hand_step == k) & ~taken):
            ink = w.ink(i)  # what the person sees on the paper
            seen = score_letter(ink.xy_mm, ink.t_s, strokes[i], DRAWN)
            left = [s for s, c in enumerate(seen.stroke_coverage) if c < DRAWN.stroke_coverage_min]
            placed = None
            if len(left) < len(strokes[i]):  # a drawn stroke fixes the A's place, size and slant on the paper
                strokes[i] = seen.registration.apply(strokes[i])
                placed = seen.to_dict()["registration"]
            drawn = [round(float(c), 4) for c in seen.stroke_coverage]
            record[i] |= {"strokes_drawn": drawn, "strokes_left": left, "placed": placed}
            if left:
                rest = Letter(
                    f"{letter.name}, the rest",
                    strokes[i, left],
                    tuple(letter.write_s[s] for s in left),
                    tuple(letter.move_s[s] for s in left),
                    letter.duration_s,
                    letter.lift_s,
                    letter.settle_s,
                )
                tip = w.sensordata[i, 4:7] - base_m
                people[i] = _Person(
                    k * dt, tip, rest, rest_cfg, seed, trial_ids[i], w.layout.paper_forward_m, letter.move_s[0]
                )
                taken[i] = record[i]["taken_over"] = True
        if taken.any():
            sensor = w.sensordata  # the hand feels the stylus, the eye sees the pen (last step's state), as Teleop
            for i in np.flatnonzero(taken):
                f[i] = people[i].force(
                    k * dt,
                    sensor[i, 4:7] - base_m,
                    sensor[i, 7:10],
                    sensor[i, 1:4] - base_s,
                    bool(sensor[i, 0] > INK_THRESHOLD_N),
                )
        alone = ~taken[:, None]
        # the slave: eq. 3 with the master, or with the policy's command in its place (SlaveController's arithmetic)
        o_th = np.where(alone, ref[:, :3], th_m)
        o_dth = np.where(alone, ref[:, 3:6], dth_m)
        o_res = np.where(alone, ref[:, 6:], res_m)
        pos = g.kp * (o_th - th_s) + g.kd * (o_dth - dth_s)
        tau_ref[:, 3:] = j2 * pos - 0.5 * g.kf * (o_res + res_s)
        # the master: eq. 4 once held; before, servoed to the command by the position half alone (no hand)
        servo = g.kp * (ref[:, :3] - th_m) + g.kd * (ref[:, 3:6] - dth_m)
        tau_ref[:, :3] = np.where(alone, j2 * servo, -j2 * pos - 0.5 * g.kf * (res_m + res_s))
        tau = est.actuate(tau_ref)
        row = buf[k]
        row[:, 0:3], row[:, 3:6], row[:, 6:9] = th_m, dth_m, res_m
        row[:, 9:12], row[:, 12:15], row[:, 15:18] = th_s, dth_s, res_s
        row[:, 18:24], row[:, 24:27] = tau, f
        w.step6(tau, f)
        theta = w.encoders()
    # before the handover the master channels are the command the slave followed, each output at the time it predicts
    at = every * np.arange(ticks + 1)
    demos = []
    for i in range(n):
        upto = int(hand_step[i]) if taken[i] else steps
        told = np.concatenate([hold[i][None], refs[:, i]])  # (ticks + 1, 9): the held start, then output k at k + 1
        rows = np.arange(upto)
        buf[:upto, i, 0:9] = np.stack([np.interp(rows, at, told[:, c]) for c in range(9)], axis=1)
        meta = {
            "seed": seed,
            "trial_id": trial_ids[i],
            "letter": letter.name,
            "dagger": {"evaluation_seed": eval_seeds[i]} | record[i],
        }
        demos.append(demo_from_log(buf[:, i], dt, heights[i], w, i, strokes[i], meta))
    return demos


def _strict(demo: Demo) -> dict:
    """The strict score of the whole letter (the protocol's, stroke order included), for the record."""
    ink = demo.ink_mask
    v = score_letter(demo.pen_xy_mm[ink], np.flatnonzero(ink) * demo.period_s, demo.reference_strokes_mm)
    return {"success": bool(v.success), "f1": round(float(v.f1), 4), "order": v.order, "reasons": list(v.reasons)}


def collect_dagger(
    cfg: Dagger,
    *,
    operator: str | HumanConfig = "today",
    device: DeviceConfig | str = DeviceConfig(),
    duration_s: float = LETTER_S,
    progress: bool = True,
) -> Dataset:
    """The new letters of one DAgger round (1 kHz): every model x height x evaluation seed of ``cfg``, one each.

    Each demo's ``meta["dagger"]`` names its policy (file, SHA-256, model), its evaluation seed, its
    handover [s], whether the person took over, the strokes the policy had drawn and those left;
    ``meta["letter"]`` is the collection's legibility (as every demonstration's), ``meta["strict"]``
    the protocol's strict score of the whole letter. A policy that drives its loop unstable loses
    that letter (the batch runs again without it; ``meta["dagger"]["lost"]`` lists it).
    """
    human = human_config(operator)
    policies = [(Path(p), load_checkpoint(p).model) for p in cfg.models]  # a bad file fails before any letter
    seeds = np.asarray(cfg.evaluation_seeds)
    grid_h = np.repeat(cfg.heights_mm, len(seeds))
    grid_s = np.tile(seeds, len(cfg.heights_mm))
    demos, lost = [], []
    for m, (path, model) in enumerate(policies):
        tids = FIRST_TRIAL_ID + 1000 * m + np.arange(len(grid_h))
        hand = cfg.handovers(tids)
        policy = {"file": str(path), "sha256": file_sha256(path), "model": model.name}

        def run(alive: list[int], model=model, hand=hand, tids=tids) -> list[Demo]:
            return takeover(
                model.stepper(),
                grid_h[alive],
                grid_s[alive],
                hand[alive],
                duration_s,
                trial_ids=tids[alive],
                seed=cfg.seed,
                human=human,
                device=device,
                progress=progress,
            )

        def note(i: int, t_s: float, policy=policy) -> None:
            lost.append(policy | {"height_mm": float(grid_h[i]), "evaluation_seed": int(grid_s[i]), "t_s": t_s})

        got = run_without_diverged(run, len(grid_h), note)[0].values()
        for d in got:
            d = with_scores(d)
            meta = dict(d.meta) | {"strict": _strict(d)}
            meta["dagger"] = {"policy": policy} | meta["dagger"]
            demos.append(replace(d, meta=meta))
    if not demos:
        raise ValueError(f"every letter's loop diverged ({len(lost)} letters): no demonstration to add")
    meta = {
        "lettersim_version": __version__,
        "dagger": {
            "variant": VARIANT,
            "round": {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(cfg).items()},
            "lost": lost,
            "operator": asdict(human),
            "duration_s": duration_s,
        },
        "control_period_s": Timing().control_period_s,
    }
    return Dataset(tuple(demos), meta)


def aggregate(base: Dataset, new: Dataset, base_source: str | None = None) -> Dataset:
    """DAgger's aggregation: ``base``'s demonstrations, then ``new``'s resampled to ``base``'s period.

    The meta is ``base``'s (the shipped collection's record stays as it was) plus ``new``'s "dagger"
    record, with how many demonstrations each part holds and where the base came from.
    """
    added = tuple(d.resample(base.period_s) for d in new)
    if len(added[0]) != len(base[0]):
        raise ValueError(
            f"the new letters last {len(added[0]) * base.period_s:g} s, the base's {len(base[0]) * base.period_s:g} s:"
            " collect them as long as the base (--duration-s)"
        )
    record = dict(new.meta.get("dagger", {})) | {"n_base": len(base), "n_new": len(new), "base": base_source}
    rounds = list(base.meta.get("dagger_rounds", [])) + [record]
    return Dataset(
        base.demos + added, {k: v for k, v in base.meta.items() if k != "dagger_rounds"} | {"dagger_rounds": rounds}
    )
