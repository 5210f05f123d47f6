"""sb3_fog's METRA beside the official METRA code: env steps per second, side by side, on one machine.

For each width (2 x 256, 2 x 1024 for actor, critics and phi) the runs alternate, one process at a
time: official, sb3_fog, [sb3_fog before the speed-ups], official, sb3_fog, ... (``--pairs``
rounds), so that a machine that drifts hits every side alike. Both run METRA's schedule on
HalfCheetah with 16-D continuous skills and preset state normalisation: 8 trajectories x 200 steps,
then 50 gradient steps of batch 256, training from 10,000 transitions, one torch thread. The
official code runs as upstream runs it (one sampler worker process); sb3_fog steps the 8
trajectories together (``--n-envs 8``), as its configs do. Each run's epochs from ``--skip`` on are
averaged (wall time, and CPU time of the main process: the official sampler's worker is another
process, so its CPU share is not in ``*_cpu_s``); the load average is recorded per epoch.

The official side needs a port of the official METRA code, which is not part of this repository: a
folder holding upstream's code under ``METRA/`` moved to MuJoCo's Python bindings, a timing harness
``official_timed.py`` and a ``venv/``, given in ``--official`` or
``$METRA_PORT``; without it only sb3_fog runs, and the JSON says so. Results go to
``benchmarks/results/official_comparison.json``.

    python benchmarks/official_comparison.py --official /path/to/port --widths 256 1024 --pairs 2
    python benchmarks/official_comparison.py --before /path/to/older/checkout   # adds the old sb3_fog
    python benchmarks/official_comparison.py --official /path/to/port --widths 1024 --epochs 16 --bf16   # adds sb3_fog with bf16 matmuls

``--bf16`` adds a side ``sb3_fog_bf16``: the same with ``policy_kwargs={"bf16_matmuls": True}`` (the
actor's hidden layers and the Qs under bf16 autocast; only on a CPU with bf16 instructions).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from common import cpu_model

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "official_comparison.json"
EPOCH_STEPS = 8 * 200
OFFICIAL_FLAGS = (
    "--run_group Timing --env half_cheetah --max_path_length 200 --seed {seed} --traj_batch_size 8 --n_parallel 1 "
    "--normalizer_type preset --eval_plot_axis -50 50 -50 50 --trans_optimization_epochs 50 --n_epochs_per_save 10000 "
    "--sac_max_buffer_size 1000000 --algo metra --discrete 0 --dim_option 16 --use_gpu 0 --n_thread 1 "
    "--eval_record_video 0 --model_master_dim {width} --n_epochs {epochs} --n_epochs_per_log {never} "
    "--n_epochs_per_eval {never}"
)



def official_ready(port: Path | None) -> str | None:
    """Why the official side cannot run (``None``: it can)."""
    if port is None:
        return "no METRA port given (--official or $METRA_PORT)"
    for path in ("METRA/tests/main.py", "official_timed.py", "venv/bin/python"):
        if not (port / path).exists():
            return f"{port / path} is missing (the port needs METRA/, official_timed.py and venv/; see this script's docstring)"
    return None


def run_official(port: Path, width: int, epochs: int, seed: int, out: Path) -> list[dict[str, Any]]:
    flags = OFFICIAL_FLAGS.format(seed=seed, width=width, epochs=epochs, never=epochs + 1).split()
    env = {**os.environ, "PYTHONPATH": f"{port / 'METRA'}:{port / 'METRA/garaged/src'}", "MUJOCO_GL": "egl", "OMP_NUM_THREADS": "1"}
    command = [str(port / "venv/bin/python"), str(port / "official_timed.py"), str(out), "--", *flags]
    with open(out.with_suffix(".log"), "w") as log:
        subprocess.run(command, cwd=port / "METRA", env=env, stdout=log, stderr=subprocess.STDOUT, check=True)
    records = [json.loads(line) for line in out.read_text().splitlines() if line.strip()]
    return [
        {"epoch": r["epoch"], "epoch_s": r["epoch_s"], "collect_s": r["sample_s"], "train_s": r["grad_s"],
         "epoch_cpu_s": r["epoch_cpu_s"], "loadavg": r["loadavg"]}
        for r in records if "epoch" in r
    ]


def run_sb3_fog(
    width: int, epochs: int, seed: int, n_envs: int, out: Path, code: Path | None, bf16: bool = False
) -> list[dict[str, Any]]:
    env = {**os.environ, "MUJOCO_GL": "egl", "OMP_NUM_THREADS": "1"}
    if code is not None:  # another checkout of sb3_fog (e.g. before the speed-ups) on the same venv
        env["PYTHONPATH"] = str(code)
    command = [sys.executable, str(HERE / "metra_epoch_timing.py"), "--width", str(width), "--epochs", str(epochs),
               "--n-envs", str(n_envs), "--seed", str(seed), "--out", str(out), *(["--bf16"] if bf16 else [])]
    with open(out.with_suffix(".log"), "w") as log:
        subprocess.run(command, env=env, stdout=log, stderr=subprocess.STDOUT, check=True)
    records = [json.loads(line) for line in out.read_text().splitlines() if line.strip()]
    return [
        {"epoch": r["epoch"], "epoch_s": r["collect_s"] + r.get("train_s", 0.0), "collect_s": r["collect_s"],
         "train_s": r.get("train_s", 0.0), "epoch_cpu_s": r["collect_cpu_s"] + r.get("train_cpu_s", 0.0), "loadavg": r["loadavg"]}
        for r in records if "epoch" in r
    ]


def summarise(epochs: list[dict[str, Any]], skip: int) -> dict[str, Any]:
    timed = [e for e in epochs if e["epoch"] >= skip]
    if not timed:
        raise RuntimeError(f"no epoch at or after {skip} was recorded")

    def mean(key: str) -> float:
        return statistics.fmean(e[key] for e in timed)

    return {
        "epochs_timed": len(timed),
        "epoch_s": mean("epoch_s"),
        "collect_s": mean("collect_s"),
        "ms_per_gradient_step": 1000 * mean("train_s") / 50,
        "epoch_cpu_s": mean("epoch_cpu_s"),
        "env_steps_per_s": EPOCH_STEPS / mean("epoch_s"),
        "loadavg": [min(e["loadavg"] for e in timed), max(e["loadavg"] for e in timed)],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--official", type=Path, default=os.environ.get("METRA_PORT"))
    parser.add_argument("--before", type=Path, default=None, help="an older sb3_fog checkout to time as a third side")
    parser.add_argument("--widths", type=int, nargs="+", default=[256, 1024])
    parser.add_argument("--pairs", type=int, default=2)
    parser.add_argument("--epochs", type=int, nargs="+", default=[30, 16], help="epochs per run, one per width")
    parser.add_argument("--skip", type=int, default=10, help="first timed epoch (training starts at epoch 6-7)")
    parser.add_argument("--n-envs", type=int, default=8)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--work", type=Path, default=Path("official_comparison_runs"))
    parser.add_argument("--bf16", action="store_true", help="also time sb3_fog with bf16 matmuls (a side of its own)")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    if len(args.epochs) != len(args.widths):
        parser.error("give one --epochs value per width")
    args.work.mkdir(parents=True, exist_ok=True)
    not_ready = official_ready(args.official)
    if not_ready:
        print(f"official side skipped: {not_ready}")
    sides = ["sb3_fog"] + (["official"] if not not_ready else []) + (["sb3_fog_before"] if args.before else [])
    sides += ["sb3_fog_bf16"] if args.bf16 else []
    order = [side for side in ("official", "sb3_fog", "sb3_fog_bf16", "sb3_fog_before") if side in sides]
    result: dict[str, Any] = {
        "cpu": cpu_model(), "cores": os.cpu_count(), "python": platform.python_version(),
        "official": "skipped: " + not_ready if not_ready else str(args.official),
        "before": str(args.before) if args.before else None, "n_envs_sb3_fog": args.n_envs, "bf16_side": args.bf16,
        "schedule": "8 x 200 steps, then 50 gradient steps of batch 256; training from 10,000 transitions",
        "skip_epochs": args.skip, "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "widths": {},
    }
    for width, epochs in zip(args.widths, args.epochs):
        runs: dict[str, list[dict[str, Any]]] = {side: [] for side in order}
        for pair in range(args.pairs):
            for side in order:
                out = args.work / f"{side}_w{width}_{pair}.jsonl"
                print(f"{time.strftime('%H:%M:%S')} {side} width {width} round {pair + 1} (load {os.getloadavg()[0]:.2f})", flush=True)
                if side == "official":
                    epochs_log = run_official(args.official, width, epochs + 1, args.seed, out)
                else:
                    code = args.before if side == "sb3_fog_before" else None
                    epochs_log = run_sb3_fog(width, epochs, args.seed, args.n_envs, out, code, bf16=side == "sb3_fog_bf16")
                runs[side].append(summarise(epochs_log, args.skip))
        entry: dict[str, Any] = {"runs": runs}
        mean_rate = {side: statistics.fmean(run["env_steps_per_s"] for run in runs[side]) for side in order}
        entry["env_steps_per_s"] = mean_rate
        for side in order:
            if side != "sb3_fog":
                ratios = [b["env_steps_per_s"] / a["env_steps_per_s"] for a, b in zip(runs[side], runs["sb3_fog"])]
                entry[f"sb3_fog_over_{side}"] = {"per_round": ratios, "range": [min(ratios), max(ratios)]}
        if "sb3_fog_bf16" in runs and "official" in runs:
            ratios = [b["env_steps_per_s"] / a["env_steps_per_s"] for a, b in zip(runs["official"], runs["sb3_fog_bf16"])]
            entry["sb3_fog_bf16_over_official"] = {"per_round": ratios, "range": [min(ratios), max(ratios)]}
        result["widths"][str(width)] = entry
        print(json.dumps({width: {k: v for k, v in entry.items() if k != "runs"}}, indent=1), flush=True)
    result["finished"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
