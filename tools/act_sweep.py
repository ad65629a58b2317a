"""A small sweep of ACT's history H and chunk k (and the input noise), each trained once and
scored by the strict letter score at the trained heights: one JSON line per setting.

    python tools/act_sweep.py OUT_DIR "10,10,0.3" "10,50,0.3,clock" ...   (H, k, input_noise[, flags])

flags, any of: ``clock`` (the clock token), ``skip`` (``from_last_sample``), ``novae`` (no CVAE),
``seed=N`` (the training seed, default 0). A flag left out is off, as in the sweep's first rows,
so the library's default ACT is ``10,50,0.1,clock,skip``.

Each setting: ``fit`` with the library's defaults otherwise, then ``evaluate_model`` at 10, 40,
70 mm x 2 evaluation seeds (the command of ``python -m lettersim evaluate``).
"""

import json
import sys
import time
from pathlib import Path

from lettersim.data import Dataset
from lettersim.experiments import evaluate_model, summarise
from lettersim.models import ACTConfig, ACTModel, TrainConfig, fit, save_checkpoint
from lettersim.paths import data_path


def main(out_dir: str, *settings: str) -> None:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ds = Dataset.load(data_path("demos", "demos_20ms"))
    for s in settings:
        h, k, noise, *flags = s.split(",")
        seeds = [int(f[5:]) for f in flags if f.startswith("seed=")]
        unknown = [f for f in flags if f not in ("clock", "skip", "novae") and not f.startswith("seed=")]
        if unknown or len(seeds) > 1:
            raise SystemExit(f"error: setting {s!r}: flags are clock, skip, novae, seed=N (got {', '.join(flags)})")
        seed = seeds[0] if seeds else 0
        clock_token, skip, vae = "clock" in flags, "skip" in flags, "novae" not in flags
        config = ACTConfig(
            history_steps=int(h), chunk_steps=int(k), clock_token=clock_token, from_last_sample=skip, use_vae=vae
        )
        model = ACTModel(config, seed=seed)
        cfg = TrainConfig(**{**model.train_config_changes(), "input_noise": float(noise), "seed": seed})
        hist = fit(model, ds, cfg, progress=False)
        tag = "".join(f"_{f}" for f, on in (("clock", clock_token), ("skip", skip), ("novae", not vae)) if on)
        path = save_checkpoint(out / f"act_h{h}_k{k}_n{noise}{tag}_seed{seed}.pt", model, cfg, hist)
        t0 = time.perf_counter()
        per = summarise(evaluate_model(path, [10.0, 40.0, 70.0], seeds=2, progress=False))
        row = {
            "history_steps": int(h),
            "chunk_steps": int(k),
            "input_noise": float(noise),
            "clock_token": clock_token,
            "from_last_sample": skip,
            "use_vae": vae,
            "seed": seed,
            "train_s": round(hist.wall_s, 1),
            "eval_s": round(time.perf_counter() - t0, 1),
            "final_val_loss": hist.final_val_loss,
            "success_rate": {hh: v["success_rate"] for hh, v in per.items()},
            "f1_mean": {hh: v["f1_mean"] for hh, v in per.items()},
        }
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main(*sys.argv[1:])
