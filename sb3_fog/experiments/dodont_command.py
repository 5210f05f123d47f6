"""DoDont's demonstrations and instruction network from the command line.

Record "do" and "don't" videos from saved models (or random actions), then train the instruction
network on them; the saved ``.pt`` is what a config's ``dodont_instruction`` score loads
::

    sb3-fog dodont record --model runs/fog/model.zip --env sb3_fog/HalfCheetahFrames-v0 \\
        --frames-key frames --episodes 4 --keep desirable --keep-score halfcheetah_not_flipped --out demos/do.npz
    sb3-fog dodont record --model runs/metra/model.zip --env sb3_fog/HalfCheetahFrames-v0 \\
        --frames-key frames --episodes 4 --keep undesirable --keep-score halfcheetah_not_flipped --out demos/dont.npz
    sb3-fog dodont train --do demos/do.npz --dont demos/dont.npz --out demos/instruction.pt
    # DoDont+: relabel the demonstration pairs by a score of the reached frame first
    sb3-fog dodont train --do demos/do.npz --dont demos/dont.npz --relabel-score pixel_cheetah_left_floor \\
        --out demos/instruction_plus.pt
    # ... or by the state score that picked the episodes (stored by record --keep-score)
    sb3-fog dodont train --do demos/do.npz --dont demos/dont.npz --relabel-recorded --out demos/instruction_plus.pt
    # either judge's labels are kept with probability --label-accuracy (default 0.7, the paper's CLIP
    # labels) and flipped otherwise; the report gives the labels' and the network's accuracy by the judge
    # videos of several models: several files after --do / --dont
    sb3-fog dodont train --do demos/do.npz --dont demos/dont_a.npz demos/dont_b.npz --out demos/instruction.pt
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

import gymnasium as gym
import numpy as np

from sb3_fog.applications.cli_errors import reported_errors
from sb3_fog.dodont.dodont import PAPER_LABEL_ACCURACY, judge_verdicts, relabel_pairs
from sb3_fog.dodont.instruction import frame_pairs, pair_accuracy, save_instruction_network, train_instruction_network
from sb3_fog.evaluation import record_demonstrations
from sb3_fog.experiments.config import ScoreConfig
from sb3_fog.experiments.registry import build_score


def load_episodes(paths: str | Path | Sequence[str | Path], prefix: str = "episode") -> list[np.ndarray]:
    """The episodes of demonstration files written by ``record`` (one path or several, in order):
    frames ``(T + 1, H, W, 3)`` each (``prefix="scores"``: the recording score of each reached
    state, ``(T,)`` each)."""
    episodes = []
    for path in [paths] if isinstance(paths, (str, Path)) else paths:
        with np.load(path) as archive:
            names = sorted((n for n in archive.files if n.startswith(f"{prefix}_")), key=lambda n: int(n.split("_")[1]))
            if not names:
                raise ValueError(f"{path} holds no {prefix} arrays ({prefix}_0, {prefix}_1, ...)")
            episodes += [archive[name] for name in names]
    return episodes


def record(args: argparse.Namespace) -> dict:
    from sb3_fog.applications.saved_models import load_model, model_state_statistics
    from sb3_fog.wrappers import SkillEnv

    if (args.model is None) == (args.skill_dim is None):
        raise SystemExit("give --model (a saved skill model) or --skill-dim (random actions), not both")
    if (args.keep is None) != (args.keep_score is None):
        raise SystemExit("--keep and --keep-score go together (a ready state score judges the episodes)")
    if args.state_normalization and args.model is None:
        raise SystemExit("--state-normalization describes a --model's training; random actions need none")
    model = load_model(args.model) if args.model else None
    try:
        statistics = model_state_statistics(model, args.env, args.state_normalization) if model is not None else None
    except ValueError as error:
        raise SystemExit(f"{args.model}: {error}") from error
    skills = model.skill_space if model is not None else None
    score = build_score(ScoreConfig(name=args.keep_score)) if args.keep_score else None
    env = SkillEnv(
        gym.make(args.env), skills=skills, skill_dim=args.skill_dim or 2, score=score, state_normalization=statistics
    )
    candidates = args.candidates if args.keep else args.episodes
    chosen = env.skill_space.evaluation_skills(candidates, np.random.default_rng(args.seed))
    try:
        episodes = record_demonstrations(
            model, env, chosen, seed=args.seed, frames_key=args.frames_key, keep=args.keep, max_episodes=args.episodes
        )
    except ValueError as error:
        raise SystemExit(str(error)) from error
    env.close()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    arrays = {f"episode_{i}": episode.frames for i, episode in enumerate(episodes)}
    if score is not None:  # the judge's verdict on every reached state, for DoDont+ (train --relabel-recorded)
        arrays.update({f"scores_{i}": episode.scores for i, episode in enumerate(episodes)})
    np.savez_compressed(out, **arrays)
    return {
        "out": str(out),
        "episodes": len(episodes),
        "frames_per_episode": int(episodes[0].frames.shape[0]),
        "candidates": candidates,
        "keep": args.keep,
        "scores": args.keep_score,
    }


def judged_pairs(
    args: argparse.Namespace, do_episodes: list[np.ndarray], dont_episodes: list[np.ndarray]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, str]:
    """The frame pairs of the "do" and "don't" videos, the judge's clean verdict on each and its name."""
    do_pairs, dont_pairs = frame_pairs(do_episodes), frame_pairs(dont_episodes)
    if args.relabel_score:
        score = build_score(ScoreConfig(name=args.relabel_score))
        return do_pairs, dont_pairs, judge_verdicts(do_pairs, score), judge_verdicts(dont_pairs, score), args.relabel_score
    try:
        do_scores, dont_scores = load_episodes(args.do, "scores"), load_episodes(args.dont, "scores")
    except ValueError as error:
        raise SystemExit(f"{error}: record with --keep-score to store them") from error
    return (
        do_pairs,
        dont_pairs,
        np.concatenate(do_scores) > 0.5,
        np.concatenate(dont_scores) > 0.5,
        "the scores stored by record",
    )


