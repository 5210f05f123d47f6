"""Hashes of every saved network and optimiser after a tiny run of each method and both stock-SAC paths.

A refactoring that must not change training runs this before and after (two checkouts: put the other
on ``PYTHONPATH``) and compares the lines: one JSON line per entry, ``{"entry", "hash", ...}``. The
methods train through the experiment runner (``configs/tiny_point.yaml`` with the method set: point
env, 2 x 32 networks, 3 epochs; DoDont on HalfCheetah frames with a seeded untrained instruction
network), so the config layer, the builders and SB3's save are in the hash too; the stock paths are
the README's two blocks (SAC on one ``FoGWrapper`` env training its own phi, and SAC on two envs with
``PhiTrainingCallback``). Fused Adam is off (``fused: False``), which rounds alike on every checkout.
DADS and CSF came after ``results/method_hashes_before_redesign.jsonl`` (9212b3c) was taken: their
lines have no counterpart there.

    python benchmarks/method_hashes.py > before.jsonl      # then, after the change:
    python benchmarks/method_hashes.py | diff before.jsonl -
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import os
import tempfile
import zipfile
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import torch as th  # noqa: E402

import sb3_fog  # noqa: E402

REPOSITORY = Path(__file__).resolve().parent.parent
CONFIG_METHODS = ("fog", "metra", "metra_plus", "lsd", "guided_lsd", "diayn", "guided_diayn", "dodont", "fr_sac",
                  "dads", "guided_dads", "csf", "guided_csf")


def tensors_digest(tensors: dict[str, Any]) -> str:
    """sha256 over every tensor of a nested dict (sorted keys), its first 16 hex digits."""
    digest = hashlib.sha256()

    def visit(prefix: str, value: Any) -> None:
        if isinstance(value, th.Tensor):
            digest.update(prefix.encode())
            digest.update(value.detach().cpu().contiguous().numpy().tobytes())
        elif isinstance(value, dict):
            for key in sorted(value, key=str):
                visit(f"{prefix}/{key}", value[key])
        elif isinstance(value, (list, tuple)):
            for index, item in enumerate(value):
                visit(f"{prefix}/{index}", item)
        elif isinstance(value, (int, float, bool)):
            digest.update(f"{prefix}={value!r}".encode())

    visit("", tensors)
    return digest.hexdigest()[:16]


def saved_model_digest(path: Path) -> tuple[str, list[str]]:
    """The digest of every ``.pth`` in an SB3 zip (networks, optimisers, phi, lambda), and their names."""
    parts: dict[str, Any] = {}
    with zipfile.ZipFile(path) as archive:
        for name in sorted(archive.namelist()):
            if name.endswith(".pth"):
                parts[name] = th.load(io.BytesIO(archive.read(name)), map_location="cpu", weights_only=False)
    return tensors_digest(parts), sorted(parts)


def config_entry(method: str, folder: Path) -> dict[str, Any]:
    from sb3_fog.experiments.loading import load_config
    from sb3_fog.experiments.runner import train

    overrides = [f"method={method}", "algo_kwargs.policy_kwargs={net_arch: [32, 32], optimizer_kwargs: {fused: false}}"]
    if method == "fr_sac":  # no phi: the same networks and schedule without phi_net_arch
        overrides.append("algo_kwargs={learning_starts: 200, batch_size: 32, gradient_steps: 5, buffer_size: 5000, "
                         "policy_kwargs: {net_arch: [32, 32], optimizer_kwargs: {fused: false}}, device: cpu}")
    if method == "metra_plus":  # a hand-written score in [0, 1] of the point env
        overrides.append("score={name: point_north, kwargs: {alpha: 0.2}}")
    if method == "dodont":
        from sb3_fog.dodont import InstructionNetwork, save_instruction_network

        th.manual_seed(0)
        path = save_instruction_network(InstructionNetwork((64, 64), hidden=8), folder / "instruction.pt", source="seeded, untrained")
        overrides += [
            "env.id=sb3_fog/HalfCheetahFrames-v0", "env.skill_dim=4", "env.score_key=frames",
            "env.state_normalization=preset", "env.kwargs={max_episode_steps: 50}", "eval.region=null",
            "eval.n_skills=2", f"score={{name: dodont_instruction, kwargs: {{path: {path}}}}}", "epochs=2",
            "algo_kwargs.learning_starts=100",
        ]
    config = load_config(REPOSITORY / "configs" / "tiny_point.yaml", overrides=overrides)
    train(config, folder / "run")
    digest, parts = saved_model_digest(folder / "run" / "model.zip")
    return {"entry": method, "hash": digest, "parts": parts}


def stock_single_entry() -> dict[str, Any]:
    from stable_baselines3 import SAC

    from sb3_fog import FoGWrapper
    from sb3_fog.scores import point_north

    th.manual_seed(0)  # the env's phi is made before SAC seeds torch
    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=point_north(alpha=0.0),
                     phi_learning_starts=200, phi_net_arch=(32, 32), seed=0)
    env.reset(seed=0)
    model = SAC("MlpPolicy", env, learning_starts=200, seed=0, policy_kwargs={"net_arch": [32, 32]}, device="cpu")
    model.learn(800)
    phi = env.get_wrapper_attr("phi")
    parts = {"policy": model.policy.state_dict(), "phi": phi.state_dict(), "phi_optimizer": phi.optimizer.state_dict()}
    return {"entry": "stock_sac_one_env", "hash": tensors_digest(parts), "parts": sorted(parts)}


def stock_callback_entry(folder: Path) -> dict[str, Any]:
    from stable_baselines3 import SAC
    from stable_baselines3.common.env_util import make_vec_env

    from sb3_fog import FoGWrapper, PhiTrainingCallback
    from sb3_fog.scores import point_north

    def make_env() -> gym.Env:
        return FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=point_north(alpha=0.0),
                          phi_learning_starts=200, phi_net_arch=(32, 32))

    th.manual_seed(0)  # the envs' phis are made before SAC seeds torch
    env = make_vec_env(make_env, n_envs=2, seed=0)
    model = SAC("MlpPolicy", env, learning_starts=200, seed=0, policy_kwargs={"net_arch": [32, 32]}, device="cpu")
    model.learn(800, callback=PhiTrainingCallback(seed=0))
    model.save(folder / "stock")
    digest, parts = saved_model_digest(folder / "stock.zip")
    phi = SAC.load(folder / "stock.zip", device="cpu").phi  # saved with the model's data, not as a .pth
    phi_parts = {"phi": phi.state_dict(), "phi_optimizer": phi.optimizer.state_dict()}
    return {"entry": "stock_sac_phi_callback", "hash": f"{digest}-{tensors_digest(phi_parts)}", "parts": [*parts, "phi (data)"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--only", nargs="*", help="entries to run (default: all)")
    args = parser.parse_args()
    th.set_num_threads(1)
    entries = [*CONFIG_METHODS, "stock_sac_one_env", "stock_sac_phi_callback"]
    for entry in args.only or entries:
        with tempfile.TemporaryDirectory() as scratch:
            folder = Path(scratch)
            if entry == "stock_sac_one_env":
                line = stock_single_entry()
            elif entry == "stock_sac_phi_callback":
                line = stock_callback_entry(folder)
            else:
                line = config_entry(entry, folder)
        print(json.dumps(line), flush=True)
    print(json.dumps({"entry": "code", "path": sb3_fog.__file__}), flush=True)


if __name__ == "__main__":
    main()
