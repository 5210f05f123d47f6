"""One-shot GPU check: pixel METRA and pixel FoG epochs (CLIP at N = 2, 1, 10), state METRA, peak memory.

Measured, in this order (the most important first), each written to the JSON as soon as it is done:

1. ``metra_pixel``: pixel METRA on ``sb3_fog/PixelCheetah-v0`` at METRA's pixel schedule: 8 envs
   (a DummyVecEnv of ``FoGWrapper(gym.make(env_id), skill_dim=4)``) collect 8 trajectories x 200
   steps with the policy, then 200 gradient steps of batch 256 (METRA's CNN in the actor, each Q and
   phi; 2 x 1024 heads). Collection and 50 gradient steps are timed separately (after a warm-up
   collection step and 3 warm-up gradient steps); the epoch is extrapolated as collection + 200 x
   (seconds per gradient step). The buffer holds only what the check collects, in GPU memory on
   CUDA; the CNNs run under bf16 autocast (``METRA(bf16_cnns=True)``; ``--cnn-precision fp32`` for
   float32, which is also what a CPU without bf16 instructions gets).
2. ``fog_pixel_N2``, ``fog_pixel_N1``, ``fog_pixel_N10``: the same with FoG, scored by CLIP ViT-L-14
   with RANDOM weights (they time as the real ones), bf16, on every N-th frame of every env,
   batched across the 8 envs by ``VecStateScoring``. One FoG model serves all strides (the stride is
   switched between collections); its gradient steps are timed once. ``fog_over_metra`` is the FoG
   epoch over the METRA epoch.
3. ``metra_state``: state METRA at 2 x 1024 on ``sb3_fog/HalfCheetah-v0`` (8 envs, 16-D skills, preset
   state normalisation; epochs of 8 x 200 steps + 50 gradient steps of batch 256, training from the
   first epoch on): a warm-up epoch, then 3 timed epochs: seconds per epoch and milliseconds per
   gradient step.

Every section records its peak GPU memory (``torch.cuda.max_memory_allocated``; null on a CPU). The
JSON also holds the device (the GPU's name, or the CPU model line of ``lscpu``), torch's version and
the wall time of the whole check. The check stops itself within ``--budget-s`` (counted from the
start of the process): a section that does not fit (by an estimate from those measured before it)
is skipped, one that runs past the budget is interrupted, and both are listed under ``skipped`` with
the reason, as are sections that fail (e.g. no headless rendering for the pixel ones). ``--tiny``
runs the same code paths in seconds on a CPU (2 envs x 10 steps, 2 gradient steps of batch 16, 2 x 32
networks, a tiny random open_clip model; state METRA at 2 x 32 for one short epoch): numbers to check
the plumbing, not to compare.

On a GPU machine, in one shot (8 minutes by default, so it fits a 600 s limit with start-up to spare)::

    bash benchmarks/gpu_check.sh                      # -> benchmarks/results/gpu_check.json
    bash benchmarks/gpu_check.sh --budget-s 300 --out /tmp/gpu_check.json

(run it under the machine's 600 s limit as it is: the JSON is rewritten after every section, so a run
killed from outside still leaves what it measured).

Compare with: the paper's pixel FoG takes ~1.5x METRA's epoch; the target here is FoG at N = 2 within
1.2x METRA (``ratios["2"] <= 1.2``); and the paper's 2,000 pixel epochs should fit in 6 hours on one
H100, i.e. <= 10.8 s per pixel epoch (``sections.fog_pixel_N2.epoch_s``). The summary printed at the
end checks both (``targets`` in the JSON). On a CPU, the tiny setting::

    bash benchmarks/gpu_check.sh --tiny --out /tmp/gpu_check.json
"""

from __future__ import annotations

import time

_START = time.perf_counter()  # the check's wall time and budget count from here, imports included

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import gc  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
import platform  # noqa: E402
import shlex  # noqa: E402
import signal  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402
from types import FrameType  # noqa: E402
from typing import Any  # noqa: E402

os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import torch as th  # noqa: E402
from common import cpu_model  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