def train(args: argparse.Namespace) -> dict:
    do_episodes, dont_episodes = load_episodes(args.do), load_episodes(args.dont)
    metadata: dict = {"do": [str(path) for path in args.do], "dont": [str(path) for path in args.dont]}
    if args.relabel_score and args.relabel_recorded:
        raise SystemExit("relabel by --relabel-score or by --relabel-recorded, not both")
    relabelling = args.relabel_score or args.relabel_recorded
    if relabelling:
        do_pairs, dont_pairs, do_ok, dont_bad, judge = judged_pairs(args, do_episodes, dont_episodes)
        relabelled = relabel_pairs(do_pairs, dont_pairs, do_ok, dont_bad, label_accuracy=args.label_accuracy, seed=args.seed)
        # what the network is measured against afterwards: the judge's clean verdicts
        judged, verdicts = np.concatenate([do_pairs, dont_pairs]), np.concatenate([do_ok, dont_bad])
        do_pairs, dont_pairs = relabelled.do_pairs, relabelled.dont_pairs
        if len(do_pairs) == 0 or len(dont_pairs) == 0:
            raise SystemExit(
                f"relabelling by {judge} left {len(do_pairs)} 'do' and {len(dont_pairs)} 'don't' pairs "
                f"(moved {relabelled.moved_to_do} to 'do', {relabelled.moved_to_dont} to 'don't'; agreement "
                f"{relabelled.accuracy:.1%}): the score sees no difference between the videos"
            )
        metadata["relabelling"] = {
            "score": args.relabel_score or "recorded",
            "accuracy": relabelled.accuracy,
            "moved_to_dont": relabelled.moved_to_dont,
            "moved_to_do": relabelled.moved_to_do,
            "label_accuracy_asked": args.label_accuracy,
            "label_accuracy": relabelled.label_accuracy,
        }
    else:
        do_pairs, dont_pairs = frame_pairs(do_episodes), frame_pairs(dont_episodes)
    network, report = train_instruction_network(
        do_pairs,
        dont_pairs,
        target_accuracy=args.target_accuracy,
        batch_size=args.batch_size,
        max_steps=args.max_steps,
        device=args.device,
        seed=args.seed,
        progress_bar=not args.no_progress,
    )
    if relabelling:  # DoDont+: how right the network is by the judge (the paper's ~70%), not by its noisy labels
        metadata["relabelling"]["network_accuracy"] = pair_accuracy(network, judged, verdicts)
    save_instruction_network(network, args.out, report, **metadata)
    return {
        "out": str(args.out),
        "steps": report.steps,
        "accuracy": report.accuracy,
        "reached_target": report.reached_target,
        **metadata,
    }


