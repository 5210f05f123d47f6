"""``sb3-fog``: the one command of sb3_fog. Train, evaluate, sweep and report FoG / METRA / LSD / FR-SAC
experiments from YAML configs; run the demo, write LLM scores, DoDont's demonstrations and the human-judge kit.

Usage::

    sb3-fog train configs/halfcheetah_noflip.yaml --profile cpu [--set algo_kwargs.learning_rate=3e-4] [--out DIR] [--resume]
    sb3-fog eval runs/halfcheetah_noflip-cpu-seed0/model.zip [options: sb3-fog eval --help]
    sb3-fog sweep configs/sweeps/halfcheetah_noflip.yaml --profile cpu [--seeds 0 1] [--methods fog] [--settings alpha0.5] [--executor local|ray] [--workers N]
                  [--ray-address ADDR] [--out DIR] [--dry-run]
    sb3-fog report runs/halfcheetah_noflip [--out report.md] [--skills]
    sb3-fog export runs/halfcheetah_noflip benchmarks/results/halfcheetah_noflip [--overwrite]
    sb3-fog validate configs/*.yaml configs/sweeps/*.yaml [--profile cpu]
    sb3-fog gallery runs/halfcheetah_noflip-cpu-seed0/model.zip [--out DIR] [--skills K] [--frames N] [--fps F] [--width W] [--seed S]
    sb3-fog demo [--pretrained] [--timesteps N] [--seed S] [--out FILE]
    sb3-fog llm-score generate|check|prompt ...
    sb3-fog dodont record|train ...
    sb3-fog judge export|serve|tally ...
    sb3-fog COMMAND --help

(``python -m sb3_fog`` is the same.) ``demo``, ``llm-score``, ``dodont``, ``judge`` and ``eval`` hand
their arguments to the command lines of :mod:`sb3_fog.applications.demo`, :mod:`sb3_fog.llm`,
:mod:`sb3_fog.experiments.dodont_command`, :mod:`sb3_fog.judge` and :mod:`sb3_fog.applications.saved_models`,
which ``python -m`` of each module also runs
(``sb3-fog-llm-score`` is ``sb3-fog llm-score``). ``export`` copies each finished run's ``config.yaml``,
``metrics.json`` and ``eval/evaluations.jsonl`` (not its model or checkpoints) to another folder,
where ``report`` gives the same table and curves. ``eval``, given a model inside a run folder,
reads ``--env`` (and the episode length, score, region and algorithm where that
command knows them) from the run's ``config.yaml`` unless they are given, importing the env's module
and registering its layout (:func:`~sb3_fog.experiments.env_section.prepare_env`). ``gallery`` writes one
self-contained HTML page of a run's skills (:mod:`sb3_fog.experiments.gallery`).
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path

from sb3_fog.applications.cli_errors import reported_errors
from sb3_fog.applications.saved_models import main as evaluate_main
from sb3_fog.evaluation.metrics import REGIONS
from sb3_fog.experiments.builders import eval_seed
from sb3_fog.experiments.checkpoints import CheckpointError
from sb3_fog.experiments.config import ConfigError, load_yaml
from sb3_fog.experiments.env_section import prepare_env, registered_id
from sb3_fog.experiments.export import ExportError, export_results
from sb3_fog.experiments.gallery import GalleryError
from sb3_fog.experiments.gallery import add_arguments as add_gallery_arguments
from sb3_fog.experiments.gallery import run_command as gallery_command
from sb3_fog.experiments.loading import config_from_dict, load_config
from sb3_fog.experiments.locking import RunLockedError
from sb3_fog.experiments.report import ReportError, write_report
from sb3_fog.experiments.runner import RunExistsError, train
from sb3_fog.experiments.sweep import expand_sweep, is_sweep_file, run_status, run_sweep
from sb3_fog.experiments.validation import budget_timesteps
from sb3_fog.registry import READY_SCORES

EXIT_USAGE = 2
EXIT_FAILED_RUNS = 1

#: Commands that are another module's command line: name -> (the module, whose ``main(argv, prog)``
#: parses the rest of the arguments; the command's help in ``sb3-fog --help``).
ROUTED: dict[str, tuple[str, str]] = {
    "demo": (
        "sb3_fog.applications.demo",
        "METRA vs FoG vs random on the point env, or the committed HalfCheetah models (--pretrained)",
    ),
    "llm-score": ("sb3_fog.llm.__main__", "an LLM-written state score: generate it, check a saved one, print the prompt"),
    "dodont": (
        "sb3_fog.experiments.dodont_command",
        "DoDont: record do / don't demonstrations, train the instruction network",
    ),
    "judge": ("sb3_fog.judge.__main__", "the human-judge kit: export, serve and tally a questionnaire"),
}


def _add_config_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--profile", default=None, help="a profile of the config file (cpu, paper); default: the base values")
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config key (dotted, value as YAML), e.g. --set algo_kwargs.learning_rate=3e-4; repeatable",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sb3-fog", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)

    train = commands.add_parser("train", help="train one config (resumable)")
    train.add_argument("config", help="an experiment YAML file")
    _add_config_options(train)
    train.add_argument("--out", default=None, help="the run folder (default runs/<name>-<profile>-seed<seed>)")
    train.add_argument("--resume", action="store_true", help="continue the run in --out from its last checkpoint")
    train.add_argument("--no-progress-bar", action="store_true", help="no progress bar (same as --set progress_bar=false)")

    commands.add_parser(
        "eval", help="evaluate a saved model: metrics.json, skills.png, a video (sb3-fog eval --help)", add_help=False
    )

    sweep = commands.add_parser("sweep", help="run a grid of settings x methods x seeds")
    sweep.add_argument("sweep", help="a sweep YAML file")
    _add_config_options(sweep)
    sweep.add_argument("--seeds", type=int, nargs="+", default=None, help="run these seeds instead of the file's")
    sweep.add_argument("--methods", nargs="+", default=None, help="run only these of the file's methods")
    sweep.add_argument("--settings", nargs="+", default=None, help="run only these of the file's settings")
    sweep.add_argument("--executor", choices=("local", "ray"), default="local", help="local process pool (default) or Ray")
    sweep.add_argument("--workers", type=int, default=None, help="runs at a time (local default: the CPU count)")
    sweep.add_argument("--ray-address", default=None, help="a Ray cluster address (default: start a local Ray instance)")
    sweep.add_argument("--out", default=None, help="the sweep folder (default runs/<sweep name>)")
    sweep.add_argument("--dry-run", action="store_true", help="list the runs and their state, train nothing")

    report = commands.add_parser("report", help="markdown table and figure of the finished runs under a folder")
    report.add_argument("dir", nargs="+", help="a folder of run folders, or several (then --out is needed)")
    report.add_argument("--out", default=None, help="the markdown file (default DIR/report.md; the figure goes beside it)")
    report.add_argument(
        "--at-steps",
        type=int,
        default=None,
        metavar="N",
        help="compare the runs as they stood at N env steps (their periodic evaluations; longer runs cut there), "
        "e.g. 1000-epoch runs beside 2000-epoch ones",
    )
    report.add_argument(
        "--compare",
        action="append",
        metavar="TITLE=LABEL,LABEL",
        help="one learning-curve figure of these runs (labels as the table writes them: fog, fog/alpha0.5); "
        "repeat for more; default: FoG vs METRA, the methods, and each ablation family",
    )
    report.add_argument(
        "--skills",
        action="store_true",
        help="also draw every run's final skills (re-evaluated from its model.zip) in one grid, seeds across, "
        "methods down, random actions first: <stem>_skills.png",
    )

    export = commands.add_parser(
        "export", help="copy the finished runs' config, metrics and evaluations (models too with --with-model) to a folder"
    )
    export.add_argument("dir", help="a folder of run folders")
    export.add_argument("dest", help="where the copies go, under the same relative paths")
    export.add_argument("--overwrite", action="store_true", help="replace destination files that differ from the runs'")
    export.add_argument("--with-model", action="store_true", help="copy the final model.zip and skills.png too")

    validate = commands.add_parser("validate", help="check configs and sweep files without training")
    validate.add_argument("files", nargs="+", help="experiment or sweep YAML files")
    _add_config_options(validate)

    add_gallery_arguments(
        commands.add_parser("gallery", help="one HTML page of a model's skills: animations, trajectories, scores, curves")
    )
    for name, (_, help_text) in ROUTED.items():  # parsed by their modules (main): see sb3-fog NAME --help
        commands.add_parser(name, help=help_text, add_help=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``sb3-fog``; returns the exit status (2: bad input, 1: some sweep runs failed).

    :param argv: the arguments (default: ``sys.argv[1:]``).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "eval":
        return _eval(argv[1:])
    if argv and argv[0] in ROUTED:
        module = importlib.import_module(ROUTED[argv[0]][0])
        status = module.main(argv[1:], prog=f"sb3-fog {argv[0]}")
        return int(status or 0)
    parser = build_parser()
    args = parser.parse_args(argv)
    commands = {
        "train": _train,
        "sweep": _sweep,
        "report": _report,
        "export": _export,
        "validate": _validate,
        "gallery": gallery_command,
    }
    try:
        with reported_errors(f"sb3-fog {args.command}"):
            return commands[args.command](args)
    except (
        ConfigError,
        FileNotFoundError,
        RunExistsError,
        RunLockedError,
        CheckpointError,
        ExportError,
        GalleryError,
        ReportError,
    ) as error:
        parser.exit(EXIT_USAGE, f"sb3-fog {args.command}: error: {error}\n")
    return 0


def _train(args: argparse.Namespace) -> int:
    overrides = [*args.overrides, *(["progress_bar=false"] if args.no_progress_bar else [])]
    config = load_config(args.config, profile=args.profile, overrides=overrides)
    out = Path(args.out) if args.out else Path("runs") / f"{config.name}-{args.profile or 'base'}-seed{config.seed}"
    print(f"training {config.method} on {config.env.id} for {budget_timesteps(config):,} env steps into {out}")
    provenance = {"config_file": str(Path(args.config).resolve()), "profile": args.profile, "overrides": list(args.overrides)}
    result = train(config, out, resume=args.resume, provenance=provenance)
    if not result.trained:
        print(f"{out} had already finished; nothing to do")
    for key, value in result.report["metrics"].items():
        print(f"{key:>20}: {value:.4g}")
    print(f"wrote model.zip, skills.png and metrics.json to {out}")
    return 0


def _eval(argv: list[str]) -> int:
    model = next((arg for arg in argv if not arg.startswith("-")), None)
    given = {arg.split("=")[0] for arg in argv if arg.startswith("--")}
    run_config = Path(model).parent / "config.yaml" if model else None
    if model and "--help" not in given and run_config is not None and run_config.is_file():
        # A model in a run folder: fill in what its config knows and the user left out.
        try:
            config = config_from_dict(load_yaml(run_config), validate=False)
            prepare_env(config.env)  # its module registers the id, and the layout is found by id
        except ConfigError as error:
            print(f"sb3-fog eval: error: {run_config}: {error}", file=sys.stderr)
            raise SystemExit(EXIT_USAGE) from None
        extra = {"--env": registered_id(config.env), "--out": str(Path(model).parent / "evaluation")}
        if config.score is not None and config.score.name in READY_SCORES:
            extra["--score"] = config.score.name
        if config.eval.region in REGIONS:
            extra["--region"] = str(config.eval.region)
        if config.env.kwargs.get("max_episode_steps") is not None:  # the run's episodes, not the id's
            extra["--max-episode-steps"] = str(config.env.kwargs["max_episode_steps"])
        if config.env.state_normalization == "preset":  # given statistics: the model carries them
            extra["--state-normalization"] = "preset"
        # the method's class (METRA+ loads as FoG, DoDont+ as DoDont); a file that records its class must hold it
        extra["--algo"] = config.method
        # the evaluation skills and resets of the run's own final evaluation (its metrics.json)
        extra["--n-skills"] = str(config.eval.n_skills)
        extra["--seed"] = str(eval_seed(config))
        added = [item for key, value in extra.items() if key not in given for item in (key, value)]
        if added:
            print(f"from {run_config}: {' '.join(added)}")
        argv = [*argv, *added]
    evaluate_main(argv, prog="sb3-fog eval")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    runs = expand_sweep(
        args.sweep,
        profile=args.profile,
        overrides=args.overrides,
        seeds=args.seeds,
        methods=args.methods,
        settings=args.settings,
    )
    name = load_yaml(args.sweep)["name"]
    out = Path(args.out) if args.out else Path("runs") / str(name)
    if args.dry_run:
        for run in runs:
            print(f"{run_status(out / run.name):>8}  {out / run.name}")
        return 0
    outcomes = run_sweep(runs, out, executor=args.executor, workers=args.workers, ray_address=args.ray_address)
    failed = [outcome for outcome in outcomes if outcome.status == "failed"]
    counts = {status: sum(outcome.status == status for outcome in outcomes) for status in ("trained", "skipped", "failed")}
    print(f"sweep {name}: {json.dumps(counts)} in {out}")
    for outcome in failed:
        print(f"  {outcome.name} failed (traceback in {out / outcome.name / 'error.txt'})")
    return EXIT_FAILED_RUNS if failed else 0


def _report(args: argparse.Namespace) -> int:
    markdown, path, figure = write_report(args.dir, args.out, args.compare, at_steps=args.at_steps, skills=args.skills)
    print(markdown)
    print(f"wrote {path}" + (f" and {figure}" if figure else ""))
    return 0


def _export(args: argparse.Namespace) -> int:
    exported = export_results(args.dir, args.dest, overwrite=args.overwrite, with_model=args.with_model)
    for run in exported:
        line = f"{run.run}: copied {len(run.copied)}, unchanged {len(run.unchanged)}"
        print(line + (f", the run has no {', '.join(run.missing)}" if run.missing else ""))
    copied = sum(len(run.copied) for run in exported)
    print(f"exported {len(exported)} finished runs to {args.dest} ({copied} files copied)")
    return 0


def _validate(args: argparse.Namespace) -> int:
    for file in args.files:
        data = load_yaml(file)
        sweep = is_sweep_file(data)
        if sweep and not isinstance(data["base"], str):
            raise ConfigError("base", f"must be the path of the base config (relative to {file}), got {data['base']!r}")
        base = load_yaml(Path(file).parent / data["base"]) if sweep else data
        # Without --profile: every profile of the (base) config, or its base values if it has none.
        profiles = [args.profile] if args.profile else sorted(base.get("profiles") or {}) or [None]
        for profile in profiles:
            where = f"{file}" + (f" --profile {profile}" if profile else "")
            if sweep:
                runs = expand_sweep(file, profile=profile, overrides=args.overrides)
                print(f"ok  {where}: sweep of {len(runs)} runs")
            else:
                config = load_config(file, profile=profile, overrides=args.overrides)
                print(f"ok  {where}: {config.method} on {config.env.id}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
