"""Learning check on the point env: METRA's coverage vs a random policy, and FoG's "stay north".

For each seed, trains METRA and FoG (score: 1 if y > 0 else 0) with METRA's schedule on
``sb3_fog/PointNav-v0`` and evaluates 48 deterministic skills of each, and of uniform random actions.
Writes ``benchmarks/results/learning_point.json`` and prints a markdown table (mean +- std over seeds).

    python benchmarks/learning_point.py --seeds 0 1 2 --timesteps 40000
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch as th
from common import cpu_model, machine, write_json

from sb3_fog.applications.demo import METHODS, train_point

RESULTS = Path(__file__).parent / "results" / "learning_point.json"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--timesteps", type=int, default=40_000)
    parser.add_argument("--net-width", type=int, default=256)
    args = parser.parse_args()
    th.set_num_threads(1)
    rows = []
    for seed in args.seeds:
        for method in METHODS:
            run = train_point(method, seed, args.timesteps, net_width=args.net_width)
            row = {"method": method, "seed": seed, "seconds": run.seconds, **run.evaluation.metrics()}
            rows.append(row)
            print(json.dumps(row), flush=True)
    summary = {}
    for method in METHODS:
        picked = [r for r in rows if r["method"] == method]
        summary[method] = {
            key: (float(np.mean([r[key] for r in picked])), float(np.std([r[key] for r in picked])))
            for key in ("state_coverage", "region_share", "seconds")
        }
    write_json(
        RESULTS,
        {
            "command": f"python benchmarks/learning_point.py --seeds {' '.join(map(str, args.seeds))} "
            f"--timesteps {args.timesteps} --net-width {args.net_width}",
            "machine": f"{cpu_model()}, torch threads 1",
            "host": machine(1),
            "date": time.strftime("%Y-%m-%d"),
            "runs": rows,
            "summary": summary,
        },
    )
    print("\n| method | state coverage (cells) | share of coverage in the north | train time (s) |")
    print("|---|---|---|---|")
    for method, stats in summary.items():
        cov, north, sec = stats["state_coverage"], stats["region_share"], stats["seconds"]
        print(f"| {method} | {cov[0]:.0f} +- {cov[1]:.0f} | {north[0]:.1%} +- {north[1]:.1%} | {sec[0]:.0f} |")


if __name__ == "__main__":
    main()
