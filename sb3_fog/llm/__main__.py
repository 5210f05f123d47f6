"""Command line: ``sb3-fog llm-score generate|check|prompt ...`` (also ``python -m sb3_fog.llm`` and ``sb3-fog-llm-score``)."""

from __future__ import annotations

import argparse
import sys

from sb3_fog.llm.client import DEFAULT_MODELS, LLMError
from sb3_fog.llm.prompt import build_prompt, describe_env, random_rollout_states
from sb3_fog.llm.score_files import ScoreRejected, generate_state_score, read_score_file, shown_outputs, validate_source


def main(argv: list[str] | None = None, prog: str = "sb3-fog llm-score") -> int:
    """Entry point; returns the exit status (1: the score was rejected, 2: the LLM request failed).

    :param argv: the arguments (default: ``sys.argv[1:]``).
    :param prog: the command's name in its usage and messages.
    """
    parser = argparse.ArgumentParser(prog=prog, description="LLM-written state scores for FoG.")
    commands = parser.add_subparsers(dest="command", required=True)
    for name, help_text in (("generate", "ask the LLM, check the function, save it"), ("prompt", "print the prompt only")):
        sub = commands.add_parser(name, help=help_text)
        sub.add_argument("--env", required=True, help="Gymnasium id, e.g. sb3_fog/HalfCheetah-v0")
        sub.add_argument("--intention", required=True, help='e.g. "the cheetah must not flip over"')
        sub.add_argument("--alpha", type=float, default=0.0)
        sub.add_argument("--task", help="replaces the task description")
        sub.add_argument("--hints", action="store_true",
                         help="add facts beyond the paper's prompt (HalfCheetah: the pitch hinge is unlimited)")
    generate = commands.choices["generate"]
    generate.add_argument("--out", required=True, help="the .py file to write")
    generate.add_argument("--provider", choices=sorted(DEFAULT_MODELS), default="anthropic")
    generate.add_argument("--model", help=f"model name (defaults: {DEFAULT_MODELS})")
    generate.add_argument("--base-url", help="API endpoint override")
    generate.add_argument("--states", type=int, default=300, help="trial-run states")
    check = commands.add_parser("check", help="re-run the checks on a saved (edited) score file")
    check.add_argument("file")
    check.add_argument("--env", required=True)
    check.add_argument("--states", type=int, default=300)
    for sub in (generate, check):
        sub.add_argument("--unconfined", action="store_true",
                         help="trial-run the function even where its worker lacks a required confinement layer "
                              "(docs/scores.md); by default it is refused there")  # fmt: skip
    args = parser.parse_args(argv)

    if args.command == "prompt":
        print(build_prompt(describe_env(args.env, task=args.task, hints=args.hints), args.intention, args.alpha))
        return 0
    try:
        if args.command == "generate":
            generated = generate_state_score(
                args.env, args.intention, args.out, alpha=args.alpha, provider=args.provider, model=args.model,
                task=args.task, n_states=args.states, base_url=args.base_url, hints=args.hints,
                allow_unconfined=args.unconfined,
            )
            print(f"accepted {generated.function_name}() and saved it to {generated.path}; review it before training")
        else:
            source = read_score_file(args.file)
            states = random_rollout_states(args.env, args.states)
            name, outputs = validate_source(source, states, allow_unconfined=args.unconfined)
            print(f"{args.file}: {name}() passed the checks; outputs on {len(states)} states (rounded): {shown_outputs(outputs)}")
    except ScoreRejected as rejection:
        print(str(rejection), file=sys.stderr)
        return 1
    except LLMError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(prog="python -m sb3_fog.llm"))
