"""Generate, save, review and load LLM-written state scores.

The pipeline (:func:`generate_state_score`): build the paper's prompt for an env and an intention ->
ask the model -> extract the function -> static checks (:mod:`sb3_fog.llm.checks`) -> trial run on
random-rollout states in a separate limited process (:mod:`sb3_fog.llm.sandbox`) -> save a readable
``.py`` file whose header holds the env, the intention, the prompt, the provider, the model and the
date. Nothing the model wrote ever runs in this process: the trial run and training both call it
in a confined worker (:mod:`sb3_fog.llm.worker`). A saved file can be reviewed, edited, versioned
and loaded again (:func:`load_score_file`, which checks it again) without calling the model.
"""

from __future__ import annotations

import datetime
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sb3_fog.llm.checks import FUNCTION_VARIABLE, MAX_SOURCE_CHARS, CheckReport, check_source, extract_code
from sb3_fog.llm.client import complete
from sb3_fog.llm.prompt import build_prompt, describe_env, random_rollout_states
from sb3_fog.llm.sandbox import trial_run
from sb3_fog.llm.sandboxed_score import SandboxedScore


class ScoreRejected(ValueError):
    """A generated (or edited) score function failed the checks; ``reasons`` says why."""

    def __init__(self, reasons: list[str], source: str) -> None:
        self.reasons = reasons
        self.source = source
        listing = "\n".join(f"  - {reason}" for reason in reasons)
        super().__init__(f"the score function was rejected:\n{listing}\n--- the code ---\n{source}")


@dataclass
class GeneratedScore:
    """An accepted score: where it was saved, its code, and the trial outputs."""

    path: Path
    source: str
    function_name: str
    prompt: str
    outputs: np.ndarray

    def load(self, alpha: float | None = None) -> SandboxedScore:
        return load_score_file(self.path, alpha=alpha)


def validate_source(
    source: str, states: np.ndarray, function_name: str | None = None, timeout: float = 10.0,
    allow_unconfined: bool = False,
) -> tuple[str, np.ndarray]:
    """Static checks, then the trial run; returns (function name, outputs) or raises :class:`ScoreRejected`.

    :param source: the code.
    :param states: the trial run's raw states.
    :param function_name: the function; by default the file's ``SB3_FOG_SCORE_FUNCTION``, else ``score``.
    :param timeout: wall-clock limit of the trial run, seconds.
    :param allow_unconfined: run the trial even where the worker lacks a required layer (it warns).
    """
    report: CheckReport = check_source(source, function_name)
    if not report.ok:
        raise ScoreRejected(report.reasons, source)
    assert report.function_name is not None
    trial = trial_run(source, report.function_name, states, timeout=timeout, allow_unconfined=allow_unconfined)
    if not trial.ok:
        raise ScoreRejected(trial.reasons, source)
    assert trial.outputs is not None
    return report.function_name, trial.outputs


def _header(metadata: dict[str, str], prompt: str) -> str:
    lines = "\n".join(f"{key}: {value}" for key, value in metadata.items())
    return f'"""State score written by an LLM for sb3_fog. Review it before training with it.\n\n{lines}\n\nPrompt:\n{textwrap.indent(prompt, "    ")}\n"""\n'


def generate_state_score(
    env_id: str,
    intention: str,
    out: str | Path,
    alpha: float = 0.0,
    provider: str = "anthropic",
    model: str | None = None,
    task: str | None = None,
    state_description: list[str] | None = None,
    n_states: int = 300,
    timeout: float = 10.0,
    seed: int = 0,
    base_url: str | None = None,
    api_key: str | None = None,
    hints: bool = False,
    allow_unconfined: bool = False,
) -> GeneratedScore:
    """Ask an LLM for a score function of the raw state, check it, and save it as a reviewed file.

    Example (needs ``ANTHROPIC_API_KEY``)::

        generated = generate_state_score("sb3_fog/HalfCheetah-v0", "the cheetah must not flip over",
                                         out="scores/halfcheetah_not_flipped.py")
        score = generated.load()

    :param env_id: the Gymnasium id (its state dimensions are described in the prompt).
    :param intention: what the agent should (not) do, in plain words.
    :param out: the ``.py`` file to write.
    :param alpha: the value the function returns for undesirable states.
    :param provider: ``"anthropic"`` or ``"openai"``.
    :param model: the model; the provider's default otherwise.
    :param task: replaces the env's task description.
    :param state_description: one line per state dimension (for envs sb3_fog does not describe).
    :param n_states: random-rollout states of the trial run.
    :param timeout: wall-clock limit of the trial run, seconds.
    :param seed: seed of the trial rollouts.
    :param base_url: API endpoint override.
    :param api_key: API key (else from the environment).
    :param hints: add the env's hints beyond the paper's prompt (HalfCheetah: its pitch hinge is unlimited).
    :param allow_unconfined: trial-run the answer even where the worker lacks a required layer (it warns).
    :raises ScoreRejected: when the answer fails a check (the reasons are listed).
    """
    prompt = build_prompt(describe_env(env_id, state_description, task, hints=hints), intention, alpha)
    answer = complete(prompt, provider=provider, model=model, base_url=base_url, api_key=api_key)
    return accept_score_answer(
        answer, env_id, intention, out, alpha=alpha, prompt=prompt, provider=provider,
        model=model or "(provider default)", n_states=n_states, timeout=timeout, seed=seed,
        allow_unconfined=allow_unconfined,
    )


