"""Saved model files: which algorithm a file holds, loading it, and evaluating it (the ``sb3-fog
eval`` command line): metrics, a figure of its skills and a video. The library's evaluation, for a
model in memory, is :mod:`sb3_fog.evaluation` (:func:`sb3_fog.evaluate_skills`).

Usage (``python -m sb3_fog.applications.saved_models`` is the same, except that ``sb3-fog eval`` reads the
arguments left out from the run's config when the model lies in a run folder)::

    sb3-fog eval fog_halfcheetah.zip --env sb3_fog/HalfCheetah-v0 --out eval/
    sb3-fog eval fog_ant.zip --env sb3_fog/Ant-v0 --region north --score ant_north
    sb3-fog eval sac_point.zip --env sb3_fog/PointNav-v0 --algo sac --skill-dim 2

It loads the model (``FoG`` / ``METRA`` / SB3 ``SAC``, on the CPU), rolls out ``--n-skills``
deterministic evaluation skills (:func:`sb3_fog.evaluate_skills`) and writes to ``--out``:

* ``metrics.json``: ``{"metrics": {...}, "settings": {...}}``; the metrics are those of
  :class:`sb3_fog.SkillEvaluation` (state coverage; flip percentage where the body has a pitch;
  region share and safe state coverage with ``--region``; mean score; mean episode length);
* ``skills.png``: :func:`sb3_fog.evaluation.plotting.plot_skill_trajectories`, titled with the method, env
  steps, env, coverage, flips and the CPU it ran on (:func:`figure_title`);
* ``skills.mp4`` (or ``.gif``): the first ``--video-skills`` evaluation rollouts side by side
  (:func:`sb3_fog.evaluation.video.record_skill_video`), each tile labelled ``skill i``; skipped, with a message, for envs that cannot render
  ``rgb_array`` frames (the point env). ``metrics.json`` is written before it: a GL backend that
  cannot start (``RenderingBackendError``, one line on stderr, exit status 1) leaves the metrics.

FoG and METRA models carry their skill space; ``--skill-dim`` / ``--discrete`` are needed only for
SAC models trained on a :class:`sb3_fog.FoGWrapper`. ``--algo`` is read from the file when left out:
the class it records, or for files that record none its saved keys (a file with phi is FoG / METRA,
which evaluate alike; otherwise SAC).
"""

from __future__ import annotations

import argparse
import io
import json
import sys
import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm

from sb3_fog.applications.cli_errors import reported_errors
from sb3_fog.envs import layout_of
from sb3_fog.envs.rendering import make_env
from sb3_fog.envs.statistics import StateStatistics, preset_statistics, state_normalization_of
from sb3_fog.evaluation import SkillEvaluation, evaluate_skills
from sb3_fog.evaluation.metrics import REGIONS, named_region
from sb3_fog.evaluation.plotting import evaluation_summary, plot_skill_trajectories
from sb3_fog.evaluation.reevaluation import cpu_name
from sb3_fog.evaluation.video import RenderingUnavailable, record_skill_video, registered_spec, render_spec_of
from sb3_fog.extras import MissingExtra, available
from sb3_fog.fr_sac import FRSAC
from sb3_fog.registry import (
    METHODS,
    READY_SCORES,
    MethodSpec,
    method_names,
    method_of_class,
    method_spec,
)
from sb3_fog.skills import SkillSpace, make_skill_space
from sb3_fog.wrappers import SkillEnv, SkillFreeObservation
from sb3_fog.wrappers.access import skill_space_of

#: The key of a saved file's ``data`` that records its class name (``model.algorithm_name``).
SAVED_CLASS_KEY = "algorithm_name"


def recorded_class(path: Path) -> str | None:
    """The class name a saved file records (:data:`SAVED_CLASS_KEY`), or ``None`` for files that
    record none (saved before sb3_fog recorded it, or by stock SB3).

    :raises ValueError: the file is no SB3 zip, or records something other than a name.
    """
    data = _saved_data(path)
    name = data.get(SAVED_CLASS_KEY)
    if name is not None and not isinstance(name, str):
        raise ValueError(f"{path} records a class name that is no name: {name!r}")
    return name