from sb3_fog import METRA, FoG, FoGWrapper  # noqa: E402
from sb3_fog.envs import HALFCHEETAH_ID  # noqa: E402
from sb3_fog.envs.pixel import PIXEL_CHEETAH_ID  # noqa: E402
from sb3_fog.envs.rendering import backend_available  # noqa: E402
from sb3_fog.metra.policies import cpu_has_bf16  # noqa: E402
from sb3_fog.scores import CLIPScore, Score  # noqa: E402
from sb3_fog.wrappers import VecStateScoring  # noqa: E402

RESULTS = Path(__file__).parent / "results" / "gpu_check.json"
INTENTION = ("The simulated two-leg robot stands normally", "The simulated two-leg robot flips over")
#: the paper's 2,000 pixel epochs in 6 hours on one H100
TARGET_EPOCH_S = 6 * 3600 / 2000
TARGET_RATIO_N2 = 1.2
PAPER_RATIO = 1.5
#: a random open_clip model small enough for a CPU (registered under this name by ``tiny_clip_name``)
TINY_CLIP = {
    "embed_dim": 32,
    "vision_cfg": {"image_size": 32, "layers": 2, "width": 64, "patch_size": 8},
    "text_cfg": {"context_length": 16, "vocab_size": 49408, "width": 64, "heads": 2, "layers": 2},
}
TINY_CLIP_NAME = "gpu-check-tiny-clip"


@dataclasses.dataclass(frozen=True)
class Setting:
    """The sizes of one check: METRA's pixel and state schedules, or the tiny CPU one."""

    n_envs: int = 8  # pixel envs stepped together
    steps: int = 200  # collection steps per env in one epoch (8 trajectories x 200 steps)
    epoch_grad_steps: int = 200  # gradient steps in one pixel epoch (METRA's pixel schedule)
    batch_size: int = 256
    timed_grad_steps: int = 50  # gradient steps timed, after the warm-up ones
    warmup_grad_steps: int = 3
    width: int = 1024  # hidden widths of actor, Qs and phi (after the CNN)
    clip_model: str = "ViT-L-14"
    state_width: int = 1024
    state_n_envs: int = 8
    state_steps: int = 200
    state_grad_steps: int = 50  # METRA's state schedule
    state_epochs: int = 3  # timed, after one warm-up epoch


FULL = Setting()
TINY = Setting(n_envs=2, steps=10, epoch_grad_steps=2, batch_size=16, timed_grad_steps=2, warmup_grad_steps=1, width=32,
               clip_model=TINY_CLIP_NAME, state_width=32, state_n_envs=2, state_steps=10, state_grad_steps=2, state_epochs=1)


class Stop(BaseException):
    """The budget ran out or the process was told to stop (a BaseException: SB3's ``except Exception`` lets it pass)."""


def elapsed() -> float:
    return time.perf_counter() - _START


def sync(device: th.device) -> None:
    if device.type == "cuda":
        th.cuda.synchronize(device)


def timed(device: th.device, function: Callable[..., Any], *args: Any, **kwargs: Any) -> float:
    """Seconds ``function(*args, **kwargs)`` takes, the device's queued work included."""
    sync(device)
    start = time.perf_counter()
    function(*args, **kwargs)
    sync(device)
    return time.perf_counter() - start


def peak_memory(device: th.device) -> dict[str, Any]:
    if device.type != "cuda":
        return {"peak_gpu_memory_bytes": None, "peak_gpu_memory_gib": None}
    peak = th.cuda.max_memory_allocated(device)
    return {"peak_gpu_memory_bytes": peak, "peak_gpu_memory_gib": round(peak / 2**30, 3)}


def free_memory(device: th.device) -> None:
    gc.collect()
    if device.type == "cuda":
        th.cuda.empty_cache()



def describe_device(device: th.device, threads: int) -> dict[str, Any]:
    description: dict[str, Any] = {
        "type": device.type,
        "name": th.cuda.get_device_name(device) if device.type == "cuda" else cpu_model(),
        "cpu": cpu_model(),
        "cpu_count": os.cpu_count(),
        "torch": th.__version__,
        "cuda": th.version.cuda,
        "torch_threads": threads,
        "mujoco_gl": os.environ.get("MUJOCO_GL"),
        "tf32_matmul": bool(th.backends.cuda.matmul.allow_tf32),
        "python": platform.python_version(),
    }
    if device.type == "cuda":
        properties = th.cuda.get_device_properties(device)
        description["gpu_memory_gib"] = round(properties.total_memory / 2**30, 1)
    return description