def accept_score_answer(
    answer: str,
    env_id: str,
    intention: str,
    out: str | Path,
    alpha: float = 0.0,
    prompt: str | None = None,
    provider: str = "manual",
    model: str = "unknown",
    n_states: int = 300,
    timeout: float = 10.0,
    seed: int = 0,
    allow_unconfined: bool = False,
) -> GeneratedScore:
    """Check an LLM's answer (from any source, e.g. pasted from a chat, as the paper did) and save it.

    The same checks and file as :func:`generate_state_score`, without calling a model: extract the
    code, static checks, trial run on random-rollout states of ``env_id`` in a separate process, then
    the reviewed ``.py`` file with its header.

    :param answer: the model's answer (a fenced code block or bare code).
    :param prompt: the prompt it answered (recorded in the header); by default the one
        :func:`sb3_fog.llm.build_prompt` makes for the env and intention.
    :param provider: recorded in the header (``"manual"`` for a pasted answer).
    :param model: recorded in the header.
    Other parameters are :func:`generate_state_score`'s.
    """
    prompt = prompt or build_prompt(describe_env(env_id), intention, alpha)
    source = extract_code(answer)
    states = random_rollout_states(env_id, n_states, seed)
    function_name, outputs = validate_source(source, states, timeout=timeout, allow_unconfined=allow_unconfined)
    values = shown_outputs(outputs)
    metadata = {
        "env": env_id,
        "intention": intention,
        "alpha": f"{alpha:g}",
        "provider": provider,
        "model": model,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "checks": f"static checks passed; trial run on {n_states} random-rollout states, outputs seen: {values}",
    }
    text = f"{_header(metadata, prompt)}\n{FUNCTION_VARIABLE} = {function_name!r}\nALPHA = {float(alpha)!r}\n\n{source}"
    saved = check_source(text)  # the file must load: e.g. the code may not bind ALPHA itself
    if not saved.ok:
        raise ScoreRejected(saved.reasons, source)
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return GeneratedScore(path, text, function_name, prompt, outputs)


def shown_outputs(outputs: np.ndarray, count: int = 6) -> str:
    """Up to ``count`` distinct outputs, rounded to 2 decimals: a raw float could carry what the function read."""
    return ", ".join(f"{v:.2f}" for v in np.unique(np.round(outputs, 2))[:count])


def read_score_file(path: str | Path) -> str:
    """The text of a score file, reading no more than the static check accepts (plus one character)."""
    with open(path, encoding="utf-8", errors="replace") as file:
        return file.read(MAX_SOURCE_CHARS + 1)


def load_score_file(
    path: str | Path, alpha: float | None = None, name: str | None = None, timeout: float = 10.0,
    memory_mb: int = 2048, allow_unconfined: bool = False,
) -> SandboxedScore:
    """Load a saved (and reviewed) score file as a :class:`SandboxedScore`, after checking it again.

    The file is parsed, never run here: the function runs only in the score's confined worker
    (started at the first call), and the file's ``ALPHA`` and ``SB3_FOG_SCORE_FUNCTION`` are read as
    literals.

    :param path: the ``.py`` file.
    :param alpha: the score of undesirable states when the function returns flags; defaults to the
        file's ``ALPHA`` (0 if it has none).
    :param name: the score's name; defaults to the file's stem.
    :param timeout: wall-clock limit of one batch in training, seconds: a slower call stops training
        with a :class:`sb3_fog.scores.ScoreError`.
    :param memory_mb: the worker's address-space limit.
    :param allow_unconfined: run the function even where its worker lacks a required layer (a
        ``RuntimeWarning`` names them); by default the first call raises a ``ScoreError`` then.
    :raises ScoreRejected: when the file fails the static checks.
    """
    path = Path(path)
    source = read_score_file(path)
    report = check_source(source)
    if not report.ok:
        raise ScoreRejected(report.reasons, source)
    assert report.function_name is not None
    file_alpha = float(report.constants.get("ALPHA", 0.0))
    return SandboxedScore(
        source, report.function_name, alpha=file_alpha if alpha is None else alpha, name=name or path.stem,
        timeout=timeout, memory_mb=memory_mb, path=str(path), allow_unconfined=allow_unconfined,
    )
