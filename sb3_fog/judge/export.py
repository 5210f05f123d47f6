"""Export a study: random skill GIFs of two models under anonymous names, the random pairs and the page."""

from __future__ import annotations

import json
import secrets
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sb3_fog.evaluation import Predictor
from sb3_fog.judge.page import render_page
from sb3_fog.judge.study import ANSWERS_FILE, KEY_FILE, MEDIA_DIR, PUBLIC_DIR, media_dir, page_path
from sb3_fog.skills import SkillSpace
from sb3_fog.video import EnvSource, record_skill_video


@dataclass
class Questionnaire:
    """An exported study: its folder, the page, and the hidden key of the pairs."""

    folder: Path
    page: Path
    pairs: list[dict[str, Any]]


def anonymous_name(taken: set[str]) -> str:
    """A media file name that says nothing of its model or skill (128 random bits) and is not in ``taken``."""
    while True:
        name = f"{MEDIA_DIR}/{secrets.token_hex(16)}.gif"
        if name not in taken:
            taken.add(name)
            return name


def export_questionnaire(
    models: dict[str, Predictor],
    env_source: EnvSource,
    out: str | Path,
    intention: str,
    n_pairs: int = 10,
    skill_space: SkillSpace | None = None,
    seed: int = 0,
    fps: float = 30,
    render_kwargs: dict[str, Any] | None = None,
) -> Questionnaire:
    """Export ``n_pairs`` random video pairs of two models and the questionnaire page.

    The GIFs go to ``out/public/media/`` under random names, the page to ``out/public/index.html``
    and the key (which file shows which model) to ``out/pairs.json``, outside what is served.

    :param models: exactly two models by name, e.g. ``{"FoG": fog, "METRA": metra}``.
    :param env_source: what renders the videos (an env id, a spec or a factory, as
        :func:`sb3_fog.video.record_skill_video` takes).
    :param out: the study's folder.
    :param intention: the adjective or phrase asked about ("twisted", "running").
    :param n_pairs: pairs (the paper: 10 skills of each method, paired at random).
    :param skill_space: the models' skills; by default the first model's ``skill_space``.
    :param seed: seed of the skills, the pairing and the left/right order.
    :param fps: video frame rate.
    :param render_kwargs: ``gym.make`` arguments of the render env.
    :raises FileExistsError: ``out`` holds answers to an earlier export (its key would be lost).
    """
    if len(models) != 2:
        raise ValueError(f"a study compares exactly two models, got {list(models)}")
    if n_pairs < 1 or not intention.strip():
        raise ValueError("need n_pairs >= 1 and an intention to ask about")
    folder = Path(out)
    if (folder / ANSWERS_FILE).exists():
        raise FileExistsError(f"{folder / ANSWERS_FILE} holds answers to the study exported there: export into another folder")
    media = media_dir(folder)
    media.mkdir(parents=True, exist_ok=True)
    for stale in media.glob("*.gif"):  # of an earlier export into this folder
        stale.unlink()
    rng = np.random.default_rng(seed)
    names = list(models)
    space = skill_space or models[names[0]].skill_space
    taken: set[str] = set()
    videos: dict[str, list[str]] = {}
    for name in names:
        videos[name] = []
        for index, skill in enumerate(space.evaluation_skills(n_pairs, rng)):
            file = anonymous_name(taken)
            record_skill_video(models[name], env_source, skill[None], folder / PUBLIC_DIR / file, fps=fps, max_skills=1,
                               render_kwargs=render_kwargs, skill_space=space, seed=seed + index)
            videos[name].append(file)
    pairs = _pairs(videos, names, n_pairs, rng)
    key = {"intention": intention, "models": names, "pairs": pairs}
    (folder / KEY_FILE).write_text(json.dumps(key, indent=2), encoding="utf-8")
    page = page_path(folder)
    page.write_text(render_page(intention, pairs), encoding="utf-8")
    return Questionnaire(folder, page, pairs)


def _pairs(videos: dict[str, list[str]], names: list[str], n_pairs: int, rng: np.random.Generator) -> list[dict[str, Any]]:
    """Each of the first model's videos with a random one of the second's, in a random left/right order."""
    order_b = rng.permutation(n_pairs)
    pairs = []
    for number in range(n_pairs):
        first, second = videos[names[0]][number], videos[names[1]][order_b[number]]
        swap = bool(rng.integers(2))
        left, right = (second, first) if swap else (first, second)
        pairs.append({"pair": number, "left": left, "right": right,
                      "left_model": names[1] if swap else names[0], "right_model": names[0] if swap else names[1]})
    return pairs