def tiny_clip_name() -> str:
    """Register :data:`TINY_CLIP` with open_clip (a config file in a temporary folder) and return its name."""
    import open_clip

    folder = Path(tempfile.mkdtemp(prefix="gpu-check-clip-"))
    config = folder / f"{TINY_CLIP_NAME}.json"
    config.write_text(json.dumps(TINY_CLIP))
    open_clip.add_model_config(config)
    return TINY_CLIP_NAME


class TimedScore(Score):
    """A score that counts the frames it scores and the seconds it takes (the CLIP share of a collection)."""

    def __init__(self, score: Score) -> None:
        self.inner, self.name = score, score.name
        self.frames, self.calls, self.seconds = 0, 0, 0.0

    def score_batch(self, states: np.ndarray) -> np.ndarray:
        start = time.perf_counter()
        scores = self.inner.score_batch(states)  # returns numpy: the device has finished
        self.seconds += time.perf_counter() - start
        self.frames += len(states)
        self.calls += 1
        return scores

    def reset_counts(self) -> None:
        self.frames, self.calls, self.seconds = 0, 0, 0.0


def pixel_model(algorithm: type[FoG], setting: Setting, device: th.device, score: Score | None = None,
                every: int = 1, epochs: int = 1, bf16_cnns: bool = False) -> tuple[FoG, VecStateScoring | None]:
    """A pixel METRA/FoG whose ``learn`` only collects (gradient_steps=0): ``train`` is timed apart.
    Its replay buffer keeps the frames in GPU memory on CUDA (the buffer's ``"auto"``)."""

    def make() -> FoGWrapper:
        return FoGWrapper(gym.make(PIXEL_CHEETAH_ID), skill_dim=4, train_phi=False)

    venv: Any = DummyVecEnv([make] * setting.n_envs)
    scoring = None
    if score is not None:
        venv = scoring = VecStateScoring(venv, score, score_every=every)
    # Room for the warm-up steps and every timed collection; SB3 counts train_freq per env.
    buffer_size = setting.n_envs * (setting.steps * epochs + 16)
    model = algorithm(
        "MultiInputPolicy", venv, learning_starts=0, gradient_steps=0, train_freq=(1, "step"), buffer_size=buffer_size,
        batch_size=setting.batch_size, policy_kwargs={"net_arch": [setting.width, setting.width]},
        phi_net_arch=(setting.width, setting.width), device=device, seed=0, bf16_cnns=bf16_cnns,
    )
    return model, scoring


def collect(model: FoG, steps: int) -> None:
    model.learn(steps, reset_num_timesteps=False)


def grad_step_seconds(model: FoG, setting: Setting, device: th.device, timed_steps: int) -> float:
    timed(device, model.train, gradient_steps=setting.warmup_grad_steps, batch_size=setting.batch_size)
    seconds = timed(device, model.train, gradient_steps=timed_steps, batch_size=setting.batch_size)
    return seconds / timed_steps


def sample_seconds(model: FoG, setting: Setting, device: th.device, samples: int) -> float:
    """Seconds per minibatch drawn from the replay buffer (frames gathered in GPU memory on CUDA; on a CPU
    from host arrays)."""

    def draw() -> None:
        for _ in range(samples):
            model.replay_buffer.sample(setting.batch_size)

    return timed(device, draw) / samples


