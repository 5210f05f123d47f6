"""Candidate speed-ups of a 2 x 256 METRA gradient step, each timed beside the code it would replace.

Three measurements, one torch thread, batch 256, each pair timed in the same process one after the
other (and repeated, so that the host's drift shows):

1. ``torch.compile`` (inductor, ``--compile-mode``) of METRA's actor MLP (22 -> 256 -> 256, tanh) and of one
   critic MLP (28 -> 256 -> 256 -> 1, ReLU), forward + backward, against eager;
2. the twin critics as one batched network (``baddbmm`` over stacked weights) against two ``nn.Sequential``;
3. ``tanh`` of a 256 x 256 batch against ``2 sigmoid(2x) - 1`` (:class:`sb3_fog.networks.FastTanh`'s forward),
   with their largest difference.

Writes ``benchmarks/results/step_candidates.json`` (ms or us per call, the CPU's ``lscpu`` model line).

    python benchmarks/step_candidates.py --rounds 3
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import torch as th
from machine import cpu_model
from torch import nn

RESULTS = Path(__file__).parent / "results" / "step_candidates.json"
BATCH = 256


def per_call(function: Callable[[], object], calls: int) -> float:
    """Seconds per call after a warm-up."""
    for _ in range(30):
        function()
    start = time.perf_counter()
    for _ in range(calls):
        function()
    return (time.perf_counter() - start) / calls


def actor_mlp() -> nn.Sequential:
    return nn.Sequential(nn.Linear(22, 256), nn.Tanh(), nn.Linear(256, 256), nn.Tanh())


def critic_mlp() -> nn.Sequential:
    return nn.Sequential(nn.Linear(28, 256), nn.ReLU(), nn.Linear(256, 256), nn.ReLU(), nn.Linear(256, 1))


def _backward(net: Callable[[th.Tensor], th.Tensor], inputs: th.Tensor) -> Callable[[], None]:
    return lambda: net(inputs).sum().backward()


def compiled_against_eager(mode: str, calls: int) -> dict[str, dict[str, float]]:
    """ms per forward + backward of each MLP, eager before and after its compiled twin, and the compile time."""
    out = {}
    for name, make, width in (("actor", actor_mlp, 22), ("critic", critic_mlp, 28)):
        net, inputs = make(), th.randn(BATCH, width)
        compiled = th.compile(net, mode=mode)
        started = time.perf_counter()
        compiled(inputs).sum().backward()
        compile_s = time.perf_counter() - started
        eager_before = per_call(_backward(net, inputs), calls)
        compiled_ms = per_call(_backward(compiled, inputs), calls)
        eager_after = per_call(_backward(net, inputs), calls)
        out[name] = {"eager_ms": [eager_before * 1e3, eager_after * 1e3], "compiled_ms": compiled_ms * 1e3,
                     "compile_s": compile_s}  # fmt: skip
    return out


def batched_twin_critics(calls: int) -> dict[str, float]:
    """ms per forward + backward of two critics as two ``nn.Sequential`` and as one ``baddbmm`` network."""
    nets = [critic_mlp() for _ in range(2)]
    inputs = th.randn(BATCH, 28)
    weights = [th.stack([net[i].weight.detach().t().contiguous() for net in nets]).requires_grad_() for i in (0, 2, 4)]
    biases = [th.stack([net[i].bias.detach() for net in nets]).unsqueeze(1).requires_grad_() for i in (0, 2, 4)]

    def separate() -> None:
        sum(net(inputs).sum() for net in nets).backward()  # type: ignore[union-attr]

    def batched() -> None:
        hidden = inputs.unsqueeze(0).expand(2, BATCH, 28)
        hidden = th.relu(th.baddbmm(biases[0], hidden, weights[0]))
        hidden = th.relu(th.baddbmm(biases[1], hidden, weights[1]))
        th.baddbmm(biases[2], hidden, weights[2]).sum().backward()

    return {"separate_ms": per_call(separate, calls) * 1e3, "batched_ms": per_call(batched, calls) * 1e3}


def sigmoid_tanh(calls: int) -> dict[str, float]:
    """us per call of tanh and of 2 sigmoid(2x) - 1 on a 256 x 256 batch, and their largest difference."""
    x = th.randn(BATCH, 256)
    return {
        "tanh_us": per_call(lambda: th.tanh(x), calls) * 1e6,
        "sigmoid_form_us": per_call(lambda: th.sigmoid(2 * x).mul_(2).sub_(1), calls) * 1e6,
        "max_difference": float((th.tanh(x) - (th.sigmoid(2 * x) * 2 - 1)).abs().max()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--calls", type=int, default=300)
    parser.add_argument("--compile-mode", default="default", help="torch.compile mode, e.g. max-autotune-no-cudagraphs")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    th.set_num_threads(1)
    warnings.simplefilter("ignore")
    load_before = os.getloadavg()
    report = {
        "command": f"python benchmarks/step_candidates.py --rounds {args.rounds} --calls {args.calls} --compile-mode {args.compile_mode}",
        "cpu": cpu_model(), "torch": th.__version__, "torch_threads": 1, "date": time.strftime("%Y-%m-%d"),
        "compile": compiled_against_eager(args.compile_mode, args.calls),
        "twin_critics": [batched_twin_critics(args.calls) for _ in range(args.rounds)],
        "tanh": [sigmoid_tanh(args.calls * 3) for _ in range(args.rounds)],
        "load_average_1_5_15_before": list(load_before), "load_average_1_5_15_after": list(os.getloadavg()),
    }  # fmt: skip
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