def build_parser(prog: str = "sb3-fog dodont") -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)
    rec = commands.add_parser("record", help="record demonstration videos from a saved model or random actions")
    rec.add_argument("--model", default=None, help="a saved FoG / METRA / LSD / DoDont model (.zip)")
    rec.add_argument("--skill-dim", type=int, default=None, help="random actions with this many skill dims (no model)")
    rec.add_argument(
        "--env", required=True, help="env id (pixel env, or sb3_fog/HalfCheetahFrames-v0 with --frames-key frames)"
    )
    rec.add_argument("--frames-key", default="state", help="info entry with the frames: state (pixel envs) or frames")
    rec.add_argument("--episodes", type=int, default=4, help="videos to record (DoDont: 4)")
    rec.add_argument(
        "--keep",
        choices=("desirable", "undesirable"),
        default=None,
        help="keep only episodes that the --keep-score calls desirable throughout / undesirable somewhere, "
        "the most desirable / undesirable first",
    )
    rec.add_argument("--keep-score", default=None, help="a ready state score, e.g. halfcheetah_not_flipped")
    rec.add_argument("--candidates", type=int, default=48, help="skills tried when --keep selects (default 48)")
    rec.add_argument(
        "--state-normalization",
        choices=("preset",),
        default=None,
        help="the model saw the env's preset-normalised states (only for files that do not store their statistics)",
    )
    rec.add_argument("--seed", type=int, default=0)
    rec.add_argument("--out", required=True, help="the .npz to write")
    tr = commands.add_parser("train", help="train the instruction network on do / don't videos")
    tr.add_argument("--do", required=True, nargs="+", help="the 'do' demonstrations (.npz files from record)")
    tr.add_argument("--dont", required=True, nargs="+", help="the 'don't' demonstrations (.npz files from record)")
    tr.add_argument("--relabel-score", default=None, help="DoDont+: relabel pairs by this ready score of the reached frame")
    tr.add_argument(
        "--relabel-recorded",
        action="store_true",
        help="DoDont+ with the state scores that record --keep-score stored as the judge (CLIP's stand-in)",
    )
    tr.add_argument(
        "--label-accuracy",
        type=float,
        default=PAPER_LABEL_ACCURACY,
        help="DoDont+: keep each of the judge's labels with this probability, flip it otherwise (default "
        f"{PAPER_LABEL_ACCURACY:g}: the paper's CLIP labels are about 70%% right; 1: the judge's verdicts as "
        "they are, e.g. a real CLIP, or the clean relabelling of the committed DoDont+ results)",
    )
    tr.add_argument("--target-accuracy", type=float, default=0.97)
    tr.add_argument("--batch-size", type=int, default=1024)
    tr.add_argument("--max-steps", type=int, default=5000)
    tr.add_argument("--device", default="cpu")
    tr.add_argument("--seed", type=int, default=0)
    tr.add_argument("--no-progress", action="store_true", help="no progress bar")
    tr.add_argument("--out", required=True, help="the .pt to write")
    return parser


def main(argv: Sequence[str] | None = None, prog: str = "sb3-fog dodont") -> None:
    """Entry point; a score or an env that fails (ScoreError, RenderingUnavailable, ...) is one line on stderr.

    :param argv: the arguments (default: ``sys.argv[1:]``).
    :param prog: the command's name in its usage and messages.
    """
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    with reported_errors(f"{parser.prog} {args.command}"):
        result = record(args) if args.command == "record" else train(args)
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main(prog="python -m sb3_fog.experiments.dodont_command")
