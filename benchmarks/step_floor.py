"""The matmul floor of one METRA gradient step, measured beside the real step on the same host.

The floor is what the step's matrix products alone cost: one real ``METRA.train(1)`` is run under a
``TorchDispatchMode`` that records every matrix product the step makes, forward and backward (phi
on s and s', the relabelled reward, the actor and the target critics on s', both critics forward and
backward, the actor through the frozen critics), with its shapes and memory layout. Those products
are then replayed as bare ``torch`` calls on tensors of the same shapes and strides, in a loop: no
autograd, no optimiser, no elementwise op, no Python around them. The real step is
``model.train(gradient_steps)`` / ``gradient_steps`` on a buffer filled by the model's own policy,
timed in rounds interleaved with the floor, so that the host's drift hits both alike.

METRA on HalfCheetah as ``common.build_timing_model`` makes it (8 envs, 16-D skills, preset
normalisation, ``--width`` x 2 for actor, critics and phi, batch 256), one torch thread. Writes
``benchmarks/results/step_floor_w<width>.json``: the products (count, GFLOP per step), the floor and
the step in ms (each round and the medians), step / floor, and the host (``lscpu`` model line, load).

    python benchmarks/step_floor.py --width 256 --rounds 7 --steps 50
"""

from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch as th
from common import RESULTS, build_timing_model, cpu_model, write_json
from torch.utils._python_dispatch import TorchDispatchMode

ops = th.ops.aten
#: The matrix products of a step (``linear`` and ``matmul`` reach the dispatcher as ``addmm`` / ``mm`` / ``bmm``).
PRODUCTS = {ops.mm.default, ops.addmm.default, ops.bmm.default, ops.baddbmm.default}


@dataclass(frozen=True)
class Product:
    """One recorded matrix product: the op and each tensor argument's shape and strides."""

    op: Any
    shapes: tuple[tuple[int, ...], ...]
    strides: tuple[tuple[int, ...], ...]

    @property
    def flops(self) -> float:
        """Multiply-adds times 2 of ``(..., m, k) @ (..., k, n)``: the last two tensors are the factors."""
        left, right = self.shapes[-2], self.shapes[-1]
        batch = int(np.prod(left[:-2])) if len(left) > 2 else 1
        return 2.0 * batch * left[-2] * left[-1] * right[-1]

    def tensors(self) -> list[th.Tensor]:
        """Random tensors of the recorded shapes and layouts (a transposed factor stays transposed)."""
        made = []
        for shape, stride in zip(self.shapes, self.strides):
            if len(shape) == 2 and stride[0] == 1 and shape[1] > 1 and stride[1] >= shape[0]:
                made.append(th.randn(shape[1], shape[0]).t())  # column-major: a transposed weight
            else:
                made.append(th.randn(*shape))
        return made


class ProductRecorder(TorchDispatchMode):
    """Records every matrix product dispatched while it is active."""

    def __init__(self) -> None:
        super().__init__()
        self.products: list[Product] = []

    def __torch_dispatch__(self, func: Any, types: Any, args: tuple = (), kwargs: dict | None = None) -> Any:
        if func in PRODUCTS:
            tensors = [a for a in args if isinstance(a, th.Tensor)]
            self.products.append(Product(func, tuple(tuple(t.shape) for t in tensors), tuple(t.stride() for t in tensors)))
        return func(*args, **(kwargs or {}))


def replay(products: list[Product], repeats: int) -> float:
    """Seconds per step of the recorded products alone, as bare calls on preallocated tensors."""
    calls = [(product.op, product.tensors()) for product in products]
    with th.no_grad():
        for op, tensors in calls:  # warm-up: first calls allocate
            op(*tensors)
        start = time.perf_counter()
        for _ in range(repeats):
            for op, tensors in calls:
                op(*tensors)
    return (time.perf_counter() - start) / repeats


def real_step(model: Any, steps: int) -> float:
    """Seconds per gradient step of ``model.train``."""
    start = time.perf_counter()
    model.train(steps, batch_size=256)
    return (time.perf_counter() - start) / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--width", type=int, default=256)
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--steps", type=int, default=50, help="gradient steps per timed round of the real step")
    args = parser.parse_args()
    th.set_num_threads(1)
    th.manual_seed(0)
    model = build_timing_model("metra", args.width, n_envs=8, seed=0, learning_starts=1600)
    model.learn(3200)  # the warm-up epoch and one training epoch: the buffer holds the policy's transitions
    recorder = ProductRecorder()
    with recorder:
        model.train(1, batch_size=256)
    products = recorder.products
    load_before = os.getloadavg()
    floors, steps = [], []
    real_step(model, 5)  # warm-up
    for _ in range(args.rounds):
        floors.append(replay(products, args.steps))
        steps.append(real_step(model, args.steps))
    floor, step = float(np.median(floors)), float(np.median(steps))
    gflop = sum(p.flops for p in products) / 1e9
    report = {
        "command": f"python benchmarks/step_floor.py --width {args.width} --rounds {args.rounds} --steps {args.steps}",
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "torch": th.__version__,
        "torch_threads": th.get_num_threads(),
        "load_average_1_5_15_before": list(load_before),
        "load_average_1_5_15_after": list(os.getloadavg()),
        "date": time.strftime("%Y-%m-%d"),
        "width": args.width,
        "batch_size": 256,
        "products_per_step": len(products),
        "products_by_op": {str(op): sum(p.op == op for p in products) for op in {p.op for p in products}},
        "gflop_per_step": gflop,
        "floor_ms": floor * 1e3,
        "step_ms": step * 1e3,
        "step_over_floor": step / floor,
        "floor_gflop_per_s": gflop / floor,
        "floor_ms_per_round": [f * 1e3 for f in floors],
        "step_ms_per_round": [s * 1e3 for s in steps],
    }
    write_json(RESULTS / f"step_floor_w{args.width}.json", report)
    print(json.dumps({k: report[k] for k in ("cpu", "products_per_step", "gflop_per_step", "floor_ms", "step_ms", "step_over_floor")}))


if __name__ == "__main__":
    main()