class Check:
    """Runs the sections in order within the budget and keeps the JSON file up to date."""

    def __init__(self, args: argparse.Namespace, setting: Setting, device: th.device, threads: int) -> None:
        self.args, self.setting, self.device = args, setting, device
        self.budget = float(args.budget_s)
        # a little left at the end for writing and shutting down
        self.deadline = self.budget - min(5.0, 0.05 * self.budget)
        self.timed_steps = args.grad_steps or setting.timed_grad_steps
        # bf16 CNNs where the hardware has bf16 (every GPU this check targets; CPUs with AVX512-BF16 / AMX)
        self.bf16_cnns = args.cnn_precision == "bf16" and (device.type == "cuda" or cpu_has_bf16())
        self.fog: dict[str, Any] = {}  # the FoG model shared by the strides, built by the first of them
        self.fog_error: str | None = None
        self.result: dict[str, Any] = {
            "check": "gpu_check",
            "command": "bash benchmarks/gpu_check.sh " + shlex.join(sys.argv[1:]),
            "date": time.strftime("%Y-%m-%d %H:%M:%S"),
            "tiny": bool(args.tiny),
            "budget_s": self.budget,
            "device": describe_device(device, threads),
            "setting": {**dataclasses.asdict(setting), "clip_model": args.clip_model or setting.clip_model,
                        "precision": args.precision, "cnn_precision": "bf16" if self.bf16_cnns else "fp32",
                        "strides": args.strides, "timed_grad_steps": self.timed_steps,
                        "env": PIXEL_CHEETAH_ID, "state_env": HALFCHEETAH_ID},
            "order": [],
            "sections": {},
            "ratios": {},
            "targets": {},
            "skipped": {},
            "wall_s": None,
            "finished": False,
        }
        self.sections: list[tuple[str, Callable[[], dict[str, Any]], Callable[[], float]]] = [
            ("metra_pixel", self.metra_pixel, lambda: 0.0)
        ]
        for every in args.strides:
            self.sections.append((f"fog_pixel_N{every}", self._fog_section(every), self._fog_estimate(every)))
        self.sections.append(("metra_state", self.metra_state, self._state_estimate))
        self.result["order"] = [name for name, _, _ in self.sections]
        self.pixel_problem = self._pixel_problem()

    # ----------------------------------------------------------------------------- bookkeeping
    def write(self) -> None:
        self.result["wall_s"] = elapsed()
        out = Path(self.args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        partial = out.with_name(out.name + ".partial")
        partial.write_text(json.dumps(self.result, indent=2) + "\n")
        os.replace(partial, out)

    def _pixel_problem(self) -> str | None:
        backend = os.environ.get("MUJOCO_GL", "")
        if backend in ("egl", "osmesa") and not backend_available(backend):
            return f"no headless rendering: MUJOCO_GL={backend} but its libraries are not installed"
        return None

    def _alarm(self, signum: int, frame: FrameType | None) -> None:
        raise Stop(f"interrupted: the {self.budget:.0f} s budget ran out")

    def _terminated(self, signum: int, frame: FrameType | None) -> None:
        raise Stop(f"interrupted: the process got signal {signal.Signals(signum).name}")

    def run(self) -> int:
        signal.signal(signal.SIGALRM, self._alarm)
        signal.signal(signal.SIGTERM, self._terminated)
        stopped: str | None = None
        self.write()
        for name, section, estimate in self.sections:
            if stopped is not None:
                self.result["skipped"][name] = f"not started: {stopped.removeprefix('interrupted: ')}"
                continue
            left = self.deadline - elapsed()
            needs = estimate()
            if needs >= left:
                self.result["skipped"][name] = (f"not started: needs ~{needs:.1f} s, {max(left, 0):.1f} s left of the "
                                                f"{self.budget:.0f} s budget")
                self.write()
                continue
            started = elapsed()
            if self.device.type == "cuda":
                th.cuda.reset_peak_memory_stats(self.device)
            try:
                signal.setitimer(signal.ITIMER_REAL, max(left, 1e-3))
                row = section()
                signal.setitimer(signal.ITIMER_REAL, 0)
                row.update(peak_memory(self.device))
                row.update(started_s=started, duration_s=elapsed() - started)
                self.result["sections"][name] = row
                self.summarise()
                print(json.dumps({"section": name, **row}), flush=True)
            except Stop as stop:
                signal.setitimer(signal.ITIMER_REAL, 0)
                stopped = str(stop)
                self.result["skipped"][name] = f"{stopped} after {elapsed() - started:.1f} s"
            except Exception as error:  # a failed section (no rendering, out of memory) must not lose the others
                signal.setitimer(signal.ITIMER_REAL, 0)
                self.result["skipped"][name] = f"failed: {type(error).__name__}: {error}"
                print(f"{name} failed: {type(error).__name__}: {error}", file=sys.stderr, flush=True)
                free_memory(self.device)
            self.write()
        self.result["finished"] = stopped is None
        self.write()
        return 0

    def summarise(self) -> None:
        """Ratios FoG / METRA and the targets, from the sections measured so far."""
        sections = self.result["sections"]
        metra = sections.get("metra_pixel")
        ratios, targets = {}, {}
        for every in self.args.strides:
            fog = sections.get(f"fog_pixel_N{every}")
            if metra is not None and fog is not None:
                ratios[str(every)] = fog["epoch_s"] / metra["epoch_s"]
                fog["fog_over_metra"] = ratios[str(every)]
                fog["collect_over_metra"] = fog["collect_s"] / metra["collect_s"]
                # the CLIP overhead alone: FoG's collection with METRA's gradient steps (they cost the same)
                fog["fog_over_metra_same_grad_steps"] = (
                    fog["collect_s"] + self.setting.epoch_grad_steps * metra["grad_step_s"]) / metra["epoch_s"]
        if "2" in ratios:
            targets["fog_N2_over_metra"] = {"value": ratios["2"], "target": TARGET_RATIO_N2, "paper": PAPER_RATIO,
                                            "met": ratios["2"] <= TARGET_RATIO_N2}
        if "fog_pixel_N2" in sections:
            epoch = sections["fog_pixel_N2"]["epoch_s"]
            targets["fog_N2_epoch_s"] = {"value": epoch, "target": TARGET_EPOCH_S, "met": epoch <= TARGET_EPOCH_S,
                                         "hours_for_2000_epochs": 2000 * epoch / 3600}
        if self.result["tiny"]:
            for target in targets.values():
                target["met"] = None  # the tiny setting is no measure of either
        self.result["ratios"], self.result["targets"] = ratios, targets

    # ---------------------------------------------------------------------------------- sections
    def metra_pixel(self) -> dict[str, Any]:
        if self.pixel_problem:
            raise RuntimeError(self.pixel_problem)
        setting, device = self.setting, self.device
        start = time.perf_counter()
        model, _ = pixel_model(METRA, setting, device, bf16_cnns=self.bf16_cnns)
        build = time.perf_counter() - start
        warmup = timed(device, collect, model, setting.n_envs)  # reset, first step, CUDA start-up
        collect_s = timed(device, collect, model, setting.n_envs * setting.steps)
        grad_step = grad_step_seconds(model, setting, device, self.timed_steps)
        sample = sample_seconds(model, setting, device, self.timed_steps)
        del model
        free_memory(device)
        return {"build_s": build, "warmup_collect_s": warmup, "collect_s": collect_s, "grad_step_s": grad_step,
                "buffer_sample_s": sample,
                "epoch_s": collect_s + setting.epoch_grad_steps * grad_step,
                "env_steps_per_s": setting.n_envs * setting.steps / collect_s}

    def _fog_setup(self) -> dict[str, Any]:
        """Load CLIP and build the FoG model the strides share; the first FoG section pays (and records) this."""
        if self.fog:
            return {}
        if self.fog_error:
            raise RuntimeError(f"FoG's set-up failed before: {self.fog_error}")
        try:
            return self._build_fog()
        except Exception as error:
            self.fog_error = f"{type(error).__name__}: {error}"
            raise

    def _build_fog(self) -> dict[str, Any]:
        setting, device = self.setting, self.device
        clip_name = self.args.clip_model or setting.clip_model
        start = time.perf_counter()
        clip = CLIPScore(INTENTION, model_name=clip_name, pretrained=None, precision=self.args.precision,
                         device=device, batch_size=64)
        clip_load = time.perf_counter() - start
        score = TimedScore(clip)
        start = time.perf_counter()
        model, scoring = pixel_model(FoG, setting, device, score=score, every=self.args.strides[0], bf16_cnns=self.bf16_cnns,
                                     epochs=len(self.args.strides))
        build = time.perf_counter() - start
        warmup = timed(device, collect, model, setting.n_envs)  # also CLIP's first (warm-up) batch
        grad_step = grad_step_seconds(model, setting, device, self.timed_steps)
        self.fog = {"model": model, "scoring": scoring, "score": score, "grad_step_s": grad_step}
        parameters = sum(parameter.numel() for parameter in clip.model.parameters())
        return {"clip_load_s": clip_load, "clip_parameters": parameters, "clip_dtype": str(clip.dtype).removeprefix("torch."),
                "build_s": build, "warmup_collect_s": warmup, "grad_steps_timed_here": True}

    def _fog_section(self, every: int) -> Callable[[], dict[str, Any]]:
        def section() -> dict[str, Any]:
            if self.pixel_problem:
                raise RuntimeError(self.pixel_problem)
            setup = self._fog_setup()
            setting, device = self.setting, self.device
            model, scoring, score = self.fog["model"], self.fog["scoring"], self.fog["score"]
            scoring.score_every = every
            score.reset_counts()
            collect_s = timed(device, collect, model, setting.n_envs * setting.steps)
            grad_step = self.fog["grad_step_s"]
            return {"N": every, **setup, "collect_s": collect_s, "score_s": score.seconds, "scored_frames": score.frames,
                    "score_calls": score.calls, "ms_per_scored_frame": 1000 * score.seconds / max(score.frames, 1),
                    "grad_step_s": grad_step, "epoch_s": collect_s + setting.epoch_grad_steps * grad_step,
                    "env_steps_per_s": setting.n_envs * setting.steps / collect_s}

        return section

    def _fog_estimate(self, every: int) -> Callable[[], float]:
        def estimate() -> float:
            sections = self.result["sections"]
            metra = sections.get("metra_pixel")
            if metra is None:
                return 0.0
            measured = [row for row in sections.values() if "N" in row]
            if not measured:  # CLIP's load and the model's build are at least METRA's section again
                return metra["duration_s"]
            # CLIP's share of a collection scales with the frames scored, 1/N
            row = measured[0]
            clip_share = max(row["collect_s"] - metra["collect_s"], 0.0) * row["N"] / every
            return metra["collect_s"] + clip_share

        return estimate

    def _state_estimate(self) -> float:
        metra = self.result["sections"].get("metra_pixel")
        return 0.0 if metra is None else metra["collect_s"]  # state collection renders nothing: a rough floor

    def metra_state(self) -> dict[str, Any]:
        self.fog.clear()  # the pixel FoG model and CLIP are done with: free their memory
        free_memory(self.device)
        setting, device = self.setting, self.device
        width, n_envs, steps = setting.state_width, setting.state_n_envs, setting.state_steps

        def make() -> FoGWrapper:
            return FoGWrapper(gym.make(HALFCHEETAH_ID), skill_dim=16, state_normalization="preset")

        start = time.perf_counter()
        env = DummyVecEnv([make] * n_envs)
        epochs = setting.state_epochs + 1  # the first is warm-up
        model = METRA(
            "MlpPolicy", env, policy_kwargs={"net_arch": [width, width]}, phi_net_arch=(width, width), learning_starts=0,
            train_freq=(steps, "step"), gradient_steps=setting.state_grad_steps, batch_size=setting.batch_size,
            buffer_size=n_envs * steps * epochs + n_envs, device=device, seed=0,
        )
        build = time.perf_counter() - start
        times: dict[str, list[float]] = {"collect": [], "train": []}

        def wrapped(key: str, function: Callable[..., Any]) -> Callable[..., Any]:
            def call(*args: Any, **kwargs: Any) -> Any:
                sync(device)
                begin = time.perf_counter()
                result = function(*args, **kwargs)
                sync(device)
                times[key].append(time.perf_counter() - begin)
                return result

            return call

        model.collect_rollouts = wrapped("collect", model.collect_rollouts)  # type: ignore[method-assign]
        model.train = wrapped("train", model.train)  # type: ignore[method-assign]
        model.learn(epochs * n_envs * steps)
        collect_s = float(np.mean(times["collect"][1:]))
        train_s = float(np.mean(times["train"][1:]))
        del model
        free_memory(device)
        return {"build_s": build, "warmup_epoch_s": times["collect"][0] + times["train"][0], "epochs_timed": epochs - 1,
                "collect_s": collect_s, "train_s": train_s, "epoch_s": collect_s + train_s,
                "grad_step_ms": 1000 * train_s / setting.state_grad_steps,
                "env_steps_per_s": n_envs * steps / collect_s}


def print_summary(result: dict[str, Any]) -> None:
    device = result["device"]
    print(f"\ngpu_check on {device['type']}: {device['name']} (torch {device['torch']}); "
          f"{result['wall_s']:.0f} s of a {result['budget_s']:.0f} s budget{' (tiny setting)' if result['tiny'] else ''}")
    sections = result["sections"]
    metra = sections.get("metra_pixel")
    if metra:
        print(f"pixel METRA epoch: {metra['collect_s']:.2f} s collection + {result['setting']['epoch_grad_steps']} x "
              f"{1000 * metra['grad_step_s']:.1f} ms gradient steps = {metra['epoch_s']:.2f} s")
    rows = [(name, row) for name, row in sections.items() if "N" in row]
    if rows:
        print("| N | FoG collection (s) | CLIP (s) | FoG epoch (s) | FoG / METRA | peak GPU memory (GiB) |")
        print("|---|---|---|---|---|---|")
        for _, row in sorted(rows, key=lambda item: item[1]["N"]):
            ratio = row.get("fog_over_metra")
            print(f"| {row['N']} | {row['collect_s']:.2f} | {row['score_s']:.2f} | {row['epoch_s']:.2f} | "
                  f"{'-' if ratio is None else f'{ratio:.3f}'} | {row['peak_gpu_memory_gib']} |")
    state = sections.get("metra_state")
    if state:
        print(f"state METRA: {state['epoch_s']:.2f} s per epoch, {state['grad_step_ms']:.2f} ms per gradient step")
    for name, target in result["targets"].items():
        verdict = {True: "met", False: "NOT met", None: "not judged (tiny)"}[target["met"]]
        print(f"target {name}: {target['value']:.3f} vs {target['target']:.3f}: {verdict}")
    for name, reason in result["skipped"].items():
        print(f"skipped {name}: {reason}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=RESULTS)
    parser.add_argument("--budget-s", type=float, default=480.0, help="stop within this many seconds (default 8 minutes)")
    parser.add_argument("--device", default="auto", help="auto (cuda if available, else cpu), cuda, cuda:1, cpu")
    parser.add_argument("--tiny", action="store_true", help="the same code paths at a CPU-sized setting")
    parser.add_argument("--strides", type=int, nargs="+", default=[2, 1, 10], help="score strides N, measured in this order")
    parser.add_argument("--clip-model", default=None, help="open_clip model (default ViT-L-14; tiny: a small random one)")
    parser.add_argument("--precision", default="bf16", choices=["fp32", "bf16", "fp16"])
    parser.add_argument("--cnn-precision", default="bf16", choices=["fp32", "bf16"],
                        help="the pixel networks' CNNs (bf16: METRA(bf16_cnns=True), fp32 where the hardware lacks bf16)")
    parser.add_argument("--grad-steps", type=int, default=None, help="gradient steps timed (default 50; tiny 2)")
    parser.add_argument("--threads", type=int, default=None, help="torch CPU threads (default: 1 on a CPU, torch's own on a GPU)")
    parser.add_argument("--tf32", action="store_true", help="allow TF32 matmuls (off in torch and in sb3_fog by default)")
    args = parser.parse_args()
    device = th.device(args.device if args.device != "auto" else ("cuda" if th.cuda.is_available() else "cpu"))
    if device.type == "cuda" and not th.cuda.is_available():
        parser.error(f"--device {args.device}: torch sees no CUDA device")
    if args.threads or device.type == "cpu":
        th.set_num_threads(args.threads or 1)
    if args.tf32:
        th.backends.cuda.matmul.allow_tf32 = True
    setting = TINY if args.tiny else FULL
    if args.tiny and args.clip_model is None:
        tiny_clip_name()
    check = Check(args, setting, device, th.get_num_threads())
    code = check.run()
    print_summary(check.result)
    print(f"wrote {args.out}")
    sys.exit(code)


if __name__ == "__main__":
    main()