def _saved_data(path: Path) -> dict[str, Any]:
    """The ``data`` json of an SB3 zip (``{}`` without one)."""
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data")) if "data" in archive.namelist() else {}
    except zipfile.BadZipFile as error:
        raise ValueError(f"{path} is not a saved SB3 model (not a zip file)") from error
    if not isinstance(data, dict):
        raise ValueError(f"{path} is not a saved SB3 model (its data is not a mapping)")
    return data


def _sniffed_method(path: Path) -> str:
    """The method of a file that records no class, guessed from what it saves: ``"lsd"`` (a
    spectrally normalised phi), ``"dodont"`` (an instruction coefficient), ``"fog"`` (any other phi:
    FoG, METRA and METRA+ evaluate alike), else ``"sac"`` (FR-SAC files load as SAC too; pass
    ``--algo fr_sac`` for its skill-free observation)."""
    with zipfile.ZipFile(path) as archive:
        if "phi.pth" not in archive.namelist():
            return "sac"
        phi_state = th.load(io.BytesIO(archive.read("phi.pth")), map_location="cpu", weights_only=True)
    if any("parametrizations" in key for key in phi_state):
        return "lsd"
    return "dodont" if "instruction_coefficient" in _saved_data(path) else "fog"


def saved_method(path: Path) -> MethodSpec:
    """The method a saved file loads as: the first :data:`~sb3_fog.registry.METHODS` record of the
    class it records, or, for a file that records none, the one its keys suggest.

    :raises ValueError: the file records a class that no record has (a file forged to name another
        known class fails when that class loads it: :func:`load_model`).
    """
    name = recorded_class(path)
    if name is None:
        return METHODS[_sniffed_method(path)]
    spec = method_of_class(name)
    if spec is None:
        known = sorted({spec.saved_class for spec in METHODS.values()})
        raise ValueError(f"{path} records the class {name!r}, which sb3_fog does not load (known: {', '.join(known)})")
    return spec


def detect_algorithm(path: Path) -> str:
    """The :data:`~sb3_fog.registry.METHODS` name a saved file loads as (:func:`saved_method`)."""
    return saved_method(path).name


def _model_path(path: str | Path) -> Path:
    path = Path(path)
    # SB3 saves "name" as "name.zip" and loads either spelling.
    for candidate in (path, path.with_name(path.name + ".zip")):
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(f"model file not found: {path}")


def load_model(path: str | Path, algo: str | None = None) -> BaseAlgorithm:
    """Load a saved model on the CPU, with the class the file records.

    :param path: the ``.zip`` (the suffix may be left out).
    :param algo: a :data:`~sb3_fog.registry.METHODS` name, e.g. a run's config method; ``None``: read
        from the file. A file that records its class must hold ``algo``'s; for an older file that
        records none, ``algo`` decides (else its saved keys do: :func:`saved_method`).
    :raises ValueError: an unknown ``algo``, a file of another class, or a file that does not load.
    """
    path = _model_path(path)
    wanted = None if algo is None else method_spec(algo)
    recorded = recorded_class(path)
    spec = saved_method(path) if recorded is not None or wanted is None else wanted
    if wanted is not None and wanted.algorithm is not spec.algorithm:
        raise ValueError(f"{path} holds a {spec.saved_class} model, not {wanted.name}'s {wanted.saved_class}")
    if recorded is not None:
        chosen = "the class the file records"
    else:
        chosen = "as asked" if wanted is not None else "guessed from its saved keys: is --algo needed?"
    try:
        return spec.algorithm.load(path, device="cpu")
    except (KeyError, ValueError, AttributeError) as error:
        # SB3's own errors for a file of another algorithm name internal keys only.
        raise ValueError(f"could not load {path} as {spec.saved_class} ({chosen}): {type(error).__name__}: {error}") from error


