"""Answers of a study: checked against its key, appended durably, counted.

An answer is a JSON object ``{"pair": int, "choice": "left" | "right", "participant": str, "time":
str}`` (the last two optional). :func:`validate_answer` is the one check, used by the server before
it stores an answer and by :func:`tally` on every stored or downloaded line, so that one bad line
(a pair that does not exist, a hand-edited file) is skipped and counted instead of failing the study.
"""

from __future__ import annotations

import json
import os
import threading
from collections import Counter
from collections.abc import Collection
from pathlib import Path
from typing import Any

from sb3_fog.judge.study import ANSWERS_FILE, load_key

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

CHOICES = ("left", "right")
#: The fields of an answer and the longest text each text field may hold.
TEXT_FIELDS = {"participant": 100, "time": 64}
FIELDS = ("pair", "choice", *TEXT_FIELDS)
ANONYMOUS = "anonymous"


class AnswerError(ValueError):
    """An answer that is not one of this study's: the message says which field is wrong."""


def validate_answer(data: Any, pairs: Collection[int]) -> dict[str, Any]:
    """The answer ``data`` with only its known fields, or :class:`AnswerError`.

    :param data: a decoded JSON value.
    :param pairs: the study's pair numbers.
    :return: ``{"pair", "choice", "participant"[, "time"]}``; a missing or empty participant is ``anonymous``.
    """
    if not isinstance(data, dict):
        raise AnswerError(f"an answer must be a JSON object with {', '.join(FIELDS)}, got {type(data).__name__}")
    unknown = sorted(str(name) for name in data if name not in FIELDS)
    if unknown:
        raise AnswerError(f"unknown fields {unknown[:5]!r}; an answer has {', '.join(FIELDS)}")
    pair = data.get("pair")
    if not isinstance(pair, int) or isinstance(pair, bool) or pair not in pairs:
        raise AnswerError(f"'pair' must be the number of one of this study's {len(pairs)} pairs, got {pair!r:.40}")
    if data.get("choice") not in CHOICES:
        raise AnswerError(f"'choice' must be 'left' or 'right', got {data.get('choice')!r:.40}")
    answer: dict[str, Any] = {"pair": pair, "choice": data["choice"]}
    for name, longest in TEXT_FIELDS.items():
        value = data.get(name)
        if value is not None and (not isinstance(value, str) or len(value) > longest):
            raise AnswerError(f"'{name}' must be text of at most {longest} characters")
        if value or name == "participant":
            answer[name] = value or ANONYMOUS
    return answer


class AnswerLog:
    """Appends answers to a JSONL file, one whole line at a time, on disk before :meth:`append` returns.

    Threads of one server take a lock; processes (two servers of one study) an ``flock``. A line
    cut short by a crash is ended before the next answer, so that it costs only itself.

    :param path: the answers file.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._lock = threading.Lock()

    def append(self, answer: dict[str, Any]) -> None:
        """Write ``answer`` as one line and ``fsync`` it: an acknowledged answer survives a crash."""
        line = json.dumps(answer, ensure_ascii=True).encode() + b"\n"
        with self._lock, open(self.path, "a+b") as file:
            if fcntl is not None:
                fcntl.flock(file.fileno(), fcntl.LOCK_EX)  # released when the file closes
            if file.seek(0, os.SEEK_END) > 0:
                file.seek(-1, os.SEEK_END)
                if file.read(1) != b"\n":
                    line = b"\n" + line
            file.write(line)
            file.flush()
            os.fsync(file.fileno())


def read_answers(path: Path, pairs: Collection[int]) -> tuple[list[dict[str, Any]], list[int]]:
    """The valid answers of a JSONL file and the numbers (from 1) of the lines that are not."""
    valid, invalid = [], []
    if not path.exists():
        return valid, invalid
    for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), start=1):
        if not line.strip():
            continue
        try:
            valid.append(validate_answer(json.loads(line), pairs))
        except (ValueError, RecursionError, AnswerError):  # JSONDecodeError is a ValueError; deep nesting recurses
            invalid.append(number)
    return valid, invalid


def tally(folder: str | Path, answers: str | Path | None = None) -> dict[str, Any]:
    """Count the choices: how often each model's video was chosen, overall and per participant.

    Lines that are not valid answers (not JSON, or a pair the study does not have) are skipped and
    counted in ``invalid`` (their line numbers in ``invalid_lines``).

    :param folder: the study folder (its key).
    :param answers: an answers file (a participant's download); default the study's ``answers.jsonl``.
    """
    folder = Path(folder)
    key = load_key(folder)
    by_number = {pair["pair"]: pair for pair in key["pairs"]}
    rows, invalid = read_answers(Path(answers) if answers else folder / ANSWERS_FILE, by_number)
    chosen: Counter[str] = Counter()
    per_participant: dict[str, Counter[str]] = {}
    for row in rows:
        model = by_number[row["pair"]][f"{row['choice']}_model"]
        chosen[model] += 1
        per_participant.setdefault(row["participant"], Counter())[model] += 1
    total = sum(chosen.values())
    return {
        "intention": key["intention"],
        "answers": total,
        "invalid": len(invalid),
        "invalid_lines": invalid,
        "chosen": {name: chosen[name] for name in key["models"]},
        "share": {name: (chosen[name] / total if total else float("nan")) for name in key["models"]},
        "per_participant": {who: dict(counts) for who, counts in per_participant.items()},
    }
