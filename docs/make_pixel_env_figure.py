"""Make ``docs/pixel_envs.png``: what each pixel env sees as its body moves across the floor.

One row per env: a top-down map of the floor's colours with the positions marked, then the 64x64
frame (the newest of the stacked observation) at each position. The body is moved there with
``set_state`` and takes a few random steps, so each frame is a real observation.

    MUJOCO_GL=egl python docs/make_pixel_env_figure.py
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco

from pathlib import Path  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import torch as th  # noqa: E402

from sb3_fog.envs.pixel import (  # noqa: E402
    PixelCheetahEnv,
    PixelHumanoidEnv,
    PixelMujocoEnv,
    PixelPuppetEnv,
    PixelQuadrupedEnv,
)

OUTPUT = Path(__file__).parent / "pixel_envs.png"
#: (env class, positions (x, y) to show, title).
ROWS: list[tuple[type[PixelMujocoEnv], list[tuple[float, float]], str]] = [
    (PixelCheetahEnv, [(-40, 0), (-15, 0), (0, 0), (15, 0), (40, 0)], "PixelCheetah-v0"),
    (PixelQuadrupedEnv, [(-35, -35), (35, -35), (0, 0), (-35, 35), (35, 35)], "PixelQuadruped-v0"),
    (PixelHumanoidEnv, [(-15, -15), (15, -15), (0, 0), (-15, 15), (15, 15)], "PixelHumanoid-v0"),
    (PixelPuppetEnv, [(-15, -15), (15, -15), (0, 0), (-15, 15), (15, 15)], "PixelPuppet-v0"),
]


def observe_at(env: PixelMujocoEnv, x: float, y: float, rng: np.random.Generator, steps: int = 3) -> np.ndarray:
    """The newest frame of the observation after moving the body to (x, y) and a few random steps."""
    env.reset(seed=int(rng.integers(1 << 16)))
    qpos = env.data.qpos.copy()
    qpos[0] = x
    if not isinstance(env, PixelCheetahEnv):
        qpos[1] = y
    env.set_state(qpos, env.data.qvel)
    for _ in range(steps):
        obs, *_ = env.step(rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32))
    return obs[..., -3:]


def floor_map(env: PixelMujocoEnv, extent: float) -> np.ndarray:
    """The floor's colours seen from above over [-extent, extent]^2 (north up)."""
    axis = np.linspace(-extent, extent, 200)
    return env.floor.colour_at(axis[None, :], axis[::-1, None])


def main() -> None:
    th.set_num_threads(1)
    rng = np.random.default_rng(0)
    n_columns = 1 + max(len(positions) for _, positions, _ in ROWS)
    figure, axes = plt.subplots(len(ROWS), n_columns, figsize=(1.9 * n_columns, 2.35 * len(ROWS)))
    for row, (env_class, positions, title) in enumerate(ROWS):
        env = env_class()
        extent = 1.2 * env.floor.span
        ax = axes[row, 0]
        ax.imshow(floor_map(env, extent), extent=(-extent, extent, -extent, extent))
        ax.scatter(*np.array(positions).T, s=18, c="white", edgecolors="black", linewidths=0.6)
        ax.set_title(f"{title}\nfloor from above", fontsize=8)
        ax.tick_params(labelsize=6)
        if isinstance(env, PixelCheetahEnv):
            ax.set_ylabel("(y unused)", fontsize=6)
        for column, (x, y) in enumerate(positions, start=1):
            ax = axes[row, column]
            ax.imshow(observe_at(env, x, y, rng), interpolation="nearest")
            ax.set_title(f"x={x:+.0f}" + ("" if isinstance(env, PixelCheetahEnv) else f", y={y:+.0f}"), fontsize=8)
            ax.set_xticks([])
            ax.set_yticks([])
        env.close()
    figure.suptitle("Pixel envs: 64x64 frames from the tracking camera; the floor colour shows the position", fontsize=9)
    figure.tight_layout()
    figure.savefig(OUTPUT, dpi=110)
    print(f"written to {OUTPUT}")


if __name__ == "__main__":
    main()