def model_state_statistics(
    model: BaseAlgorithm, env_id: str, state_normalization: str | None = None
) -> StateStatistics | None:
    """The fixed statistics a model's states were normalised with in training (``None``: raw states).

    Models saved by this version of sb3_fog carry them. For older files ``state_normalization=
    "preset"`` says that the model saw ``env_id``'s preset statistics; a model whose own statistics
    are others is an error, not a silent override.
    """
    if state_normalization not in (None, "preset"):
        raise ValueError(f"state_normalization must be 'preset' or None, got {state_normalization!r}")
    statistics = getattr(model, "state_normalization", None)
    if state_normalization == "preset":
        preset = preset_statistics(env_id)
        if statistics is not None and statistics != preset:
            raise ValueError(f"the model was trained with other state statistics than {env_id}'s preset")
        statistics = preset
        if hasattr(model, "state_normalization"):
            model.state_normalization = statistics  # what the caller says it saw: evaluation checks it
    return statistics


def resolve_skill_space(model: BaseAlgorithm, skill_dim: int | None, discrete: bool) -> SkillSpace:
    """The model's skill space (FoG / METRA), checked against ``skill_dim`` / ``discrete`` if given."""
    model_skills: SkillSpace | None = getattr(model, "skill_space", None)
    if model_skills is None:
        if skill_dim is None:
            raise ValueError(f"a {type(model).__name__} model does not store its skills: pass --skill-dim (and --discrete)")
        return make_skill_space(skill_dim, discrete)
    if skill_dim is not None and make_skill_space(skill_dim, discrete) != model_skills:
        raise ValueError(f"--skill-dim {skill_dim}{' --discrete' if discrete else ''} contradicts the model's {model_skills}")
    return model_skills


