"""``sb3-fog judge export|serve|tally`` (also ``python -m sb3_fog.judge``): the human-judge kit's command line."""

from __future__ import annotations

import argparse
import json
import threading
from pathlib import Path

from sb3_fog.applications.cli_errors import reported_errors
from sb3_fog.judge import export_questionnaire, serve_questionnaire, tally
from sb3_fog.judge.study import ANSWERS_FILE

PROG = "sb3-fog judge"


def build_parser(prog: str = PROG) -> argparse.ArgumentParser:
    import sb3_fog.judge

    parser = argparse.ArgumentParser(
        prog=prog, description=sb3_fog.judge.__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    commands = parser.add_subparsers(dest="command", required=True)
    export = commands.add_parser("export", help="videos of two saved models + the questionnaire page")
    export.add_argument(
        "--model",
        nargs=2,
        action="append",
        metavar=("NAME", "PATH"),
        required=True,
        help="twice: a name and a saved FoG/METRA model",
    )
    export.add_argument("--env", required=True)
    export.add_argument("--intention", required=True)
    export.add_argument("--pairs", type=int, default=10)
    export.add_argument("--out", required=True)
    export.add_argument("--seed", type=int, default=0)
    serve = commands.add_parser("serve", help="serve a study and collect answers")
    serve.add_argument("folder")
    serve.add_argument("--host", default="127.0.0.1", help="address to listen on (default: this machine only)")
    serve.add_argument("--port", type=int, default=8000)
    count = commands.add_parser("tally", help="count a study's answers")
    count.add_argument("folder")
    count.add_argument("--answers", default=None, help="an answers file (a participant's download); default the study's")
    return parser


def _export(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    from sb3_fog.applications.saved_models import load_model  # the class each file was saved with (FoG, METRA, ...)

    names = [name for name, _ in args.model]
    if len(names) != 2 or len(set(names)) != 2:
        parser.error(f"give --model NAME PATH twice, with two different names (got {names})")
    models = {name: load_model(path) for name, path in args.model}
    study = export_questionnaire(models, args.env, args.out, args.intention, args.pairs, seed=args.seed)
    print(f"wrote {study.page} ({len(study.pairs)} pairs); serve it with: {parser.prog} serve {args.out}")


def _serve(args: argparse.Namespace) -> None:
    server, url = serve_questionnaire(args.folder, host=args.host, port=args.port)
    print(f"questionnaire at {url}; answers go to {Path(args.folder) / ANSWERS_FILE}; Ctrl-C to stop")
    try:
        threading.Event().wait()
    except KeyboardInterrupt:
        server.shutdown()


def main(argv: list[str] | None = None, prog: str = PROG) -> int:
    """Entry point; bad input exits with status 2, an env that cannot render with 1 (one line on stderr).

    :param argv: the arguments (default: ``sys.argv[1:]``).
    :param prog: the command's name in its usage and messages.
    """
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    try:
        with reported_errors(f"{prog} {args.command}"):
            if args.command == "export":
                _export(args, parser)
            elif args.command == "serve":
                _serve(args)
            else:
                print(json.dumps(tally(args.folder, args.answers), indent=2))
    except (FileNotFoundError, FileExistsError, ValueError) as error:
        parser.exit(2, f"{prog} {args.command}: error: {error}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(prog="python -m sb3_fog.judge"))