def evaluate_saved_model(
    model_path: str | Path,
    env_id: str,
    out_dir: str | Path = "evaluation",
    algo: str | None = None,
    skill_dim: int | None = None,
    discrete: bool = False,
    region: str | None = None,
    score: str | None = None,
    n_skills: int = 48,
    video_skills: int = 4,
    video_format: str = "mp4",
    max_episode_steps: int | None = None,
    seed: int = 0,
    state_normalization: str | None = None,
) -> dict[str, Any]:
    """Evaluate a saved model and write ``metrics.json``, ``skills.png`` and a video to ``out_dir``.

    Example::

        report = evaluate_saved_model("fog_halfcheetah.zip", "sb3_fog/HalfCheetah-v0", "eval/")
        print(report["metrics"]["flip_percentage"])

    :param model_path: the ``.zip`` of ``model.save`` (the suffix may be left out).
    :param env_id: the registered env id the model was trained on.
    :param out_dir: the output folder (created if missing).
    :param algo: a :data:`~sb3_fog.registry.METHODS` name (``"fog"``, ``"metra"``, ``"sac"``, ...);
        ``None`` reads it from the file (:func:`load_model`).
    :param skill_dim: the skill dimension of a SAC model (FoG / METRA models store theirs).
    :param discrete: one-hot skills (SAC models).
    :param region: ``"north"``, ``"south"``, ``"east"`` or ``"west"``: gives region share and safe
        state coverage.
    :param score: a ready score (see :data:`sb3_fog.registry.READY_SCORES`) for the mean score; ``None``: every f(s') = 1.
    :param n_skills: evaluation skills (METRA: 48).
    :param video_skills: skills in the video (0: no video).
    :param video_format: ``"mp4"`` (needs imageio-ffmpeg; falls back to gif without it) or ``"gif"``.
    :param max_episode_steps: a shorter (or longer) episode than the env id's.
    :param seed: seed of the evaluation skills and episode resets.
    :param state_normalization: ``"preset"``: the model saw states normalised with the env's preset
        statistics. Models saved by this version of sb3_fog carry their statistics and need nothing
        here; for older files, say it (a contradiction with the file's own is an error).
    :return: what ``metrics.json`` holds: ``{"metrics": ..., "settings": ..., "files": ...}``.
    """
    if n_skills < 1 or video_skills < 0:
        raise ValueError(f"need n_skills >= 1 and video_skills >= 0, got {n_skills} and {video_skills}")
    if video_format not in ("mp4", "gif"):
        raise ValueError(f"video_format must be 'mp4' or 'gif', got {video_format!r}")
    if score is not None and score not in READY_SCORES:
        raise ValueError(f"unknown score {score!r}; choose one of {sorted(READY_SCORES)}")
    spec = registered_spec(env_id)
    model = load_model(model_path, algo)
    statistics = model_state_statistics(model, env_id, state_normalization)
    skill_free = isinstance(model, FRSAC)  # one policy, no skill: roll it out under a 1-D dummy skill
    skill_space = make_skill_space(1) if skill_free else resolve_skill_space(model, skill_dim, discrete)

    make_kwargs = {} if max_episode_steps is None else {"max_episode_steps": max_episode_steps}
    base = make_env(spec, **make_kwargs)
    # The model's own state statistics (METRA-style normalisation), so that it sees what it trained on.
    env: gym.Env = SkillEnv(  # rollouts ignore rewards: no phi
        base,
        skills=skill_space,
        score=READY_SCORES[score]() if score else None,
        state_normalization=statistics,
    )
    if skill_free:
        env = SkillFreeObservation(env, base.observation_space)
    if model.observation_space.shape != env.observation_space.shape:
        raise ValueError(
            f"the model sees observations of shape {model.observation_space.shape}, but {env_id} with "
            f"{skill_space} gives {env.observation_space.shape}: wrong env or skills?"
        )
    try:
        layout = layout_of(env)
    except KeyError as error:
        raise ValueError(str(error.args[0])) from error
    region_fn = named_region(region, layout) if region is not None else None

    evaluation = evaluate_skills(
        model, env, n_skills=n_skills, layout=layout, region=region_fn, seed=seed, safe_region=region_fn
    )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = {"figure": "skills.png"}
    cpu = cpu_name()
    plot_skill_trajectories(evaluation, layout, path=out / files["figure"], title=figure_title(model, env_id, evaluation, cpu))
    report = {
        "metrics": evaluation.metrics(),
        "settings": {
            "model": str(model_path),
            "algo": type(model).__name__,
            "env": env_id,
            "skill_space": repr(skill_space),
            "n_skills": n_skills,
            "region": region,
            "score": score,
            "max_episode_steps": max_episode_steps,
            "seed": seed,
            "state_normalization": None if statistics is None else "normalised (fixed statistics)",
            # another CPU can round differently and end a skill or two otherwise (sb3_fog.evaluation.reevaluation)
            "cpu": cpu,
        },
        "files": files,
    }
    # The metrics first: a video that cannot render (RenderingBackendError) must not cost them.
    _write_report(out, report)
    try:
        if video_skills > 0:
            video = _write_video(model, env, evaluation, out, video_skills, video_format, seed)
            if video is not None:
                files["video"] = video.name
                _write_report(out, report)
    finally:
        env.close()
    return report


def figure_title(model: BaseAlgorithm, env_id: str, evaluation: SkillEvaluation, cpu: str) -> str:
    """The title of ``skills.png``: method, env steps and env; skills, coverage and flips; the CPU.

    Three lines, e.g. ``FoG, 3,200,000 steps, sb3_fog/HalfCheetah-v0`` / ``48 skills, coverage 66
    cells, flipped 12.5%`` / ``evaluated on AMD EPYC`` (as the demo's panels say method, steps and
    metrics; the CPU because another one can round differently, :mod:`sb3_fog.evaluation.reevaluation`).

    :param model: the evaluated model (its class names the method: METRA+ loads as FoG).
    :param env_id: the env it was evaluated on.
    :param evaluation: the evaluation drawn.
    :param cpu: the CPU it ran on (:func:`sb3_fog.evaluation.reevaluation.cpu_name`).
    """
    return (
        f"{type(model).__name__}, {int(model.num_timesteps):,} steps, {env_id}\n"
        f"{evaluation_summary(evaluation)}\nevaluated on {cpu}"
    )


def _write_report(out: Path, report: dict[str, Any]) -> None:
    (out / "metrics.json").write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")


def _write_video(
    model: BaseAlgorithm, env: gym.Env, evaluation: SkillEvaluation, out: Path, n: int, video_format: str, seed: int
) -> Path | None:
    if video_format == "mp4":
        if not available("imageio_ffmpeg"):
            print(f"{MissingExtra('mp4 videos', 'imageio_ffmpeg')}; writing skills.gif instead", file=sys.stderr)
            video_format = "gif"
    # The first n evaluation rollouts, with the same skills and reset seeds.
    skills = np.stack([trajectory.skill for trajectory in evaluation.trajectories[:n]])
    # each tile named by its rollout's index: the order of metrics.json's per_trajectory lists
    labels = [f"skill {index}" for index in range(len(skills))]
    try:
        return record_skill_video(
            model,
            render_spec_of(env),
            skills,
            out / f"skills.{video_format}",
            max_skills=n,
            labels=labels,
            skill_space=skill_space_of(env),
            seed=seed,
            state_normalization=state_normalization_of(env),  # the states the evaluation fed the policy
        )
    except RenderingUnavailable as error:
        print(f"video skipped: {error}", file=sys.stderr)
        return None


def build_parser(prog: str = "sb3-fog eval") -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("model", help="the saved model (.zip)")
    parser.add_argument("--env", required=True, help="registered env id, e.g. sb3_fog/HalfCheetah-v0")
    parser.add_argument("--algo", choices=method_names(), default=None, help="default: read from the file")
    parser.add_argument("--skill-dim", type=int, default=None, help="skill dimension (SAC models only)")
    parser.add_argument("--discrete", action="store_true", help="one-hot skills (SAC models only)")
    parser.add_argument("--region", choices=sorted(REGIONS), default=None, help="region for share / safe coverage")
    parser.add_argument("--score", choices=sorted(READY_SCORES), default=None, help="score for the mean score")
    parser.add_argument("--n-skills", type=int, default=48, help="evaluation skills (default 48)")
    parser.add_argument("--out", default="evaluation", help="output folder (default ./evaluation)")
    parser.add_argument("--video-skills", type=int, default=4, help="skills in the video, 0 for none (default 4)")
    parser.add_argument("--video-format", choices=("mp4", "gif"), default="mp4")
    parser.add_argument("--max-episode-steps", type=int, default=None, help="override the env's episode length")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--state-normalization",
        choices=("preset",),
        default=None,
        help="the model saw preset-normalised states (only for files that do not store their statistics)",
    )
    return parser


def main(argv: list[str] | None = None, prog: str = "sb3-fog eval") -> None:
    """Command line entry point (see the module docstring); bad input exits with status 2 and a message.

    :param argv: the arguments (default: ``sys.argv[1:]``).
    :param prog: the command's name in its usage and messages.
    """
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    th.set_num_threads(1)  # one observation at a time: one thread is fastest on small CPUs
    try:
        with reported_errors(parser.prog):
            report = evaluate_saved_model(
                args.model,
                args.env,
                out_dir=args.out,
                algo=args.algo,
                skill_dim=args.skill_dim,
                discrete=args.discrete,
                region=args.region,
                score=args.score,
                n_skills=args.n_skills,
                video_skills=args.video_skills,
                video_format=args.video_format,
                max_episode_steps=args.max_episode_steps,
                seed=args.seed,
                state_normalization=args.state_normalization,
            )
    except (FileNotFoundError, ValueError, KeyError) as error:
        parser.error(str(error))
    for key, value in report["metrics"].items():
        print(f"{key:>20}: {value:.4g}")
    print(f"wrote {', '.join(sorted(report['files'].values()))} and metrics.json to {args.out}")


if __name__ == "__main__":
    main(prog="python -m sb3_fog.applications.saved_models")
